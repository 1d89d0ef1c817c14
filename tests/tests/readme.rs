//! The README's arm parameter table against the descriptors it documents:
//! every parameter of `cc-arm` and `cog-arm` is in the table with the
//! default `physrc inspect --json` reports, and the table names none that
//! a model lacks, so the two cannot drift apart.

mod common;

use serde_json::Value;
use std::collections::BTreeMap;

/// One table value: `π/3`, `−0.01` (a typographic minus), `1e5`.
fn number(text: &str) -> f64 {
    let text = text.trim().replace('−', "-");
    if let Some(rest) = text.strip_prefix("π/") {
        return std::f64::consts::PI / rest.parse::<f64>().unwrap();
    }
    text.parse()
        .unwrap_or_else(|_| panic!("README table value '{text}' is not a number"))
}

/// (parameter, default for `model`) for the rows of the README's table that
/// apply to `model` ("cc-arm only" / "cog-arm only" rows apply to one).
fn table_defaults(readme: &str, model: &str) -> BTreeMap<String, f64> {
    let start = readme
        .find("| parameter | default | unit | source |")
        .expect("README has the arm parameter table");
    let mut defaults = BTreeMap::new();
    for row in readme[start..].lines().skip(2) {
        if !row.starts_with('|') {
            break;
        }
        let cells: Vec<&str> = row.trim_matches('|').split('|').map(str::trim).collect();
        let other = if model == "cc-arm" {
            "cog-arm"
        } else {
            "cc-arm"
        };
        if cells[3].starts_with(&format!("{other} only")) {
            continue;
        }
        let names: Vec<&str> = cells[0].split(", ").map(|n| n.trim_matches('`')).collect();
        // "1e-3 (cog-arm 1.2e-4)": the second value is that model's.
        let value = match cells[1].split_once(" (") {
            Some((_, special)) if special.starts_with(model) => special
                .trim_start_matches(model)
                .trim_end_matches(')')
                .to_string(),
            Some((first, _)) => first.to_string(),
            None => cells[1].to_string(),
        };
        let values: Vec<f64> = value.split(", ").map(number).collect();
        assert_eq!(names.len(), values.len(), "README row {row}");
        for (name, value) in names.into_iter().zip(values) {
            defaults.insert(name.to_string(), value);
        }
    }
    defaults
}

fn descriptor_defaults(physrc: &std::path::Path, model: &str) -> BTreeMap<String, f64> {
    let out = std::process::Command::new(physrc)
        .args(["inspect", model, "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let json: Value = serde_json::from_slice(&out.stdout).unwrap();
    json["variables"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|v| v["causality"] == "parameter")
        .map(|v| {
            (
                v["name"].as_str().unwrap().to_string(),
                v["start"][0].as_f64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn the_arm_parameter_table_matches_the_descriptors() {
    let (physrc, _) = common::build();
    let readme = std::fs::read_to_string(common::workspace_root().join("README.md")).unwrap();
    for model in ["cc-arm", "cog-arm"] {
        let table = table_defaults(&readme, model);
        let descriptor = descriptor_defaults(&physrc, model);
        assert_eq!(
            table.keys().collect::<Vec<_>>(),
            descriptor.keys().collect::<Vec<_>>(),
            "{model}: README table parameters vs descriptor"
        );
        for (name, want) in &descriptor {
            let got = table[name];
            assert!(
                (got - want).abs() <= 1e-12 * want.abs(),
                "{model}: README gives {name} = {got}, the descriptor {want}"
            );
        }
    }
}
