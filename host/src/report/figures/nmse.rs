//! NMSE figures per named target: heat maps of mean NMSE_paper and
//! NMSE_var over (A, τ) (Fig. 4); over one axis, lines of the readout and
//! both baselines; for one point, every target side by side.

use super::heatmap::{self, HeatMap};
use super::layout::{Layout, Shape};
use super::lines::{self, Legend, Line, LinePanel};
use super::{render, Figure, FOLDER};
use crate::report::aggregate::{PointAgg, ScoreAgg, Table, TargetAgg};
use crate::report::grid::num;
use crate::report::stats::Stat;

const PANEL_W: u32 = 580;

fn sci(v: f64) -> String {
    format!("{v:.2e}")
}

/// Picks one statistic out of a score triple.
type Pick = fn(&ScoreAgg) -> Stat;
/// Picks the readout's or a baseline's scores of a target.
type Which = fn(&TargetAgg) -> &ScoreAgg;

/// (name, pick) of the two NMSEs.
const METRICS: [(&str, Pick); 2] = [
    ("NMSE_paper", |s| s.nmse_paper),
    ("NMSE_var", |s| s.nmse_var),
];

pub fn figures(table: &Table, layout: &Layout) -> anyhow::Result<Vec<Figure>> {
    let mut out = Vec::new();
    match &layout.shape {
        Shape::Map(grid) => {
            for (name, _) in &table.targets {
                let title = format!("{name}: mean NMSE over (A, τ){}", layout.title_suffix());
                let h = (130 + 46 * grid.taus.len() as u32).clamp(320, 720);
                let svg = render(2 * PANEL_W, h + 40, &title, |root| {
                    let panels = root.split_evenly((1, 2));
                    for (panel, (metric, pick)) in panels.iter().zip(METRICS) {
                        let values = grid.matrix(|p| {
                            target(p, name).map_or(f64::NAN, |t| pick(&t.readout).mean)
                        });
                        let baseline = median(grid.cells().filter_map(|(_, _, p)| {
                            target(p, name).map(|t| pick(&t.mean_only).mean)
                        }));
                        heatmap::draw(
                            panel,
                            &HeatMap {
                                title: format!("{metric} (mean-only baseline ≈ {})", sci(baseline)),
                                x_label: super::AMPLITUDE_AXIS.into(),
                                y_label: super::TAU_AXIS.into(),
                                x_ticks: grid.amps.iter().map(|a| num(*a)).collect(),
                                y_ticks: grid.taus.iter().map(|t| num(*t)).collect(),
                                values,
                                notes: heatmap::notes(grid),
                                log: true,
                                format: sci,
                                bar_label: format!("mean {metric} (log scale)"),
                                shared: None,
                            },
                        )?;
                    }
                    Ok(())
                })?;
                out.push(Figure {
                    file: format!("{FOLDER}/nmse_{}{}.svg", super::file_safe(name), layout.suffix),
                    title,
                    description: format!(
                        "heat maps of mean {name} NMSE_paper (left) and NMSE_var (right) over A × τ, log colour scale, cell values printed"
                    ),
                    svg,
                });
            }
        }
        Shape::Line {
            axis,
            ticks,
            points,
        } => {
            for (name, _) in &table.targets {
                let title = format!("{name}: mean NMSE over {axis}{}", layout.title_suffix());
                let svg = render(2 * PANEL_W, 420, &title, |root| {
                    let panels = root.split_evenly((1, 2));
                    for (panel, (metric, pick)) in panels.iter().zip(METRICS) {
                        let line = |label: &str, which: Which| Line {
                            name: label.into(),
                            points: points
                                .iter()
                                .enumerate()
                                .filter_map(|(i, p)| {
                                    target(p, name).map(|t| (i as f64, pick(which(t))))
                                })
                                .map(|(x, s)| (x, s.mean, s.std))
                                .collect(),
                        };
                        lines::draw(
                            panel,
                            &LinePanel {
                                title: metric.into(),
                                x_label: axis.clone(),
                                y_label: format!("{metric} (mean ± std)"),
                                x_ticks: Some(ticks.clone()),
                                log_y: true,
                                lines: baselines(&line),
                                legend: Legend::Fit,
                            },
                        )?;
                    }
                    Ok(())
                })?;
                out.push(Figure {
                    file: format!("{FOLDER}/nmse_{}{}.svg", super::file_safe(name), layout.suffix),
                    title,
                    description: format!(
                        "mean ± std of {name} NMSE_paper and NMSE_var over {axis}, readout beside the mean-only and input-only baselines"
                    ),
                    svg,
                });
            }
        }
        Shape::Single(p) => {
            if table.targets.is_empty() {
                return Ok(out);
            }
            let names: Vec<String> = table.targets.iter().map(|(n, _)| n.clone()).collect();
            let title = format!(
                "NMSE per target at A = {}, τ = {}{}",
                num(p.amplitude),
                num(p.tau),
                layout.title_suffix()
            );
            let svg = render(2 * PANEL_W, 420, &title, |root| {
                let panels = root.split_evenly((1, 2));
                for (panel, (metric, pick)) in panels.iter().zip(METRICS) {
                    let line = |label: &str, which: Which| Line {
                        name: label.into(),
                        points: names
                            .iter()
                            .enumerate()
                            .filter_map(|(i, n)| target(p, n).map(|t| (i as f64, pick(which(t)))))
                            .map(|(x, s)| (x, s.mean, s.std))
                            .collect(),
                    };
                    lines::draw(
                        panel,
                        &LinePanel {
                            title: metric.into(),
                            x_label: "target".into(),
                            y_label: format!("{metric} (mean ± std)"),
                            x_ticks: Some(names.clone()),
                            log_y: true,
                            lines: baselines(&line),
                            legend: Legend::Fit,
                        },
                    )?;
                }
                Ok(())
            })?;
            out.push(Figure {
                file: format!("{FOLDER}/nmse{}.svg", layout.suffix),
                title,
                description: "mean ± std of NMSE_paper and NMSE_var per named target at the single grid point, readout beside the mean-only and input-only baselines".into(),
                svg,
            });
        }
    }
    Ok(out)
}

fn baselines(line: &dyn Fn(&str, Which) -> Line) -> Vec<Line> {
    vec![
        line("readout", |t| &t.readout),
        line("mean-only", |t| &t.mean_only),
        line("input-only", |t| &t.input_only),
    ]
}

/// The target's scores at `p`, if `p` has successful trials.
fn target<'a>(p: &'a PointAgg, name: &str) -> Option<&'a TargetAgg> {
    p.target(name).filter(|t| t.readout.nmse_paper.n > 0)
}

fn median(values: impl Iterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
