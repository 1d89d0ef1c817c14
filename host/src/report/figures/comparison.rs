//! The picture of `physrc compare --figure`: over (A, τ), the largest
//! deviation of a run from its reference at each cell, in standard errors,
//! with the value it belongs to, so a reader sees at a glance where the
//! numerics move a result and whether it is one corner or the whole grid.

use super::colour::Scale;
use super::heatmap::{self, HeatMap};
use super::render;
use crate::report::compare::{Cell, Comparison};
use crate::report::grid::num;

fn z_text(v: f64) -> String {
    if v.is_infinite() {
        "∞".into()
    } else {
        format!("{v:.2}")
    }
}

/// The SVG, or None when no compared value has an (A, τ) and a deviation.
/// `limit` (the `--max-z` bound, if any) is kept inside the colour range so
/// that two figures with the same bound read alike.
pub fn svg(c: &Comparison, title: &str, limit: Option<f64>) -> anyhow::Result<Option<String>> {
    let cells = c.worst_per_cell();
    if cells.is_empty() {
        return Ok(None);
    }
    let mut amps: Vec<Cell> = cells.keys().map(|k| k.0).collect();
    let mut taus: Vec<Cell> = cells.keys().map(|k| k.1).collect();
    for axis in [&mut amps, &mut taus] {
        axis.sort();
        axis.dedup();
    }
    let at = |a: Cell, t: Cell| cells.get(&(a, t));
    let values: Vec<Vec<f64>> = taus
        .iter()
        .map(|&t| {
            amps.iter()
                .map(|&a| at(a, t).and_then(|d| d.z).map_or(f64::NAN, f64::abs))
                .collect()
        })
        .collect();
    let notes = taus
        .iter()
        .map(|&t| {
            amps.iter()
                .map(|&a| {
                    at(a, t).map_or(String::new(), |d| {
                        let target = if d.key.3 == "C_n" { "" } else { " NMSE" };
                        format!(
                            "{}{target}{}",
                            d.key.2,
                            if d.by_run { " (run SE)" } else { "" }
                        )
                    })
                })
                .collect()
        })
        .collect();
    let finite = values.iter().flatten().filter(|v| v.is_finite());
    let top = finite.fold(limit.unwrap_or(1.0), |m, &v| m.max(v));
    let map = HeatMap {
        title: "largest |z| in the cell, and the value it belongs to".into(),
        x_label: super::AMPLITUDE_AXIS.into(),
        y_label: super::TAU_AXIS.into(),
        x_ticks: amps.iter().map(|a| num(a.0)).collect(),
        y_ticks: taus.iter().map(|t| num(t.0)).collect(),
        values,
        notes,
        log: false,
        format: z_text,
        bar_label: "|run − reference| / SE of the reference mean".into(),
        shared: Some(Scale {
            log: false,
            lo: 0.0,
            hi: top,
        }),
    };
    let height = (130 + 52 * taus.len() as u32).clamp(320, 760);
    let width = (200 + 110 * amps.len() as u32).clamp(560, 1200);
    render(width, height + 40, title, |root| heatmap::draw(root, &map)).map(Some)
}
