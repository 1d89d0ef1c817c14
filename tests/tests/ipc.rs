//! Ground truth for the information processing capacity analysis
//! (`[capacity]`), end to end through `physrc run`: reservoirs whose
//! capacities are known (a delay line, a linear reservoir, a cross-term
//! node, pure noise), the tanh ESN against its node count, the bound
//! C_tot ≤ rank on the ESN and the arm, and the single-delay terms against
//! the `legendre` task's MF.

mod common;

use common::{Scenario, ESN_DRIVE};
use serde_json::Value;

/// A one-trial scenario at the paper's phases with a `[capacity]` section.
fn scenario(model: &str, params: &str, drive: &str, node: &str, capacity: &str) -> String {
    Scenario::around(model)
        .parameters(params)
        .drive(drive)
        .nodes(&[node])
        .lambda("\"auto\"")
        .section("capacity", capacity)
        .toml()
}

/// Run and return the one record's `ipc` and the whole record.
fn run(name: &str, text: &str) -> (Value, Value) {
    let (record, stdout) = common::run_one(&format!("capacity-{name}"), text);
    assert!(
        stdout.contains("C_tot = "),
        "console line missing: {stdout}"
    );
    (record["ipc"].clone(), record)
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

fn list(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(f).collect()
}

/// C_tot ≤ r + the stated noise.
fn within_rank(ipc: &Value) -> bool {
    f(&ipc["total"]) <= f(&ipc["rank"]) + f(&ipc["noise"])
}

const UNIT_DRIVE: &str = "inputs = [\"u\"]\namplitude = 1.0\nweights = [1.0]";

#[test]
fn delay_line_capacity_is_its_taps_all_degree_one_one_per_delay() {
    let text = scenario("delay-line", "taps = 64", UNIT_DRIVE, "y", "");
    let (ipc, _) = run("delay-line", &text);
    assert_eq!(ipc["rank"], 64);
    assert!((f(&ipc["total"]) - 64.0).abs() < 1e-6, "{ipc}");
    let by_degree = list(&ipc["by_degree"]);
    assert!((by_degree[0] - 64.0).abs() < 1e-6 && by_degree[1..].iter().all(|&c| c == 0.0));
    let depth = list(&ipc["by_depth"]);
    assert!(
        depth[..64].iter().all(|c| (c - 1.0).abs() < 1e-6),
        "{depth:?}"
    );
    assert!(depth[64..].iter().all(|&c| c == 0.0));
    assert!(within_rank(&ipc));
}

#[test]
fn linear_reservoir_is_all_degree_one_and_fills_its_rank() {
    let text = scenario("linear", "", UNIT_DRIVE, "x", "");
    let (ipc, _) = run("linear", &text);
    let (total, r) = (f(&ipc["total"]), f(&ipc["rank"]));
    assert_eq!(r, 8.0);
    assert!(
        total >= 0.97 * r && within_rank(&ipc),
        "C_tot = {total}, r = {r}"
    );
    let higher: f64 = list(&ipc["by_degree"])[1..].iter().sum();
    assert!(higher < 0.02, "degree ≥ 2: {higher}");
}

#[test]
fn cross_term_node_has_capacity_one_for_that_product_only() {
    let text = scenario("cross-term", "", UNIT_DRIVE, "x", "strongest = 50");
    let (ipc, _) = run("cross-term", &text);
    let strongest = ipc["strongest"].as_array().unwrap();
    assert_eq!(strongest.len(), 1, "{ipc}");
    assert_eq!(strongest[0]["label"], "P1(k-1)·P1(k-2)");
    assert!((f(&strongest[0]["capacity"]) - 1.0).abs() < 1e-9);
    assert!((f(&ipc["total"]) - 1.0).abs() < 1e-9);
    assert!((list(&ipc["by_degree"])[1] - 1.0).abs() < 1e-9);
}

#[test]
fn pure_noise_nodes_stay_below_the_false_positive_budget() {
    let text = scenario("noise", "seed = 5", UNIT_DRIVE, "x", "");
    let (ipc, _) = run("noise", &text);
    // p × functions evaluated false positives, each near the threshold (≤ 0.05).
    let budget = (f(&ipc["p_value"]) * f(&ipc["functions_evaluated"])).max(1.0) * 0.05;
    assert!(f(&ipc["total"]) <= budget, "{ipc}");
    assert!(f(&ipc["total_raw"]) > 1.0, "the raw sum keeps the noise");
}

const ESN: &str = "n = 100, spectral_radius = 0.9, input_scaling = 1.0, leak = 1.0, seed = 7";

#[test]
fn tanh_esn_fills_its_nodes_and_its_single_delay_terms_match_the_legendre_task() {
    let text = scenario("esn", ESN, ESN_DRIVE, "x[0..100]", "max_degree = 5");
    let (ipc, record) = run("esn", &text);
    let total = f(&ipc["total"]);
    let split = list(&ipc["by_degree"]);
    eprintln!("ESN N = 100: C_tot = {total:.2}, by degree {split:.2?}");
    assert!((90.0..=105.0).contains(&total), "C_tot = {total}");
    assert!(within_rank(&ipc), "{total} > rank + noise");
    // Memory and nonlinearity both: degrees 1..3 each carry a real share.
    assert!(split[..3].iter().all(|&c| c > 10.0), "{split:?}");

    // The same trial's `legendre` task: out-of-sample MF of a ridge readout
    // trained on 2000 rows. It differs from the in-sample, bias-adjusted
    // estimate by the readout's own estimation noise (≈ r/T_train = 0.05).
    let mf = record["capacities"][0]["mf"].as_array().unwrap();
    for n in 0..2 {
        let single = list(&ipc["single"][n]);
        let mf_n = list(&mf[n]);
        let d_max = single.len().min(51);
        // The search evaluates delays up to where the memory fades (34 for
        // degree 1 here); a short or empty list would compare nothing.
        assert!(
            d_max >= 10,
            "degree {}: only {d_max} delays compared",
            n + 1
        );
        for d in 0..d_max {
            let diff = single[d] - mf_n[d];
            assert!(
                diff.abs() <= 0.08,
                "degree {}, delay {d}: IPC {} vs MF {}",
                n + 1,
                single[d],
                mf_n[d]
            );
        }
        let (a, b): (f64, f64) = (single[..d_max].iter().sum(), mf_n[..d_max].iter().sum());
        assert!(
            (a - b).abs() <= 0.05 * b + 0.1,
            "degree {}: Σ IPC {a} vs Σ MF {b}",
            n + 1
        );
    }
}

#[test]
fn plain_chi2_rule_breaks_the_rank_bound_where_the_robust_rule_holds() {
    // The check above would catch the plain rule on the shipped ESN
    // scenario's trial: C_tot = 101.5 > N = r = 100 beyond its noise 0.44
    // (robust: 93.8), with 2.3 + 3.7 in degrees 4 and 5 where the robust rule
    // finds 0.06. Since each term's bias is removed with leverage-corrected
    // residuals (issue 24) the spurious terms are worth less, and on the
    // trial above (seed 11) the plain rule stays just inside the bound
    // (99.7): the bound catches it on some trials only; the false-positive
    // rate itself is tested in ipc_null.rs.
    let file = common::workspace_root().join("scenarios/esn.toml");
    let text = std::fs::read_to_string(file)
        .unwrap()
        .replace("max_degree = 5", "max_degree = 5\nthreshold = \"chi2\"");
    assert!(text.contains("threshold = \"chi2\""));
    let (ipc, _) = run("esn-chi2", &text);
    assert!(
        !within_rank(&ipc),
        "plain χ²: C_tot = {} (r = {})",
        ipc["total"],
        ipc["rank"]
    );
}

#[test]
fn cc_arm_capacity_stays_within_its_rank() {
    // The shipped one-point scenario of the paper's Fig. 3 case, plus the analysis.
    let file = common::workspace_root().join("scenarios/cc-arm-a6-tau1.toml");
    let text = std::fs::read_to_string(file).unwrap() + "\n[capacity]\nmax_degree = 5\n";
    let (ipc, _) = run("cc-arm", &text);
    let (total, r) = (f(&ipc["total"]), f(&ipc["rank"]));
    eprintln!(
        "cc-arm (6, 1): C_tot = {total:.2}, r = {r}, by degree {:.2?}",
        list(&ipc["by_degree"])
    );
    assert!(
        within_rank(&ipc),
        "C_tot = {total} > r = {r} + {}",
        ipc["noise"]
    );
    // docs/method.md, "Information processing capacity": C_tot = 38.9 of r = 69
    // here (r not well defined: the spectrum runs smoothly through the
    // floor, so the record's `ratio` is null; the band is wide for that).
    assert!(
        total > 0.4 * r && total < 0.7 * r,
        "C_tot / r = {} (about 0.5 expected)",
        total / r
    );
}
