//! Ground truths of the analysis on synthetic node matrices (no plugins):
//! reservoirs whose capacities are known exactly. The end-to-end versions
//! through `physrc run` are in tests/tests/ground_truth.rs.

use super::*;
use nalgebra::DMatrix;
use physrc_prng::Xoshiro256StarStar;

/// The paper's phases: 500 washout rows, 4500 analysed.
const WASHOUT: usize = 500;
const STEPS: usize = 5000;

fn input(seed: u64) -> Vec<f64> {
    let mut rng = Xoshiro256StarStar::seed_from_u64(seed);
    (0..STEPS).map(|_| rng.next_f64()).collect()
}

fn s(u: &[f64], k: usize, d: usize) -> f64 {
    if k >= d {
        2.0 * u[k - d] - 1.0
    } else {
        0.0
    }
}

fn nodes(n: usize, f: impl Fn(usize, usize) -> f64) -> DMatrix<f64> {
    DMatrix::from_fn(STEPS, n, f)
}

fn spec(threshold: Threshold) -> IpcSpec {
    IpcSpec {
        threshold,
        ..IpcSpec::default()
    }
}

fn run(spec: &IpcSpec, u: &[f64], x: &DMatrix<f64>) -> Ipc {
    analyse(spec, u, x, WASHOUT)
}

/// Σ C over terms whose label matches `keep`: from `strongest` (make it
/// list every significant term).
fn sum_where(ipc: &Ipc, keep: impl Fn(&StrongTerm) -> bool) -> f64 {
    assert!(ipc.strongest.len() == ipc.significant, "list every term");
    ipc.strongest
        .iter()
        .filter(|t| keep(t))
        .map(|t| t.capacity)
        .sum()
}

fn all_terms(threshold: Threshold) -> IpcSpec {
    IpcSpec {
        strongest: 10_000,
        ..spec(threshold)
    }
}

#[test]
fn delay_line_has_capacity_one_at_each_tap_and_nothing_else() {
    let u = input(1);
    let taps = 20;
    let x = nodes(taps, |k, i| u[k.saturating_sub(i)]);
    let ipc = run(&spec(Threshold::Robust), &u, &x);
    assert_eq!(ipc.rank, taps);
    assert!(
        (ipc.total - taps as f64).abs() < 1e-6,
        "C_tot = {}",
        ipc.total
    );
    assert!((ipc.by_degree[0] - taps as f64).abs() < 1e-6);
    for d in 0..taps {
        assert!(
            (ipc.by_depth[d] - 1.0).abs() < 1e-6,
            "depth {d}: {}",
            ipc.by_depth[d]
        );
    }
    assert!(ipc.by_depth[taps..].iter().all(|&c| c == 0.0));
    assert!(ipc.total <= ipc.rank as f64 + ipc.noise);
}

#[test]
fn linear_reservoir_is_all_degree_one_and_fills_its_rank() {
    // Diagonal linear filters x_i,k = a_i x_i,k−1 + s_k: fading memory,
    // so the degree-1 capacities sum to the rank.
    let u = input(2);
    let poles = [-0.6, -0.4, -0.2, 0.0, 0.2, 0.4, 0.6, 0.7];
    let mut x = DMatrix::zeros(STEPS, poles.len());
    for k in 0..STEPS {
        for (i, a) in poles.iter().enumerate() {
            let prev = if k > 0 { x[(k - 1, i)] } else { 0.0 };
            x[(k, i)] = a * prev + s(&u, k, 0);
        }
    }
    let ipc = run(&spec(Threshold::Robust), &u, &x);
    let r = ipc.rank as f64;
    assert_eq!(ipc.rank, poles.len());
    assert!(
        ipc.total >= 0.97 * r && ipc.total <= r + ipc.noise,
        "C_tot = {} (r = {r}, noise {})",
        ipc.total,
        ipc.noise
    );
    assert!(
        ipc.by_degree[1..].iter().sum::<f64>() < 0.02,
        "{:?}",
        ipc.by_degree
    );
}

#[test]
fn a_cross_term_node_has_capacity_one_for_that_term_only() {
    let u = input(3);
    // Node 0 is exactly P̃1(s_{k−1})·P̃1(s_{k−2}) (up to scale); node 1 is s_k².
    let x = nodes(2, |k, i| match i {
        0 => s(&u, k, 1) * s(&u, k, 2),
        _ => s(&u, k, 0).powi(2),
    });
    let ipc = run(&all_terms(Threshold::Robust), &u, &x);
    let mut found: Vec<String> = ipc.strongest.iter().map(|t| t.label.clone()).collect();
    found.sort();
    assert_eq!(found, ["P1(k-1)·P1(k-2)", "P2(k-0)"], "{:?}", ipc.strongest);
    assert!(ipc
        .strongest
        .iter()
        .all(|t| (t.capacity - 1.0).abs() < 1e-9));
    assert!((ipc.total - 2.0).abs() < 1e-9);
    assert!((ipc.by_degree[1] - 2.0).abs() < 1e-9);
}

#[test]
fn pure_noise_stays_below_the_false_positive_budget() {
    let u = input(4);
    let mut rng = Xoshiro256StarStar::seed_from_u64(99);
    let x = DMatrix::from_fn(STEPS, 50, |_, _| rng.next_f64());
    for rule in [Threshold::Robust, Threshold::Chi2, Threshold::Surrogate] {
        let ipc = run(&spec(rule), &u, &x);
        assert_eq!(ipc.rank, 50);
        // Expected false positives: p × functions × a capacity at the threshold.
        let budget = (spec(rule).p_value * ipc.functions_evaluated as f64).max(1.0) * 0.05;
        assert!(
            ipc.total <= budget,
            "{rule:?}: C_tot = {} > {budget}",
            ipc.total
        );
        assert!(
            ipc.total_raw > 1.0,
            "the raw sum holds the noise: {}",
            ipc.total_raw
        );
    }
}

/// Nodes that are smooth functions of (s_k, s_{k−1}) only: every product
/// involving an older delay has capacity exactly 0, yet many of them are
/// uncorrelated-but-dependent on the nodes.
fn two_delay_features(u: &[f64], n: usize) -> DMatrix<f64> {
    let mut rng = Xoshiro256StarStar::seed_from_u64(5);
    let w: Vec<[f64; 3]> = (0..n)
        .map(|_| {
            [
                rng.uniform(-2.0, 2.0),
                rng.uniform(-2.0, 2.0),
                rng.uniform(-1.0, 1.0),
            ]
        })
        .collect();
    nodes(n, |k, i| {
        (w[i][0] * s(u, k, 0) + w[i][1] * s(u, k, 1) + w[i][2]).tanh()
    })
}

#[test]
fn uncorrelated_but_dependent_terms_fool_the_plain_chi2_rule_but_not_the_robust_one() {
    let u = input(6);
    let x = two_delay_features(&u, 60);
    let older = |t: &StrongTerm| t.factors.iter().any(|f| f.delay >= 2);
    let robust = run(&all_terms(Threshold::Robust), &u, &x);
    let chi2 = run(&all_terms(Threshold::Chi2), &u, &x);
    let spurious_robust = sum_where(&robust, older);
    let spurious_chi2 = sum_where(&chi2, older);
    // The true capacity of every term with a delay ≥ 2 is 0.
    assert!(
        spurious_robust < 0.3,
        "robust: {spurious_robust} on zero-capacity terms"
    );
    // Hundreds of zero-capacity terms pass the plain rule (287 of its 307
    // here); each is worth little once its bias is removed, but they add up.
    let counted_chi2 = chi2.strongest.iter().filter(|t| older(t)).count();
    assert!(
        counted_chi2 > 100 && spurious_chi2 > 1.0,
        "plain χ² should fail here: {counted_chi2} terms, {spurious_chi2}"
    );
    let r = robust.rank as f64;
    assert!(
        robust.total <= r + robust.noise,
        "C_tot = {} > r = {r} + {}",
        robust.total,
        robust.noise
    );
    // The real part: the 2 + 3 + 4 + 5 + 6 = 20 polynomials of
    // (s_k, s_{k−1}) up to degree 5, each held almost exactly by 60 smooth
    // features, are all found.
    let kept = robust.total - spurious_robust;
    assert!(
        (19.5..=20.0 + robust.noise).contains(&kept),
        "robust keeps {kept} of the 20 real terms"
    );
}
