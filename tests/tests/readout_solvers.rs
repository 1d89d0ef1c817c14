//! The readout's answer must not depend on the linear-algebra path: the
//! arm at A = 1 (where its Gram matrix is worst conditioned: most of its
//! 90 directions lie under the noise floor), read through its tips, fitted
//! once through the Gram's eigendecomposition and once through an SVD of
//! the node matrix with cross-validation by explicit refits. Every MF and
//! NMSE must agree to 1e-6, and so must the chosen λ.

mod common;

use common::Scenario;
use serde_json::Value;

fn arm_scenario(extra_readout: &str) -> String {
    Scenario::around("cc-arm")
        .seed(2018)
        .drive(
            "inputs = [\"pressure[0]\", \"pressure[1]\", \"pressure[2]\"]\n\
             amplitude = 1.0\noffset = 100e3\nunit = 100e3",
        )
        .timing(0.5, 10)
        .nodes(&["tip[0..9]"])
        .lambda("\"auto\"")
        .readout(extra_readout)
        .phases(500, 2000, 2500)
        .toml()
}

fn numbers(record: &Value) -> (Vec<(String, f64, f64)>, Vec<f64>) {
    let targets = record["targets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            (
                t["name"].as_str().unwrap().to_string(),
                t["readout"]["nmse_paper"].as_f64().unwrap(),
                t["lambda"].as_f64().unwrap(),
            )
        })
        .collect();
    let mf = record["capacities"][0]["mf"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|row| row.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()))
        .collect();
    (targets, mf)
}

#[test]
fn gram_and_svd_solvers_agree_on_every_mf_and_nmse_on_the_arm_at_a_1() {
    let (gram, _) = common::run_one("solvers-gram", &arm_scenario("solver = \"gram\""));
    let (svd, _) = common::run_one("solvers-svd", &arm_scenario("solver = \"svd\""));
    let (gram_targets, gram_mf) = numbers(&gram);
    let (svd_targets, svd_mf) = numbers(&svd);
    assert_eq!(gram_targets.len(), 9, "NARMA2..10");
    assert_eq!(gram_mf.len(), 10 * 51);
    for ((name, a, la), (_, b, lb)) in gram_targets.iter().zip(&svd_targets) {
        assert!((a - b).abs() <= 1e-6 * a.abs(), "{name}: NMSE {a} vs {b}");
        assert_eq!(la, lb, "{name}: λ");
    }
    let worst = gram_mf
        .iter()
        .zip(&svd_mf)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst <= 1e-6, "largest MF difference {worst:e}");
    // Not vacuous: the arm at A = 1 remembers a few steps.
    assert!(gram_mf[0] > 0.5 && gram_mf.iter().sum::<f64>() > 3.0);
}

/// The 64-tap delay line (C_1 = 51 exactly when read clean) read through
/// sensor noise: the capacity falls, by the same amount on every run.
fn noisy_delay_line(noise: &str) -> String {
    Scenario::around("delay-line")
        .parameters("taps = 64")
        .nodes(&["y"])
        .lambda("\"auto\"")
        .readout(&format!("noise = {noise}"))
        .toml()
}

#[test]
fn sensor_noise_lowers_the_delay_lines_capacity_reproducibly() {
    let c1 = |record: &Value| record["capacities"][0]["capacity"][0].as_f64().unwrap();
    let (clean, _) = common::run_one("noise-clean", &noisy_delay_line("{ std = 0.0 }"));
    let (noisy, _) = common::run_one("noise-a", &noisy_delay_line("{ relative = 0.3 }"));
    let (again, _) = common::run_one("noise-b", &noisy_delay_line("{ relative = 0.3 }"));
    let (other, _) = common::run_one("noise-c", &noisy_delay_line("{ relative = 0.3, seed = 1 }"));
    assert!(
        (c1(&clean) - 51.0).abs() < 0.01,
        "clean C_1 = {}",
        c1(&clean)
    );
    // Noise of 0.3 of each tap's spread: each tap's MF is at most 1/(1 + 0.09).
    assert!(
        c1(&noisy) < 51.0 / 1.09 + 0.5 && c1(&noisy) > 30.0,
        "{}",
        c1(&noisy)
    );
    assert_eq!(c1(&noisy), c1(&again));
    assert_ne!(c1(&noisy), c1(&other));
}
