//! Ground truth for the readout and metrics pipeline: reservoirs whose
//! scores are known before the run (a delay line, the exact NARMA2
//! regressors, pure noise, an echo state network), run end to end through
//! `physrc run` as a user would.

mod common;

use common::{build, tempdir, Scenario, Task, ESN_DRIVE};
use serde_json::Value;
use std::process::Command;

const AUTO: &str = "\"auto\"";

/// Run a scenario and return its one trial record.
fn run(name: &str, text: &str) -> Value {
    common::run_one(&format!("ground-truth-{name}"), text).0
}

fn capacity(record: &Value, field: &str) -> Vec<f64> {
    record["capacities"][0][field]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

fn target<'a>(record: &'a Value, name: &str) -> &'a Value {
    record["targets"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"] == name)
        .expect("target present")
}

/// The 64-tap delay line read whole, λ by cross-validation.
fn delay_line() -> Scenario {
    Scenario::around("delay-line")
        .parameters("taps = 64")
        .nodes(&["y"])
        .lambda(AUTO)
}

#[test]
fn delay_line_recalls_exactly_51_delays_and_nothing_nonlinear() {
    let text = delay_line().toml();
    let record = run("delay-line", &text);
    let c = capacity(&record, "capacity");
    assert!((c[0] - 51.0).abs() < 0.01, "C_1 = {}", c[0]);
    let higher: f64 = c[1..].iter().sum();
    assert!(higher <= 0.05, "C_2..C_10 = {higher}");
}

#[test]
fn delay_line_without_washout_still_recalls_51_delays() {
    // Every reservoir and target starts from the same zero history, so the
    // first 50 steps need no washout to be recalled exactly.
    let text = delay_line().phases(0, 2000, 2500).toml();
    let record = run("delay-line-washout-0", &text);
    let c = capacity(&record, "capacity");
    assert_eq!(format!("{:.3}", c[0]), "51.000", "C_1 = {}", c[0]);
}

#[test]
fn narma2_regressors_fit_narma2_exactly() {
    // Weight 1 so the oracle sees u_k itself; λ = 0: plain least squares.
    let text = Scenario::around("narma2-regressors")
        .parameters("scale = 0.2")
        .drive("inputs = [\"u\"]\namplitude = 1.0\nweights = [1.0]")
        .nodes(&["x"])
        .lambda("0")
        .toml();
    let record = run("narma2", &text);
    let nmse = target(&record, "NARMA2")["readout"]["nmse_var"]
        .as_f64()
        .unwrap();
    assert!(nmse < 1e-8, "NARMA2 NMSE_var = {nmse}");
    // The same nodes cannot emulate NARMA3: the check discriminates.
    let nmse3 = target(&record, "NARMA3")["readout"]["nmse_var"]
        .as_f64()
        .unwrap();
    assert!(nmse3 > 1e-3, "NARMA3 NMSE_var = {nmse3}");
}

#[test]
fn input_independent_noise_has_no_memory() {
    let text = Scenario::around("noise")
        .parameters("seed = 5")
        .nodes(&["x"])
        .lambda(AUTO)
        .toml();
    let record = run("noise", &text);
    let raw = capacity(&record, "capacity_raw");
    let c = capacity(&record, "capacity");
    assert!(raw[0] < 0.1, "raw C_1 summed over delays = {}", raw[0]);
    assert!(c[0] < 0.1, "C_1 = {}", c[0]);
    // The mean-only baseline predicts a constant, so its MF is exactly 0.
    assert_eq!(
        target(&record, "NARMA2")["mean_only"]["mf"].as_f64(),
        Some(0.0)
    );
}

#[test]
fn esn_has_plausible_memory_and_beats_the_input_only_readout() {
    let text = Scenario::around("esn")
        .parameters("n = 100, spectral_radius = 0.9, seed = 3")
        .drive(ESN_DRIVE)
        .nodes(&["x[0..100]"])
        .lambda(AUTO)
        .toml();
    let record = run("esn", &text);
    let c = capacity(&record, "capacity");
    assert!((5.0..=40.0).contains(&c[0]), "ESN C_1 = {}", c[0]);
    let narma2 = target(&record, "NARMA2");
    let esn = narma2["readout"]["nmse_var"].as_f64().unwrap();
    let input_only = narma2["input_only"]["nmse_var"].as_f64().unwrap();
    assert!(
        esn < 0.5 * input_only,
        "ESN NARMA2 NMSE_var {esn} vs input-only {input_only}"
    );
}

/// Tasks are selected, not renamed: `outputs` keeps exactly the named
/// targets, under the plugin's names, with the scores the full run gives
/// them (each target is fitted on its own).
#[test]
fn selected_narma_targets_are_exactly_those_named() {
    let full = Scenario::around("delay-line")
        .parameters("taps = 20")
        .nodes(&["y"])
        .lambda("1e-6");
    let selected = full
        .clone()
        .tasks([
            Task::narma().outputs(&["NARMA10", "NARMA2"]),
            Task::legendre(10, 51),
        ])
        .toml();
    let full = full.toml();
    assert_ne!(full, selected);
    let all = run("select-all", &full);
    let some = run("select-two", &selected);
    let names: Vec<&str> = some["targets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["NARMA10", "NARMA2"]);
    assert_eq!(all["targets"].as_array().unwrap().len(), 9);
    for name in names {
        assert_eq!(
            target(&some, name)["readout"],
            target(&all, name)["readout"],
            "{name}"
        );
    }
}

/// The old positional `names` key is refused at its line, pointing to `outputs`;
/// a node index past the resolved length is refused at its key.
#[test]
fn renaming_and_out_of_range_nodes_are_located_errors() {
    let (physrc, _) = build();
    let base = Scenario::around("delay-line")
        .parameters("taps = 20")
        .nodes(&["y[20]"])
        .lambda("1e-6")
        .toml();
    let dir = tempdir("selection-errors");
    let plan = |name: &str, text: &str| {
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, text).unwrap();
        let out = Command::new(&physrc)
            .args(["run".as_ref(), file.as_os_str(), "--output".as_ref()])
            .arg(dir.join(name))
            .output()
            .unwrap();
        assert!(!out.status.success());
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let e = plan("node", &base);
    assert!(
        e.contains("readout.nodes") && e.contains("index 20") && e.contains("'y' has 20"),
        "{e}"
    );
    let renamed = base.replace("\"y[20]\"", "\"y\"").replacen(
        "plugin = \"narma\"\n",
        "plugin = \"narma\"\nnames = [\"NARMA2\"]\n",
        1,
    );
    let e = plan("names", &renamed);
    assert!(e.contains("task.0.names") && e.contains("outputs"), "{e}");
    let line = 1 + renamed
        .lines()
        .position(|l| l.starts_with("names"))
        .unwrap();
    assert!(
        e.contains(&format!("names.toml:{line}:")),
        "located at line {line}: {e}"
    );
}
