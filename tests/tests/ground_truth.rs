//! Ground truth for the readout and metrics pipeline: reservoirs whose
//! scores are known before the run (a delay line, the exact NARMA2
//! regressors, pure noise, an echo state network), run end to end through
//! `physrc run` as a user would.

mod common;

use common::{build, tempdir};
use serde_json::Value;
use std::process::Command;

/// A scenario around a model, with NARMA and Legendre tasks.
fn scenario(model: &str, model_params: &str, drive: &str, nodes: &str, lambda: &str) -> String {
    format!(
        r#"seed = 11
[model]
plugin = "{model}"
parameters = {{ {model_params} }}
[input]
plugin = "random-input"
[drive]
{drive}
[timing]
tau = 1.0
samples_per_step = 1
[readout]
nodes = [{nodes}]
lambda = {lambda}
[[task]]
plugin = "narma"
[[task]]
plugin = "legendre"
capacity = {{ degrees = 10, delays = 51 }}
"#
    )
}

/// Run a scenario and return its one trial record.
fn run(name: &str, text: &str) -> Value {
    let (physrc, oracles) = build();
    let dir = tempdir(&format!("ground-truth-{name}"));
    let file = dir.join("scenario.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let result = Command::new(physrc)
        .arg("run")
        .arg(&file)
        .arg("--output")
        .arg(&out)
        .arg("--quiet")
        .env("PHYSRC_PLUGIN_PATH", oracles)
        .output()
        .expect("physrc runs");
    assert!(
        result.status.success(),
        "physrc run failed: {}",
        String::from_utf8_lossy(&result.stderr)
    );
    let log = std::fs::read_to_string(out.join("trials.jsonl")).unwrap();
    let record: Value = serde_json::from_str(log.lines().next().expect("one record")).unwrap();
    assert_eq!(record["status"], "ok", "{record}");
    record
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

#[test]
fn delay_line_recalls_exactly_51_delays_and_nothing_nonlinear() {
    let text = scenario(
        "delay-line",
        "taps = 64",
        "inputs = [\"u\"]\namplitude = 1.0",
        "\"y\"",
        "\"auto\"",
    );
    let record = run("delay-line", &text);
    let c = capacity(&record, "capacity");
    assert!((c[0] - 51.0).abs() < 0.01, "C_1 = {}", c[0]);
    let higher: f64 = c[1..].iter().sum();
    assert!(higher <= 0.05, "C_2..C_10 = {higher}");
}

#[test]
fn narma2_regressors_fit_narma2_exactly() {
    // Weight 1 so the oracle sees u_k itself; λ = 0: plain least squares.
    let text = scenario(
        "narma2-regressors",
        "scale = 0.2",
        "inputs = [\"u\"]\namplitude = 1.0\nweights = [1.0]",
        "\"x\"",
        "0",
    );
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
    let text = scenario(
        "noise",
        "seed = 5",
        "inputs = [\"u\"]\namplitude = 1.0",
        "\"x\"",
        "\"auto\"",
    );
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
    let text = scenario(
        "esn",
        "n = 100, spectral_radius = 0.9, seed = 3",
        "inputs = [\"u\"]\namplitude = 1.0\noffset = -0.5",
        "\"x[0..100]\"",
        "\"auto\"",
    );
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
    let full = scenario(
        "delay-line",
        "taps = 20",
        "inputs = [\"u\"]\namplitude = 1.0",
        "\"y\"",
        "1e-6",
    );
    let selected = full.replacen(
        "plugin = \"narma\"\n",
        "plugin = \"narma\"\noutputs = [\"NARMA10\", \"NARMA2\"]\n",
        1,
    );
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
    let base = scenario(
        "delay-line",
        "taps = 20",
        "inputs = [\"u\"]\namplitude = 1.0",
        "\"y[20]\"",
        "1e-6",
    );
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
