//! The bootstrap confidence, the per-slice overview and the calibration
//! figure, on synthetic trial logs where finding 1 (NARMA3 best at τ = 1)
//! is the one decidable finding.

use super::bootstrap::confidence;
use super::calibration::{by_slice, overview};
use super::figure::{figures, DAMPING, STIFFNESS};
use super::Verdict;
use crate::experiment::TrialRecord;
use crate::report::aggregate::tests::record;
use crate::report::aggregate::Table;

const TAUS: [f64; 3] = [0.5, 1.0, 2.0];

/// A trial at (A = 1, τ) whose NARMA3 NMSE_paper is `nmse`, with extra
/// grid values `extra`; point index and label follow from them.
fn trial(tau: f64, trial: u32, nmse: f64, extra: &[(&str, f64)]) -> TrialRecord {
    let mut r = record(1.0, tau, trial, Some(nmse), [[0.1, 0.0], [0.0, 0.0]]);
    r.targets[0].name = "NARMA3".into();
    for (k, v) in extra {
        r.point.insert(k.to_string(), toml::Value::Float(*v));
        r.point_label.push_str(&format!(",{k}={v:?}"));
    }
    let it = TAUS.iter().position(|t| *t == tau).expect("a grid τ");
    let slice: usize = extra
        .iter()
        .enumerate()
        .map(|(i, (_, v))| (*v as usize) * 10usize.pow(i as u32))
        .sum();
    r.point_index = 10 * slice + it;
    r
}

/// `n` trials per τ (n even); NARMA3's NMSE at τ is `mean(τ)` ± a spread
/// of about `noise`, in ± pairs so the mean is exactly `mean(τ)`.
fn log(n: u32, mean: impl Fn(f64) -> f64, noise: f64, extra: &[(&str, f64)]) -> Vec<TrialRecord> {
    let mut out = Vec::new();
    for tau in TAUS {
        for t in 0..n {
            let sign = if t % 2 == 0 { 1.0 } else { -1.0 };
            // A different spread per τ so the resampled means do not tie.
            let spread = noise * (1.0 + 0.3 * tau) * (1.0 + 0.1 * (t / 2) as f64);
            out.push(trial(tau, t, mean(tau) + sign * spread, extra));
        }
    }
    out
}

fn share_of_finding_1(records: &[TrialRecord]) -> f64 {
    confidence(records, 400)
        .of("", 1)
        .expect("finding 1 is testable")
}

#[test]
fn a_wide_margin_holds_in_every_resample() {
    let records = log(6, |tau| if tau == 1.0 { 0.1 } else { 1.0 }, 0.01, &[]);
    let f1 = &by_slice(&Table::from_records(&records))[0].found[0];
    assert_eq!(f1.check.verdict, Verdict::Reproduced);
    assert_eq!(share_of_finding_1(&records), 1.0);
}

#[test]
fn a_hair_with_noisy_trials_holds_about_half_the_time() {
    // τ = 1 beats τ = 2 on the means by 0.001, with a trial spread of
    // ~0.5; τ = 0.5 is far behind, so it is a two-way race.
    let mean = |tau: f64| match tau {
        1.0 => 0.999,
        2.0 => 1.0,
        _ => 5.0,
    };
    let records = log(10, mean, 0.5, &[]);
    let t = Table::from_records(&records);
    assert_eq!(by_slice(&t)[0].found[0].check.verdict, Verdict::Reproduced);
    let share = share_of_finding_1(&records);
    assert!((0.3..0.7).contains(&share), "share {share}");
}

#[test]
fn the_confidence_is_fixed_by_the_seed_and_not_by_the_log_order() {
    let records = log(6, |tau| if tau == 1.0 { 0.9 } else { 1.0 }, 0.3, &[]);
    let mut reversed = records.clone();
    reversed.reverse();
    let (a, b) = (confidence(&records, 200), confidence(&reversed, 200));
    assert_eq!(a, b);
    assert_eq!(a.resamples, 200);
    // Findings that no resample can decide have no share.
    assert_eq!(a.of("", 5), None);
}

/// A damping × stiffness calibration where finding 1 holds only at
/// damping 2.
fn calibration() -> Vec<TrialRecord> {
    let mut out = Vec::new();
    for d in [1.0, 2.0] {
        for k in [3.0, 4.0] {
            let best = if d == 2.0 { 1.0 } else { 2.0 };
            let extra = [(DAMPING, d), (STIFFNESS, k)];
            out.extend(log(
                4,
                |tau| if tau == best { 0.1 } else { 1.0 },
                0.01,
                &extra,
            ));
        }
    }
    out
}

#[test]
fn the_overview_has_one_row_per_combination_with_its_count() {
    let records = calibration();
    let t = Table::from_records(&records);
    let slices = by_slice(&t);
    assert_eq!(slices.len(), 4);
    let mut s = String::new();
    overview(&mut s, &slices, Some(&confidence(&records, 50)));
    let rows: Vec<&str> = s.lines().filter(|l| l.starts_with("| 2.0 |")).collect();
    assert_eq!(rows.len(), 2, "{s}");
    for r in &rows {
        assert!(
            r.contains("| ✓ 100 % |") && r.ends_with("| **1** of 8 |"),
            "{r}"
        );
    }
    let low: Vec<&str> = s.lines().filter(|l| l.starts_with("| 1.0 |")).collect();
    assert_eq!(low.len(), 2);
    assert!(low[0].contains("| ✗ 0 % |") && low[0].ends_with("| **0** of 8 |"));
    assert!(s.contains("| damping | stiffness | 1 | 2 |"), "{s}");
    // Both damping-2 rows reproduce 1 finding; the first of them wins.
    assert!(
        s.contains("Most findings reproduced: model.parameters.damping=2.0,model.parameters.stiffness=3.0 (1 of 8; 1.00 expected over the resamples)."),
        "{s}"
    );
}

#[test]
fn the_figure_maps_the_count_over_damping_and_stiffness() {
    let t = Table::from_records(&calibration());
    let figs = figures(&by_slice(&t)).unwrap();
    assert_eq!(figs.len(), 1);
    let f = &figs[0];
    assert_eq!(f.file, "figures/findings_damping_stiffness.svg");
    for needle in [
        "N·s/m",
        "stiffness k per PMA (N/m)",
        "findings reproduced (of 8)",
    ] {
        assert!(f.svg.contains(needle), "missing {needle}");
    }
    // Without a stiffness axis there is no map to draw.
    let plain = Table::from_records(&log(2, |_| 1.0, 0.1, &[(DAMPING, 1.0)]));
    assert!(figures(&by_slice(&plain)).unwrap().is_empty());
}

#[test]
fn a_further_axis_gets_one_map_per_value() {
    let mass = "model.parameters.mass";
    let mut records = Vec::new();
    for m in [1.0, 2.0] {
        for d in [1.0, 2.0] {
            let extra = [(DAMPING, d), (STIFFNESS, 3.0), (mass, m)];
            records.extend(log(2, |_| 1.0, 0.1, &extra));
        }
    }
    let t = Table::from_records(&records);
    let files: Vec<String> = figures(&by_slice(&t))
        .unwrap()
        .into_iter()
        .map(|f| f.file)
        .collect();
    assert_eq!(
        files,
        [
            "figures/findings_damping_stiffness_mass_1.0.svg",
            "figures/findings_damping_stiffness_mass_2.0.svg"
        ]
    );
}
