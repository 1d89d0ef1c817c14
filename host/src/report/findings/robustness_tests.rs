//! The robustness table on synthetic summaries: a finding that flips
//! between numerics variants is not firm; one that differs only between
//! modelling choices is firm within each; folder variants are classed by
//! their settings.

use super::robustness::{
    columns, differing, firmness, groups, settings_of, write, Firmness, Run, Settings, Variants,
};
use super::tests::{grid_with, paper_cap, paper_nmse, Nmse};
use super::Check;
use crate::report::aggregate::{PointAgg, Table};
use std::path::{Path, PathBuf};

/// NMSE with NARMA3 best at τ = 2 instead of 1: finding 1 fails.
fn narma3_elsewhere(name: &str, a: f64, tau: f64) -> (f64, f64) {
    let (p, v) = paper_nmse(name, a, tau);
    if name == "NARMA3" && tau == 2.0 {
        (p * 1e-3, v)
    } else {
        (p, v)
    }
}

/// A paper-like slice with extra grid values `extra`; `nmse` decides
/// finding 1.
fn slice(extra: &[(&str, toml::Value)], nmse: Nmse, first_index: usize) -> Vec<PointAgg> {
    let mut points = grid_with(nmse, &paper_cap, 0.8);
    for p in &mut points {
        p.index += first_index;
        for (k, v) in extra {
            p.point.insert(k.to_string(), v.clone());
            p.label.push_str(&format!(",{k}={v}"));
        }
    }
    points
}

fn table(points: Vec<PointAgg>) -> Table {
    let mut keys: Vec<String> = points
        .iter()
        .flat_map(|p| p.point.keys().cloned())
        .collect();
    keys.sort();
    keys.dedup();
    Table {
        scenario: "synthetic".into(),
        scenario_hash: "0".into(),
        keys,
        targets: vec![],
        capacities: vec![],
        points,
        duplicates: 0,
    }
}

fn int(i: i64) -> toml::Value {
    toml::Value::Integer(i)
}

fn nodes(n: &str) -> toml::Value {
    toml::Value::Array(vec![toml::Value::String(n.into())])
}

/// Firmness of finding `id`'s verdict (not its second reading) per group.
fn firm_of(t: &Table, v: &Variants, id: u8) -> Vec<Firmness> {
    let cols = columns(t, v);
    let keys = differing(&cols);
    let names: Vec<String> = super::robustness::readings(&cols[0].found)
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    let j = names.iter().position(|n| *n == id.to_string()).unwrap();
    groups(&cols, &keys).iter().map(|g| g.firm[j]).collect()
}

#[test]
fn a_finding_that_flips_between_seed_sets_is_not_firm() {
    let mut points = slice(&[("seed", int(2018))], &paper_nmse, 0);
    points.extend(slice(&[("seed", int(7))], &narma3_elsewhere, 100));
    let t = table(points);
    let v = Variants::default();
    assert_eq!(firm_of(&t, &v, 1), vec![Firmness::Flips]);
    assert_eq!(firm_of(&t, &v, 2), vec![Firmness::FirmReproduced]);
    let mut s = String::new();
    write(&mut s, &t, &v);
    assert!(s.contains("### Robustness across variants"), "{s}");
    assert!(s.contains("`seed` (numerics)"), "{s}");
    assert!(s.contains("**not firm**"), "{s}");
    // Findings 2..8 hold under both seed sets.
    assert!(
        s.contains("every variant: **7 of 8** findings firmly reproduced over `seed`; not varied: `model.parameters.tolerance`, `readout.lambda`."),
        "{s}"
    );
}

#[test]
fn modelling_choices_are_labelled_variants_not_firmness() {
    // Finding 1 holds on tip nodes and fails on q under both seeds: firm
    // (✓ on tips, ✗ on q) within each node choice, never "not firm".
    let mut points = Vec::new();
    for (i, (n, seed, nmse)) in [
        ("tip[0..9]", 2018, &paper_nmse as Nmse),
        ("tip[0..9]", 7, &paper_nmse),
        ("q[0..9]", 2018, &narma3_elsewhere),
        ("q[0..9]", 7, &narma3_elsewhere),
    ]
    .into_iter()
    .enumerate()
    {
        points.extend(slice(
            &[("readout.nodes", nodes(n)), ("seed", int(seed))],
            nmse,
            100 * i,
        ));
    }
    let t = table(points);
    let v = Variants::default();
    assert_eq!(
        firm_of(&t, &v, 1),
        vec![Firmness::FirmReproduced, Firmness::FirmNotReproduced]
    );
    let mut s = String::new();
    write(&mut s, &t, &v);
    assert!(s.contains("`readout.nodes` (modelling)"), "{s}");
    assert!(
        s.contains("**firm** (readout.nodes = [\"q[0..9]\"])"),
        "{s}"
    );
    assert!(!s.contains("**not firm**"), "{s}");
}

#[test]
fn a_modelling_axis_alone_cannot_make_a_verdict_firm() {
    let mut points = slice(&[("readout.nodes", nodes("tip[0..9]"))], &paper_nmse, 0);
    points.extend(slice(
        &[("readout.nodes", nodes("q[0..9]"))],
        &paper_nmse,
        100,
    ));
    let t = table(points);
    let v = Variants::default();
    assert_eq!(
        firm_of(&t, &v, 1),
        vec![Firmness::NoNumericsVariant, Firmness::NoNumericsVariant]
    );
    let mut s = String::new();
    write(&mut s, &t, &v);
    assert!(
        s.contains("(no numerics setting varies, so none can be firm)"),
        "{s}"
    );
}

fn settings(pairs: &[(&str, &str)]) -> Settings {
    pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

#[test]
fn a_folder_variant_is_classed_by_the_settings_it_differs_in() {
    let mut base = settings(&[("seed", "2018"), ("readout.nodes", "[\"tip[0..9]\"]")]);
    let t = table(slice(&[], &paper_nmse, 0));
    // A converged run that differs only in tolerance, and loses finding 1;
    // it has no IPC analysis, which decides no finding and so no variant.
    let mut converged = base.clone();
    converged.insert("model.parameters.tolerance".into(), "1e-7".into());
    base.insert("capacity.max_degree".into(), "3".into());
    // A q-node run: a modelling choice of its own, where finding 1 fails.
    let mut q = base.clone();
    q.insert("readout.nodes".into(), "[\"q[0..9]\"]".into());
    let run = |label: &str, s: Settings, nmse: Nmse| Run {
        label: label.into(),
        dir: PathBuf::from(format!("runs/{label}")),
        table: table(slice(&[], nmse, 0)),
        settings: s,
    };
    let v = Variants {
        base,
        runs: vec![
            run("converged", converged, &narma3_elsewhere),
            run("q", q, &narma3_elsewhere),
        ],
    };
    let cols = columns(&t, &v);
    assert_eq!(
        differing(&cols),
        vec![
            "model.parameters.tolerance".to_string(),
            "readout.nodes".to_string()
        ]
    );
    // Tip nodes: this run and the converged one, finding 1 flips; the q
    // run alone is its own modelling choice.
    assert_eq!(
        firm_of(&t, &v, 1),
        vec![Firmness::Flips, Firmness::NoNumericsVariant]
    );
    let mut s = String::new();
    write(&mut s, &t, &v);
    assert!(s.contains("- `converged`: `runs/converged`"), "{s}");
    assert!(s.contains("| converged | 1e-7 |"), "{s}");
    assert!(s.contains("| this run | (default) |"), "{s}");
}

#[test]
fn a_calibration_grid_alone_gets_no_robustness_table() {
    let d = |x: f64| ("model.parameters.damping", toml::Value::Float(x));
    let mut points = slice(&[d(100.0)], &paper_nmse, 0);
    points.extend(slice(&[d(250.0)], &narma3_elsewhere, 100));
    let mut s = String::new();
    write(&mut s, &table(points), &Variants::default());
    assert!(s.is_empty(), "{s}");
}

#[test]
fn firmness_needs_every_variant_testable() {
    let yes = Check::decided(true, String::new());
    let no = Check::decided(false, String::new());
    let untestable = Check::untestable("no τ = 1");
    assert_eq!(firmness(&[&yes, &yes], true), Firmness::FirmReproduced);
    assert_eq!(firmness(&[&no, &no], true), Firmness::FirmNotReproduced);
    assert_eq!(firmness(&[&yes, &no], true), Firmness::Flips);
    assert_eq!(firmness(&[&yes, &untestable], true), Firmness::Untested);
    assert_eq!(firmness(&[&yes], false), Firmness::NoNumericsVariant);
}

#[test]
fn settings_are_flattened_without_the_keys_that_do_not_decide_results() {
    let text = r#"
name = "x"
seed = 3
output = "runs/x"
[readout]
nodes = ["tip[0..9]"]
lambda = "auto"
[[task]]
plugin = "narma"
parameters = { u_range = [-1.0, 1.0] }
[sweep]
trials = 2
[report]
findings = "torres2018"
"#;
    let s = settings_of(text, Path::new("x.toml")).unwrap();
    let keys: Vec<&str> = s.keys().map(String::as_str).collect();
    assert_eq!(
        keys,
        vec![
            "readout.lambda",
            "readout.nodes",
            "seed",
            "task.0.parameters.u_range",
            "task.0.plugin"
        ]
    );
    assert_eq!(s["task.0.parameters.u_range"], "[-1.0, 1.0]");
    assert_eq!(s["seed"], "3");
    let e = settings_of("seed = ", Path::new("runs/y/scenario.toml")).unwrap_err();
    assert!(e.to_string().contains("runs/y/scenario.toml"), "{e}");
}
