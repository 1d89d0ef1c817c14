//! The calibration figure: how many of the findings a run reproduces, over
//! the arm's damping × stiffness (one heat map per value of any further
//! axis, e.g. mass). Drawn only when the grid sweeps both parameters.

use super::calibration::SliceFindings;
use super::Verdict;
use crate::report::aggregate::value_text;
use crate::report::figures::colour::Scale;
use crate::report::figures::heatmap::{self, HeatMap};
use crate::report::figures::{file_safe, render, Figure, FOLDER};
use crate::report::grid::{distinct, num, same};

pub const DAMPING: &str = "model.parameters.damping";
pub const STIFFNESS: &str = "model.parameters.stiffness";

/// One figure per value of the axes other than damping and stiffness.
pub fn figures(slices: &[SliceFindings]) -> anyhow::Result<Vec<Figure>> {
    let mut groups: Vec<(String, Vec<&SliceFindings>)> = Vec::new();
    for s in slices {
        if s.number(DAMPING).is_none() || s.number(STIFFNESS).is_none() {
            continue;
        }
        let rest = rest_label(s);
        match groups.iter_mut().find(|(l, _)| *l == rest) {
            Some((_, g)) => g.push(s),
            None => groups.push((rest, vec![s])),
        }
    }
    groups.iter().map(|(rest, g)| figure(rest, g)).collect()
}

/// The slice's other axes, e.g. `mass=0.5`; empty when there are none.
fn rest_label(s: &SliceFindings) -> String {
    s.values
        .iter()
        .filter(|(k, _)| k.as_str() != DAMPING && k.as_str() != STIFFNESS)
        .map(|(k, v)| format!("{}={}", k.rsplit('.').next().unwrap_or(k), value_text(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

fn figure(rest: &str, g: &[&SliceFindings]) -> anyhow::Result<Figure> {
    let num_of = |s: &SliceFindings, k| s.number(k).expect("filtered");
    let ds = distinct(g.iter().map(|s| num_of(s, DAMPING)));
    let ks = distinct(g.iter().map(|s| num_of(s, STIFFNESS)));
    let total = g.iter().map(|s| s.found.len()).max().unwrap_or(0);
    let mut values = vec![vec![f64::NAN; ds.len()]; ks.len()];
    let mut notes = vec![vec![String::new(); ds.len()]; ks.len()];
    for s in g {
        let i = ds.iter().position(|d| same(*d, num_of(s, DAMPING)));
        let j = ks.iter().position(|k| same(*k, num_of(s, STIFFNESS)));
        if let (Some(i), Some(j)) = (i, j) {
            values[j][i] = s.count(Verdict::Reproduced) as f64;
            notes[j][i] = held(s);
        }
    }
    let suffix = if rest.is_empty() {
        String::new()
    } else {
        format!(" — {rest}")
    };
    let title = format!("Findings reproduced over damping × stiffness{suffix}");
    let w = (360 + 110 * ds.len() as u32).clamp(640, 1200);
    let h = (200 + 70 * ks.len() as u32).clamp(360, 900);
    let svg = render(w, h, &title, |root| {
        heatmap::draw(
            root,
            &HeatMap {
                title: format!("count of the {total} findings (cell note: which hold)"),
                x_label: "damping d per PMA (N·s/m)".into(),
                y_label: "stiffness k per PMA (N/m)".into(),
                x_ticks: ds.iter().map(|d| num(*d)).collect(),
                y_ticks: ks.iter().map(|k| num(*k)).collect(),
                values,
                notes,
                log: false,
                format: |v| num(v.round()),
                bar_label: format!("findings reproduced (of {total})"),
                shared: Some(Scale {
                    log: false,
                    lo: 0.0,
                    hi: total.max(1) as f64,
                }),
            },
        )
    })?;
    let tail = if rest.is_empty() {
        String::new()
    } else {
        format!("_{}", file_safe(rest))
    };
    Ok(Figure {
        file: format!("{FOLDER}/findings_damping_stiffness{tail}.svg"),
        title,
        description: format!(
            "the number of the paper's {total} findings this run reproduces at each (damping, stiffness){suffix}, with the reproduced ones listed per cell"
        ),
        svg,
    })
}

/// "1,3,4" — the findings that hold; "none" if none.
fn held(s: &SliceFindings) -> String {
    let ids: Vec<String> = s
        .found
        .iter()
        .filter(|f| f.check.verdict == Verdict::Reproduced)
        .map(|f| f.id.to_string())
        .collect();
    if ids.is_empty() {
        "none".into()
    } else {
        ids.join(",")
    }
}
