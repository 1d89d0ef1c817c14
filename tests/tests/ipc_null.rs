//! The robust capacity rule holds its stated false-positive rate on null
//! terms of real reservoirs: products whose true capacity is 0 but that
//! depend on the nodes, so the plain χ² reasoning does not cover them
//! (issue 24, item 7); and an ESN trial that broke the rank bound keeps it.
//! Nodes come from the `esn` and `cc-arm` plugins, simulated in-process;
//! the null targets are built here, so their truth is known by construction.

mod common;

use nalgebra::DMatrix;
use physrc::ipc::legendre::Table;
use physrc::ipc::nodes::Basis;
use physrc::ipc::significance::{Estimate, Residuals, Tester};
use physrc::ipc::{analyse, IpcSpec, Threshold};
use physrc::plugin::SearchPath;
use physrc::scenario::Scenario;
use physrc_prng::Xoshiro256StarStar;
use std::path::Path;

/// (u, nodes of the analysed rows, first analysed row) of trial `trial` of
/// the one-point scenario `text`.
fn simulate(text: &str, trial: u32) -> (Vec<f64>, DMatrix<f64>, usize) {
    let (physrc, oracles) = common::build();
    let search = SearchPath {
        dirs: vec![physrc.parent().unwrap().to_path_buf(), oracles],
    };
    let scenario = Scenario::parse(Path::new("null.toml"), text).unwrap();
    let point = &scenario.points().unwrap()[0];
    let plan = physrc::experiment::plan(&scenario, point, &search).unwrap();
    let data = physrc::experiment::simulate(&plan, scenario.trial_seed(point, trial)).unwrap();
    let first = plan.spec.phases.washout;
    let rows = data.nodes.nrows() - first;
    (data.u, data.nodes.rows(first, rows).into_owned(), first)
}

/// Null terms per reservoir: 15 recent factors × 200 partners × 2 degrees.
const TERMS: usize = 6000;
/// The per-term false-positive rate tested.
const P: f64 = 1e-2;

/// Term i of the null set, over the analysed rows: a recent factor of the
/// driving input, P̃_a(s_{k−d}) with a ∈ 1..=3, d ∈ 0..5 (the nodes hold it,
/// so the product's variance moves with them), times a partner P̃_b,
/// b ∈ {1, 2}, that the nodes cannot know: half of the partners are delays
/// 0..100 of an *independent* input sequence, half are delays 200..300 of
/// the driving input, far beyond either reservoir's memory (the ESN's
/// degree-1 memory ends near 35 steps, the arm's at A = 1, τ = 0.125 s
/// sooner). E[partner | nodes, recent] = 0, so the true capacity is 0.
fn null_term(i: usize, drive: &Table, other: &Table, first: usize, out: &mut [f64]) {
    let (a, d) = (1 + i % 3, (i / 3) % 5);
    let j = i / 15;
    let (b, lag) = (1 + j % 2, j / 2);
    let recent = &drive.degree(a)[first - d..];
    let partner = if lag < 100 {
        &other.degree(b)[first - lag..]
    } else {
        &drive.degree(b)[first - 100 - lag..]
    };
    for (k, v) in out.iter_mut().enumerate() {
        *v = recent[k] * partner[k];
    }
    let mean = out.iter().sum::<f64>() / out.len() as f64;
    out.iter_mut().for_each(|v| *v -= mean);
}

/// How many of the [`TERMS`] null terms the robust rule at [`P`] counts.
fn false_positives(basis: &Basis, u: &[f64], first: usize, residuals: Residuals) -> usize {
    let mut rng = Xoshiro256StarStar::seed_from_u64(77);
    let independent: Vec<f64> = (0..u.len()).map(|_| rng.next_f64()).collect();
    let (drive, other) = (Table::new(u, 3), Table::new(&independent, 2));
    let mut tester = Tester::new(Threshold::Robust, basis, P);
    tester.residuals = residuals;
    let t = basis.rows();
    let mut count = 0;
    for block in (0..TERMS).collect::<Vec<_>>().chunks(256) {
        let mut z = DMatrix::zeros(t, block.len());
        for (c, &i) in block.iter().enumerate() {
            null_term(i, &drive, &other, first, z.column_mut(c).as_mut_slice());
        }
        let beta = &basis.qt * &z;
        let estimates: Vec<Estimate> = (0..block.len())
            .map(|c| Estimate::new(beta.column(c).norm_squared() / z.column(c).norm_squared()))
            .collect();
        let significant = tester.significant(basis, &z, &beta, &estimates, 2);
        count += significant.into_iter().filter(|&s| s).count();
    }
    count
}

/// The rule must hold 1.5 × P. With 6000 terms a rule at exactly P counts
/// 60 ± 7.7 (binomial), so the limit of 90 is 3.9 standard deviations above
/// it (a chance of ~1e-4 to fail if the terms were independent; they share
/// the nodes, so somewhat more), and a rule at 2 × P (120 ± 11) would stay
/// under it with a chance of ~0.3 %. Each reservoir is checked at the
/// analysis's rank cut and with the cut at 10⁻¹⁸ (where the analysis used
/// to cut: σ ≥ 10⁻⁹ of a unit-norm column), which keeps the tiny directions
/// that give the arm rows of high leverage. The fitted-residual (HC0) rule
/// of before at that cut is the control: it must fail here, or the test
/// could not tell a broken rule from a good one.
fn check(name: &str, text: &str) {
    let (u, x, first) = simulate(text, 0);
    let limit = (1.5 * P * TERMS as f64) as usize;
    let at_floor = Basis::new(&x);
    let old_cut = Basis::with_floor(&x, 1e-18);
    let max_leverage = |b: &Basis| b.leverage.iter().copied().fold(0.0, f64::max);
    let mut report = Vec::new();
    for (basis, cut) in [(&at_floor, "floor"), (&old_cut, "1e-18")] {
        for residuals in [Residuals::Null, Residuals::Fitted] {
            let n = false_positives(basis, &u, first, residuals);
            report.push(format!(
                "{name} cut {cut} (r = {}, max leverage {:.2}) {residuals:?}: {n}/{TERMS} = {:.2} × p",
                basis.rank(),
                max_leverage(basis),
                n as f64 / (P * TERMS as f64)
            ));
            eprintln!("{}", report.last().unwrap());
            match (residuals, cut) {
                (Residuals::Null, _) => assert!(n <= limit, "{}", report.join("\n")),
                (Residuals::Fitted, "1e-18") => assert!(
                    n > limit,
                    "the old rule should fail here: {}",
                    report.join("\n")
                ),
                _ => {}
            }
        }
    }
}

#[test]
fn robust_rule_holds_its_p_on_null_terms_of_an_esn() {
    let text =
        std::fs::read_to_string(common::workspace_root().join("scenarios/esn.toml")).unwrap();
    check("esn", &text);
}

#[test]
fn robust_rule_holds_its_p_on_null_terms_of_the_arm() {
    // The one-point Fig. 3 scenario moved to (A, τ) = (1, 0.125 s), where
    // the arm barely moves and its 90 tip nodes span few directions, and
    // to (6, 0.125 s), where it has rows of leverage 0.93 (1.00 at the old
    // cut) and the old rule counted null terms at 9–24 × p.
    let base =
        std::fs::read_to_string(common::workspace_root().join("scenarios/cc-arm-a6-tau1.toml"))
            .unwrap();
    for amplitude in ["1.0", "6.0"] {
        let text = base
            .replace("amplitude = 6.0", &format!("amplitude = {amplitude}"))
            .replace("tau = 1.0", "tau = 0.125");
        assert!(text.contains(&format!("amplitude = {amplitude}")) && text.contains("tau = 0.125"));
        check(&format!("arm (A = {amplitude}, τ = 0.125 s)"), &text);
    }
}

#[test]
fn an_esn_trial_that_broke_the_rank_bound_keeps_it() {
    // Trial 4 of scenarios/esn.toml (input weight 0.417) reported
    // C_tot = 100.51 > N = r = 100 + noise 0.33: the adjusted R² removed the
    // in-sample bias of an equal-variance residual, and the products whose
    // residual is larger at high-leverage rows carry more (significance.rs).
    // Of the excess over today's 98.82, about 1.2–1.3 was that bias and
    // 0.4–0.5 the terms the old rule let through (367 terms then, 349 now).
    let text =
        std::fs::read_to_string(common::workspace_root().join("scenarios/esn.toml")).unwrap();
    let (u, x, first) = simulate(&text, 4);
    let mut nodes = DMatrix::zeros(first + x.nrows(), x.ncols());
    nodes.rows_mut(first, x.nrows()).copy_from(&x);
    let spec = IpcSpec {
        strongest: 10_000,
        ..IpcSpec::default()
    };
    let ipc = analyse(&spec, &u, &nodes, first);
    let (t, r) = (ipc.rows as f64, ipc.rank as f64);
    assert_eq!(ipc.rank, 100);
    assert_eq!(ipc.strongest.len(), ipc.significant, "every term listed");
    // The control: the same counted terms, valued with the adjusted R².
    let equal_variance: f64 = ipc
        .strongest
        .iter()
        .map(|term| (1.0 - (1.0 - term.raw) * (t - 1.0) / (t - r - 1.0)).clamp(0.0, 1.0))
        .sum();
    eprintln!(
        "esn trial 4: C_tot = {:.3} (noise {:.3}), with the adjusted R² {equal_variance:.3}, {} terms",
        ipc.total, ipc.noise, ipc.significant
    );
    assert!(
        ipc.total <= r + ipc.noise,
        "C_tot = {} > r + {}",
        ipc.total,
        ipc.noise
    );
    assert!(
        equal_variance > ipc.total + 0.5,
        "the adjusted R² should carry the bias here: {equal_variance} vs {}",
        ipc.total
    );
}
