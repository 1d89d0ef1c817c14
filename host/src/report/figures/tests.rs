//! Figures are produced for one point, a line over one axis, a 2×2 grid and
//! the series, and are well-formed enough: one `<svg>` element, closed,
//! balanced text elements, and the expected titles.

use super::*;
use crate::experiment::TrialRecord;
use crate::report::aggregate::tests::record;
use crate::report::series::{Series, TargetSeries};
use std::collections::BTreeMap;

fn records_at(cells: &[(f64, f64)]) -> Vec<TrialRecord> {
    let mut out = Vec::new();
    for (i, &(a, tau)) in cells.iter().enumerate() {
        for trial in 0..3 {
            let x = 1e-3 * (1.0 + i as f64) * (1.0 + 0.1 * trial as f64);
            let mut r = record(a, tau, trial, Some(x), [[0.9, 0.3 * a], [0.2 * tau, 0.05]]);
            r.point_index = i;
            out.push(r);
        }
    }
    out
}

fn well_formed(f: &Figure) {
    let s = &f.svg;
    assert_eq!(s.matches("<svg").count(), 1, "{}", f.file);
    assert!(s.trim_end().ends_with("</svg>"), "{}", f.file);
    assert_eq!(
        s.matches("<text").count(),
        s.matches("</text>").count(),
        "{}",
        f.file
    );
    assert!(
        s.contains(&f.title.replace('&', "&amp;")),
        "{} lacks its title {}",
        f.file,
        f.title
    );
    assert!(f.file.starts_with("figures/") && f.file.ends_with(".svg"));
}

fn titles(figs: &[Figure]) -> Vec<&str> {
    figs.iter().map(|f| f.title.as_str()).collect()
}

#[test]
fn a_two_by_two_grid_gets_maps_and_profiles() {
    let mut records = records_at(&[(1.0, 0.5), (2.0, 0.5), (1.0, 1.0), (2.0, 1.0)]);
    // One failed trial at the first point: noted in its cells.
    records.push(record(1.0, 0.5, 3, None, [[0.0; 2]; 2]));
    let table = Table::from_records(&records);
    let figs = build(&table, &[]).unwrap();
    figs.iter().for_each(well_formed);
    let t = titles(&figs);
    assert!(t.contains(&"NARMA2: mean NMSE over (A, τ)"), "{t:?}");
    assert!(
        t.contains(&"Capacities C_n (legendre) over (A, τ)"),
        "{t:?}"
    );
    assert!(t.contains(&"Memory functions MF_d^n (legendre)"), "{t:?}");
    let map = figs
        .iter()
        .find(|f| f.file == "figures/nmse_NARMA2.svg")
        .unwrap();
    // Both panels, with the cell values printed.
    assert!(map.svg.contains("NMSE_paper") && map.svg.contains("NMSE_var"));
    assert!(map.svg.contains("1.10e-3"), "cell value missing");
    assert!(map.svg.contains("<rect"));
    assert_eq!(
        map.svg.matches(">\n1 failed\n<").count(),
        2,
        "one note per panel"
    );
}

#[test]
fn a_single_point_gets_a_summary_and_never_crashes() {
    let table = Table::from_records(&records_at(&[(1.0, 1.0)]));
    let figs = build(&table, &[]).unwrap();
    figs.iter().for_each(well_formed);
    let t = titles(&figs);
    assert!(t.contains(&"NMSE per target at A = 1, τ = 1"), "{t:?}");
    assert!(
        t.contains(&"Capacities C_n (legendre) at A = 1, τ = 1"),
        "{t:?}"
    );
}

#[test]
fn one_axis_gets_lines_over_it() {
    let table = Table::from_records(&records_at(&[(1.0, 1.0), (2.0, 1.0), (4.0, 1.0)]));
    let figs = build(&table, &[]).unwrap();
    figs.iter().for_each(well_formed);
    let t = titles(&figs);
    assert!(t.contains(&"NARMA2: mean NMSE over A"), "{t:?}");
    assert!(t.contains(&"Capacities C_n (legendre) over A"), "{t:?}");
}

#[test]
fn an_all_failed_run_draws_without_crashing() {
    let mut records = records_at(&[(1.0, 1.0), (2.0, 1.0)]);
    for r in &mut records {
        r.status = crate::experiment::TrialStatus::Failed;
        r.targets.clear();
        r.capacities.clear();
    }
    let table = Table::from_records(&records);
    let figs = build(&table, &[]).unwrap();
    figs.iter().for_each(well_formed);
}

#[test]
fn the_time_series_figure_shows_the_point_nearest_the_papers() {
    let make = |a: f64, tau: f64, index: usize| Series {
        point_label: format!("A={a},tau={tau}"),
        point_index: index,
        trial: 0,
        amplitude: a,
        tau,
        samples_per_step: 2,
        first_step: 500,
        u: (0..50).map(|k| (k as f64 * 0.37).sin().abs()).collect(),
        node_names: vec!["x[0]".into(), "x[1]".into()],
        nodes: vec![(0..100).map(|j| j as f64).collect(), vec![3.0; 100]],
        targets: BTreeMap::from([(
            "NARMA2".to_string(),
            TargetSeries {
                target: vec![0.2; 50],
                output: vec![0.21; 50],
            },
        )]),
    };
    let series = vec![make(1.0, 4.0, 0), make(6.0, 1.0, 1), make(2.0, 1.0, 2)];
    let table = Table::from_records(&records_at(&[(1.0, 1.0)]));
    let figs = build(&table, &series).unwrap();
    let ts = figs
        .iter()
        .find(|f| f.file == "figures/timeseries.svg")
        .unwrap();
    well_formed(ts);
    assert!(
        ts.title.starts_with("Time series at A = 6, τ = 1"),
        "{}",
        ts.title
    );
    assert!(ts
        .svg
        .contains("NARMA2: target (black) and readout output (red)"));
    assert!(ts.svg.contains("2 nodes, each normalized"));
}

#[test]
fn maps_title_their_colour_bars_and_axes_with_scale_and_units() {
    let records = records_at(&[(1.0, 0.5), (2.0, 0.5), (1.0, 1.0), (2.0, 1.0)]);
    let figs = build(&Table::from_records(&records), &[]).unwrap();
    let find = |start: &str| {
        figs.iter()
            .find(|f| f.file.starts_with(start))
            .unwrap_or_else(|| panic!("no {start}"))
    };
    let nmse = &find("figures/nmse_NARMA2").svg;
    assert!(nmse.contains("mean NMSE_paper (log scale)"), "no bar label");
    assert!(nmse.contains(AMPLITUDE_AXIS) && nmse.contains(TAU_AXIS));
    let caps = &find("figures/capacity_maps").svg;
    assert_eq!(caps.matches("mean C_n (linear, shared)").count(), 2);
    // One scale for both degrees: both bars end at the largest C_n of all.
    // One scale for both degrees: C_1 reaches 1.50 and C_2 only 0.25, yet
    // both bars run from the smallest C_n of all (0.15) to the largest.
    let text = |t: &str| format!("\n{t}\n</text>");
    assert_eq!(
        caps.matches(&text("1.50")).count(),
        2 + 2,
        "C_1 cells + both bar tops"
    );
    assert_eq!(caps.matches(&text("1.16")).count(), 2, "a tick of each bar");
}
