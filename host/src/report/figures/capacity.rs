//! Capacity figures (Fig. 5): C_n maps over (A, τ) per degree (or lines
//! over one axis, or C_n per degree for one point), and MF_d profiles
//! (mean ± std over trials against the delay d) per degree for a few
//! selected points.

use super::heatmap::{self, HeatMap};
use super::layout::{Layout, Shape};
use super::lines::{self, Legend, Line, LinePanel};
use super::{render, Figure, FOLDER};
use crate::report::aggregate::{CapacityAgg, PointAgg, Table};
use crate::report::grid::num;

const PANEL_W: u32 = 520;
/// Degrees drawn in the MF profile figure.
const MF_DEGREES: usize = 6;
/// Points drawn in the MF profile figure.
const MF_POINTS: usize = 5;

fn two(v: f64) -> String {
    format!("{v:.2}")
}

/// The capacity of `p`, if it has successful trials.
fn cap(p: &PointAgg) -> Option<&CapacityAgg> {
    p.capacity()
        .filter(|c| c.capacity.first().is_some_and(|s| s.n > 0))
}

fn at(p: &PointAgg) -> String {
    format!("A = {}, τ = {}", num(p.amplitude), num(p.tau))
}

pub fn figures(table: &Table, layout: &Layout) -> anyhow::Result<Vec<Figure>> {
    let Some((task, degrees, _)) = table.capacities.first().cloned() else {
        return Ok(vec![]);
    };
    let mut out = Vec::new();
    let sfx = layout.title_suffix();
    match &layout.shape {
        Shape::Map(grid) => {
            let cols = degrees.clamp(1, 3);
            let rows = degrees.div_ceil(cols);
            let h = (110 + 40 * grid.taus.len() as u32).clamp(300, 600);
            let title = format!("Capacities C_n ({task}) over (A, τ){sfx}");
            let svg = render(
                cols as u32 * PANEL_W,
                rows as u32 * h + 40,
                &title,
                |root| {
                    // One scale for every degree: a small C_n looks small.
                    let all = (0..degrees).flat_map(|n| {
                        grid.matrix(|p| cap(p).map_or(f64::NAN, |c| c.capacity[n].mean))
                            .into_iter()
                            .flatten()
                    });
                    let shared = super::colour::Scale::fit(all, false);
                    for (n, panel) in root
                        .split_evenly((rows, cols))
                        .iter()
                        .enumerate()
                        .take(degrees)
                    {
                        heatmap::draw(
                            panel,
                            &HeatMap {
                                title: format!("C_{} (mean)", n + 1),
                                x_label: super::AMPLITUDE_AXIS.into(),
                                y_label: super::TAU_AXIS.into(),
                                x_ticks: grid.amps.iter().map(|a| num(*a)).collect(),
                                y_ticks: grid.taus.iter().map(|t| num(*t)).collect(),
                                values: grid
                                    .matrix(|p| cap(p).map_or(f64::NAN, |c| c.capacity[n].mean)),
                                notes: heatmap::notes(grid),
                                log: false,
                                format: two,
                                bar_label: "mean C_n (linear, shared)".into(),
                                shared: Some(shared),
                            },
                        )?;
                    }
                    Ok(())
                },
            )?;
            out.push(Figure {
                file: format!("{FOLDER}/capacity_maps{}.svg", layout.suffix),
                title,
                description: format!("heat maps of mean C_n over A × τ, one per degree n = 1..{degrees}, on one linear colour scale shared by all panels"),
                svg,
            });
        }
        Shape::Line {
            axis,
            ticks,
            points,
        } => {
            let title = format!("Capacities C_n ({task}) over {axis}{sfx}");
            let lines_: Vec<Line> = (0..degrees)
                .map(|n| Line {
                    name: format!("C_{}", n + 1),
                    points: points
                        .iter()
                        .enumerate()
                        .filter_map(|(i, p)| {
                            cap(p).map(|c| (i as f64, c.capacity[n].mean, c.capacity[n].std))
                        })
                        .collect(),
                })
                .collect();
            let svg = render(900, 480, &title, |root| {
                lines::draw(
                    root,
                    &LinePanel {
                        title: String::new(),
                        x_label: axis.clone(),
                        y_label: "C_n (mean ± std)".into(),
                        x_ticks: Some(ticks.clone()),
                        log_y: false,
                        legend: if lines_.len() > 1 {
                            Legend::Fit
                        } else {
                            Legend::None
                        },
                        lines: lines_,
                    },
                )
            })?;
            out.push(Figure {
                file: format!("{FOLDER}/capacity{}.svg", layout.suffix),
                title,
                description: format!("mean ± std of C_n per degree over {axis}"),
                svg,
            });
        }
        Shape::Single(p) => {
            let title = format!("Capacities C_n ({task}) at {}{sfx}", at(p));
            let ticks: Vec<String> = (1..=degrees).map(|n| format!("C_{n}")).collect();
            let line =
                |name: &str, pick: fn(&CapacityAgg) -> &Vec<crate::report::stats::Stat>| Line {
                    name: name.into(),
                    points: cap(p)
                        .map(|c| {
                            pick(c)
                                .iter()
                                .enumerate()
                                .map(|(i, s)| (i as f64, s.mean, s.std))
                                .collect()
                        })
                        .unwrap_or_default(),
                };
            let svg = render(900, 480, &title, |root| {
                lines::draw(
                    root,
                    &LinePanel {
                        title: String::new(),
                        x_label: "Legendre degree n".into(),
                        y_label: "C_n (mean ± std)".into(),
                        x_ticks: Some(ticks),
                        log_y: false,
                        lines: vec![
                            line("readout", |c| &c.capacity),
                            line("input-only", |c| &c.input_only),
                        ],
                        legend: Legend::Fit,
                    },
                )
            })?;
            out.push(Figure {
                file: format!("{FOLDER}/capacity{}.svg", layout.suffix),
                title,
                description: "mean ± std of C_n per degree at the single grid point, readout beside the input-only baseline".into(),
                svg,
            });
        }
    }
    out.extend(mf_profiles(&task, degrees, layout)?);
    Ok(out)
}

/// Up to five points for the MF profiles: nearest to the paper's (A = 6,
/// τ = 1), highest total capacity, and the corners (max A, min τ),
/// (max A, max τ), (min A, min τ).
pub fn select<'a>(points: &[&'a PointAgg]) -> Vec<&'a PointAgg> {
    let ok: Vec<&PointAgg> = points
        .iter()
        .copied()
        .filter(|p| cap(p).is_some())
        .collect();
    let by = |f: &dyn Fn(&PointAgg) -> f64| ok.iter().copied().min_by(|a, b| f(a).total_cmp(&f(b)));
    let total = |p: &PointAgg| {
        cap(p).map_or(0.0, |c| {
            c.capacity
                .iter()
                .map(|s| s.mean)
                .filter(|v| v.is_finite())
                .sum()
        })
    };
    let big = 1e6;
    let candidates = [
        by(&|p| p.tau.ln().abs() * big + (p.amplitude - 6.0).abs()),
        by(&|p| -total(p)),
        by(&|p| -p.amplitude * big + p.tau),
        by(&|p| -p.amplitude * big - p.tau),
        by(&|p| p.amplitude * big + p.tau),
    ];
    let mut out: Vec<&PointAgg> = Vec::new();
    for p in candidates.into_iter().flatten() {
        if !out.iter().any(|q| q.index == p.index) && out.len() < MF_POINTS {
            out.push(p);
        }
    }
    out
}

fn mf_profiles(task: &str, degrees: usize, layout: &Layout) -> anyhow::Result<Vec<Figure>> {
    let chosen = select(&layout.points);
    if chosen.is_empty() {
        return Ok(vec![]);
    }
    let shown = degrees.min(MF_DEGREES);
    let delays = chosen
        .iter()
        .filter_map(|p| cap(p))
        .map(|c| c.delays)
        .max()
        .unwrap_or(1);
    // Trim the delay axis to where the profiles have something to show:
    // MF above the significance threshold (at least 0.01).
    let floor = chosen
        .iter()
        .filter_map(|p| cap(p))
        .map(|c| c.mf_threshold)
        .filter(|t| t.is_finite())
        .fold(0.01, f64::max);
    let last = (0..delays)
        .rev()
        .find(|&d| {
            chosen.iter().any(|p| {
                cap(p).is_some_and(|c| {
                    c.mf.iter()
                        .take(shown)
                        .any(|row| row.get(d).is_some_and(|s| s.mean > floor))
                })
            })
        })
        .unwrap_or(0);
    let max_d = (last + 2).max(10).min(delays.saturating_sub(1));
    let cols = shown.clamp(1, 3);
    let rows = shown.div_ceil(cols);
    let title = format!("Memory functions MF_d^n ({task}){}", layout.title_suffix());
    let svg = render(
        cols as u32 * PANEL_W,
        rows as u32 * 360 + 40,
        &title,
        |root| {
            for (n, panel) in root
                .split_evenly((rows, cols))
                .iter()
                .enumerate()
                .take(shown)
            {
                let lines_: Vec<Line> = chosen
                    .iter()
                    .map(|p| Line {
                        name: at(p),
                        points: cap(p)
                            .and_then(|c| c.mf.get(n))
                            .map(|row| {
                                row.iter()
                                    .enumerate()
                                    .take(max_d + 1)
                                    .map(|(d, s)| (d as f64, s.mean, s.std))
                                    .collect()
                            })
                            .unwrap_or_default(),
                    })
                    .collect();
                lines::draw(
                    panel,
                    &LinePanel {
                        title: format!("degree n = {}", n + 1),
                        x_label: "delay d (timesteps)".into(),
                        y_label: "MF (0–1, mean ± std)".into(),
                        x_ticks: None,
                        log_y: false,
                        legend: if lines_.len() > 1 {
                            Legend::Fit
                        } else {
                            Legend::None
                        },
                        lines: lines_,
                    },
                )?;
            }
            Ok(())
        },
    )?;
    Ok(vec![Figure {
        file: format!("{FOLDER}/mf_profiles{}.svg", layout.suffix),
        title,
        description: format!(
            "MF against delay d = 0..{max_d} for degrees 1..{shown}, mean ± std over trials, at {}",
            chosen.iter().map(|p| at(p)).collect::<Vec<_>>().join("; ")
        ),
        svg,
    }])
}
