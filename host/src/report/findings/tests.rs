//! The findings' criteria on synthetic aggregates: a paper-like grid where
//! all hold, then one perturbation per finding that breaks it.

use super::*;
use crate::report::aggregate::{CapacityAgg, ScoreAgg, TargetAgg, AMPLITUDE_KEY, TAU_KEY};
use crate::report::stats::Stat;
use std::collections::BTreeMap;

const AMPS: [f64; 6] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
const TAUS: [f64; 7] = [0.125, 0.25, 0.5, 1.0, 2.0, 3.0, 4.0];
const NARMA: [&str; 4] = ["NARMA2", "NARMA3", "NARMA4", "NARMA5"];
const DEGREES: usize = 8;

fn stat(mean: f64) -> Stat {
    Stat {
        mean,
        std: 0.0,
        n: 3,
    }
}

fn score(paper: f64, var: f64) -> ScoreAgg {
    ScoreAgg {
        nmse_paper: stat(paper),
        nmse_var: stat(var),
        mf: stat(0.5),
    }
}

pub(super) type Nmse<'a> = &'a dyn Fn(&str, f64, f64) -> (f64, f64);
pub(super) type Cap<'a> = &'a dyn Fn(usize, f64, f64) -> f64;

/// A synthetic point: NMSE (paper, var) per NARMA target, C_n per degree,
/// and MF split as `mf0` of C_n at d = 0 and the rest at d = 1.
pub(super) fn point(index: usize, a: f64, tau: f64, nmse: Nmse, cap: Cap, mf0: f64) -> PointAgg {
    let mut point = BTreeMap::new();
    point.insert(AMPLITUDE_KEY.to_string(), toml::Value::Float(a));
    point.insert(TAU_KEY.to_string(), toml::Value::Float(tau));
    let caps: Vec<f64> = (1..=DEGREES).map(|n| cap(n, a, tau)).collect();
    PointAgg {
        index,
        label: format!("A={a},tau={tau}"),
        point,
        amplitude: a,
        tau,
        ok: 3,
        failed: 0,
        errors: vec![],
        targets: NARMA
            .iter()
            .map(|name| {
                let (p, v) = nmse(name, a, tau);
                TargetAgg {
                    name: name.to_string(),
                    task: "narma".into(),
                    readout: score(p, v),
                    mean_only: score(1e-2, 1.0),
                    input_only: score(5e-3, 0.6),
                    lambda: stat(1e-6),
                }
            })
            .collect(),
        capacities: vec![CapacityAgg {
            task: "legendre".into(),
            degrees: DEGREES,
            delays: 3,
            capacity: caps.iter().map(|&c| stat(c)).collect(),
            raw: caps.iter().map(|&c| stat(c + 0.02)).collect(),
            mf_threshold: 0.006,
            input_only: caps.iter().map(|_| stat(0.0)).collect(),
            mean_only: caps.iter().map(|_| stat(0.0)).collect(),
            mf: caps
                .iter()
                .map(|&c| vec![stat(mf0 * c), stat((1.0 - mf0) * c), stat(0.0)])
                .collect(),
        }],
        ipc: None,
    }
}

fn l2(tau: f64) -> f64 {
    tau.log2()
}

/// Paper-like NMSE: NARMA3 best at τ = 1; the others at τ = 0.125, NARMA2
/// with a second dip at τ = 1; A matters little. NMSE_var is 1000× larger
/// and shaped the same.
pub(super) fn paper_nmse(name: &str, a: f64, tau: f64) -> (f64, f64) {
    let decades = match name {
        "NARMA3" => l2(tau).abs(),
        "NARMA2" => (l2(tau) + 3.0).min(0.5 + l2(tau).abs()),
        _ => l2(tau) + 3.0,
    } + 0.01 * (6.0 - a);
    let v = 1e-4 * 10f64.powf(decades / 2.0);
    (v, 1000.0 * v)
}

/// Paper-like capacities: C_1 peaks at τ = 0.125, C_2 at τ = 0.5, C_4..6 at
/// A = 6, τ = 4; C_n ≈ 0 for n ≥ 7.
pub(super) fn paper_cap(n: usize, a: f64, tau: f64) -> f64 {
    match n {
        1 => 5.0 - (l2(tau) + 3.0).abs() * 0.5 + 0.01 * a,
        2 => 2.0 - (l2(tau) + 1.0).abs() * 0.2,
        3 => 0.5,
        4..=6 => 0.02 * a * tau,
        _ => 0.01,
    }
}

pub(super) fn grid_with(nmse: Nmse, cap: Cap, mf0: f64) -> Vec<PointAgg> {
    let mut v = Vec::new();
    for &tau in &TAUS {
        for &a in &AMPS {
            v.push(point(v.len(), a, tau, nmse, cap, mf0));
        }
    }
    v
}

/// Per finding: (the verdict, its second reading's verdict if any).
fn verdicts(points: &[PointAgg]) -> Vec<(Verdict, Option<Verdict>)> {
    let refs: Vec<&PointAgg> = points.iter().collect();
    evaluate(&refs)
        .into_iter()
        .map(|f| (f.check.verdict, f.alt.map(|a| a.check.verdict)))
        .collect()
}

fn verdict(points: &[PointAgg], id: u8) -> Verdict {
    verdicts(points)[id as usize - 1].0
}

#[test]
fn paper_like_grid_reproduces_every_finding() {
    let points = grid_with(&paper_nmse, &paper_cap, 0.8);
    let refs: Vec<&PointAgg> = points.iter().collect();
    for f in evaluate(&refs) {
        assert_eq!(
            f.check.verdict,
            Verdict::Reproduced,
            "finding {}: {}",
            f.id,
            f.check.evidence
        );
        if let Some(a) = f.alt {
            assert_eq!(
                a.check.verdict,
                Verdict::Reproduced,
                "finding {} ({}): {}",
                f.id,
                a.label,
                a.check.evidence
            );
        }
    }
}

#[test]
fn finding_1_fails_when_narma3_is_best_elsewhere() {
    let nmse = |name: &str, a: f64, tau: f64| {
        let (p, v) = paper_nmse(name, a, tau);
        if name == "NARMA3" && tau == 2.0 {
            (p * 1e-3, v)
        } else {
            (p, v)
        }
    };
    let points = grid_with(&nmse, &paper_cap, 0.8);
    assert_eq!(verdicts(&points)[0], (Verdict::NotReproduced, None));
}

#[test]
fn finding_2_fails_when_one_order_is_best_elsewhere() {
    let nmse = |name: &str, a: f64, tau: f64| {
        let (p, v) = paper_nmse(name, a, tau);
        if name == "NARMA5" && tau == 0.25 && a == 3.0 {
            (p * 1e-3, v * 1e-3)
        } else {
            (p, v)
        }
    };
    let points = grid_with(&nmse, &paper_cap, 0.8);
    assert_eq!(verdicts(&points)[1], (Verdict::NotReproduced, None));
}

#[test]
fn finding_3_fails_when_narma2_is_poor_at_tau_1() {
    let nmse = |name: &str, a: f64, tau: f64| {
        let (p, v) = paper_nmse(name, a, tau);
        if name == "NARMA2" && tau == 1.0 {
            (p * 1e3, v * 1e3)
        } else {
            (p, v)
        }
    };
    let points = grid_with(&nmse, &paper_cap, 0.8);
    // Neither reading holds: τ = 1 ranks last.
    assert_eq!(
        verdicts(&points)[2],
        (Verdict::NotReproduced, Some(Verdict::NotReproduced))
    );
    // The others do not depend on it.
    assert_eq!(verdict(&points, 1), Verdict::Reproduced);
}

#[test]
fn finding_4_fails_when_amplitude_dominates() {
    let nmse = |name: &str, a: f64, tau: f64| {
        let (p, v) = paper_nmse(name, a, tau);
        let f = 10f64.powf(2.0 * a);
        (p * f, v * f)
    };
    let points = grid_with(&nmse, &paper_cap, 0.8);
    assert_eq!(verdict(&points, 4), Verdict::NotReproduced);
}

#[test]
fn finding_5_fails_when_a_high_degree_has_capacity() {
    let cap = |n: usize, a: f64, tau: f64| {
        if n == 8 && a == 2.0 {
            0.3
        } else {
            paper_cap(n, a, tau)
        }
    };
    let points = grid_with(&paper_nmse, &cap, 0.8);
    assert_eq!(verdict(&points, 5), Verdict::NotReproduced);
    assert_eq!(verdict(&points, 6), Verdict::Reproduced);
    // The evidence says how much of it sits at d = 0 (0.8 of 0.3 here).
    let refs: Vec<&PointAgg> = points.iter().collect();
    let evidence = &evaluate(&refs)[4].check.evidence;
    assert!(
        evidence.contains("C_8 = 0.300")
            && evidence.contains("MF_{8,0} = 0.240 of it at d = 0 (80 %)"),
        "{evidence}"
    );
}

#[test]
fn finding_6_fails_when_c2_peaks_at_another_tau() {
    let cap = |n: usize, a: f64, tau: f64| {
        if n == 2 && tau == 4.0 {
            9.0
        } else {
            paper_cap(n, a, tau)
        }
    };
    let points = grid_with(&paper_nmse, &cap, 0.8);
    assert_eq!(verdict(&points, 6), Verdict::NotReproduced);
}

#[test]
fn finding_7_fails_when_high_degrees_peak_at_short_tau() {
    let cap = |n: usize, a: f64, tau: f64| match n {
        4..=6 => 0.02 * a / tau,
        _ => paper_cap(n, a, tau),
    };
    let points = grid_with(&paper_nmse, &cap, 0.8);
    assert_eq!(verdict(&points, 7), Verdict::NotReproduced);
    // Finding 8 looks only inside the region, where d = 0 still dominates.
    assert_eq!(verdict(&points, 8), Verdict::Reproduced);
}

#[test]
fn finding_8_fails_when_memory_is_spread_over_delays() {
    let points = grid_with(&paper_nmse, &paper_cap, 0.3);
    assert_eq!(verdict(&points, 8), Verdict::NotReproduced);
    assert_eq!(verdict(&points, 7), Verdict::Reproduced);
}

#[test]
fn a_single_point_tests_only_finding_5() {
    let points = vec![point(0, 6.0, 1.0, &paper_nmse, &paper_cap, 0.8)];
    let v = verdicts(&points);
    for (i, (verdict, alt)) in v.iter().enumerate() {
        let expected = if i == 4 {
            Verdict::Reproduced
        } else {
            Verdict::NotTestable
        };
        assert_eq!(*verdict, expected, "finding {}", i + 1);
        // Findings 3 and 6 carry a second reading, untestable here too.
        let alt_expected = [2, 5].contains(&i).then_some(Verdict::NotTestable);
        assert_eq!(*alt, alt_expected, "finding {} second reading", i + 1);
    }
}

/// NARMA2's NMSE of the paper-like grid, with τ = 1 scaled by `factor`.
fn narma2_at_1_times(factor: f64) -> impl Fn(&str, f64, f64) -> (f64, f64) {
    move |name: &str, a: f64, tau: f64| {
        let (p, v) = paper_nmse(name, a, tau);
        if name == "NARMA2" && tau == 1.0 {
            (p * factor, v * factor)
        } else {
            (p, v)
        }
    }
}

#[test]
fn finding_3_as_worded_fails_when_tau_1_is_first_and_the_lenient_reading_holds() {
    // The paper-like grid has τ = 1 second for NARMA2: both readings hold.
    let points = grid_with(&paper_nmse, &paper_cap, 0.8);
    assert_eq!(
        verdicts(&points)[2],
        (Verdict::Reproduced, Some(Verdict::Reproduced))
    );
    // τ = 1 made NARMA2's best: not "although it was not the best".
    let points = grid_with(&narma2_at_1_times(1e-3), &paper_cap, 0.8);
    let refs: Vec<&PointAgg> = points.iter().collect();
    let f3 = &evaluate(&refs)[2];
    assert_eq!(
        f3.check.verdict,
        Verdict::NotReproduced,
        "{}",
        f3.check.evidence
    );
    assert!(
        f3.check.evidence.contains("ranks 1 of 7"),
        "{}",
        f3.check.evidence
    );
    let lenient = f3.alt.as_ref().expect("finding 3 has a lenient reading");
    assert_eq!(lenient.label, "lenient");
    assert_eq!(lenient.check.verdict, Verdict::Reproduced);
    // Outside the best three under both readings: NARMA2's best over A is
    // 1e-4·10^x with x = 0, 0.5, 0.75, 0.25, 0.75, 1.04, 1.25 at τ = 0.125
    // … 4; ×10^1.3 puts τ = 1 (x = 0.25) last.
    let points = grid_with(&narma2_at_1_times(10f64.powf(1.3)), &paper_cap, 0.8);
    assert_eq!(
        verdicts(&points)[2],
        (Verdict::NotReproduced, Some(Verdict::NotReproduced))
    );
}

#[test]
fn finding_3_as_worded_needs_four_tau_values() {
    // τ = 0.125, 0.5, 1: any rank is "among the best three".
    let points: Vec<PointAgg> = [0.125, 0.5, 1.0]
        .iter()
        .flat_map(|&tau| AMPS.iter().map(move |&a| (a, tau)))
        .enumerate()
        .map(|(i, (a, tau))| point(i, a, tau, &paper_nmse, &paper_cap, 0.8))
        .collect();
    let (strict, lenient) = verdicts(&points)[2];
    assert_eq!(strict, Verdict::NotTestable);
    assert_eq!(lenient, Some(Verdict::Reproduced));
}

/// Paper-like capacities with C_1 replaced at τ = 0.25 by `c1(a)`.
fn c1_at_025(c1: impl Fn(f64) -> f64) -> impl Fn(usize, f64, f64) -> f64 {
    move |n: usize, a: f64, tau: f64| {
        if n == 1 && tau == 0.25 {
            c1(a)
        } else {
            paper_cap(n, a, tau)
        }
    }
}

#[test]
fn finding_6_cell_and_column_readings_can_disagree() {
    // Paper-like C_1 at τ = 0.125 is 5.01..5.06 over A (mean 5.035); at
    // τ = 0.25 it is 4.51..4.56.
    // One amplitude peaks at τ = 0.25: the best cell moves there, the best
    // column (mean over A 4.775) does not.
    let cap = c1_at_025(|a| if a == 6.0 { 6.0 } else { 4.5 + 0.01 * a });
    let points = grid_with(&paper_nmse, &cap, 0.8);
    let refs: Vec<&PointAgg> = points.iter().collect();
    let f6 = &evaluate(&refs)[5];
    assert_eq!(
        f6.check.verdict,
        Verdict::NotReproduced,
        "{}",
        f6.check.evidence
    );
    assert!(
        f6.check.evidence.contains("C_1 = 6.000 at A = 6, τ = 0.25"),
        "{}",
        f6.check.evidence
    );
    let column = f6.alt.as_ref().expect("finding 6 has a column reading");
    assert_eq!(column.label, "column");
    assert_eq!(
        column.check.verdict,
        Verdict::Reproduced,
        "{}",
        column.check.evidence
    );
    // Every amplitude a little higher at τ = 0.25 than the column mean at
    // τ = 0.125 but below its best cell: the column moves, the cell does not.
    let points = grid_with(&paper_nmse, &c1_at_025(|_| 5.05), 0.8);
    let refs: Vec<&PointAgg> = points.iter().collect();
    let f6 = &evaluate(&refs)[5];
    assert_eq!(
        f6.check.verdict,
        Verdict::Reproduced,
        "{}",
        f6.check.evidence
    );
    let column = f6.alt.as_ref().expect("column reading");
    assert_eq!(column.check.verdict, Verdict::NotReproduced);
    assert!(
        column
            .check
            .evidence
            .contains("C_1 averaged over A = 5.050 at τ = 0.25"),
        "{}",
        column.check.evidence
    );
}

#[test]
fn a_tau_axis_without_the_needed_values_is_not_testable() {
    let points: Vec<PointAgg> = [2.0, 3.0]
        .iter()
        .enumerate()
        .map(|(i, &tau)| point(i, 6.0, tau, &paper_nmse, &paper_cap, 0.8))
        .collect();
    let refs: Vec<&PointAgg> = points.iter().collect();
    let f = evaluate(&refs);
    assert_eq!(f[0].check.verdict, Verdict::NotTestable);
    assert!(
        f[0].check.evidence.contains("τ = 1"),
        "{}",
        f[0].check.evidence
    );
    assert_eq!(f[3].check.verdict, Verdict::NotTestable);
    // All cells are in the region: finding 7 needs cells outside it; 8 does not.
    assert_eq!(f[6].check.verdict, Verdict::NotTestable);
    assert_eq!(f[7].check.verdict, Verdict::Reproduced);
}

#[test]
fn failed_points_are_ignored() {
    let mut points = grid_with(&paper_nmse, &paper_cap, 0.8);
    // A failed point (no successful trial) carrying a misleading value.
    let mut bad = point(99, 6.0, 4.0, &|_, _, _| (1e-12, 1e-12), &paper_cap, 0.8);
    bad.ok = 0;
    bad.failed = 3;
    points.insert(0, bad);
    assert_eq!(verdict(&points, 1), Verdict::Reproduced);
}

#[test]
fn every_profile_a_scenario_may_name_has_a_section() {
    let t = Table {
        scenario: "s.toml".into(),
        scenario_hash: String::new(),
        keys: vec![AMPLITUDE_KEY.into(), TAU_KEY.into()],
        targets: Vec::new(),
        capacities: Vec::new(),
        points: grid_with(&paper_nmse, &paper_cap, 0.8),
        duplicates: 0,
    };
    for profile in PROFILES {
        let text = section(profile, &t, None, &Variants::default());
        assert!(
            !text.contains("unknown findings profile"),
            "{profile}: {text}"
        );
    }
}
