//! Information processing capacity figures: the stacked bars of capacity
//! by degree over the grid points (the IPC papers' figure), with each
//! point's rank r marked as the bound, and a C_tot / r map over (A, τ).

use super::colour::palette;
use super::heatmap::{self, HeatMap};
use super::layout::{Layout, Shape};
use super::legend::{self, Entry, Mark};
use super::{render, Area, Figure, FOLDER};
use crate::report::aggregate::{PointAgg, Table};
use crate::report::grid::num;
use crate::report::ipc::IpcAgg;
use crate::report::markdown::short_label;
use plotters::prelude::*;

pub fn figures(_table: &Table, layout: &Layout) -> anyhow::Result<Vec<Figure>> {
    let points: Vec<(&PointAgg, &IpcAgg)> = layout
        .points
        .iter()
        .filter_map(|p| p.ipc.as_ref().map(|i| (*p, i)))
        .collect();
    if points.is_empty() {
        return Ok(vec![]);
    }
    let sfx = layout.title_suffix();
    let mut out = Vec::new();
    let title = format!("Information processing capacity by degree{sfx}");
    let width = (200 + 70 * points.len() as u32).clamp(560, 3000);
    let svg = render(width, 480, &title, |root| bars(root, &points))?;
    out.push(Figure {
        file: format!("{FOLDER}/ipc_by_degree{}.svg", layout.suffix),
        title,
        description: "stacked bars of the mean capacity per degree at each point (C_tot is the bar's height); a black tick marks the node rank r, the bound".into(),
        svg,
    });
    if let Shape::Map(grid) = &layout.shape {
        let title = format!("C_tot / r over (A, τ){sfx}");
        let h = (110 + 40 * grid.taus.len() as u32).clamp(300, 600);
        let svg = render(560, h + 40, &title, |root| {
            heatmap::draw(
                root,
                &HeatMap {
                    title: "C_tot / r (mean)".into(),
                    x_label: "A".into(),
                    y_label: "τ (s)".into(),
                    x_ticks: grid.amps.iter().map(|a| num(*a)).collect(),
                    y_ticks: grid.taus.iter().map(|t| num(*t)).collect(),
                    values: grid.matrix(|p| p.ipc.as_ref().map_or(f64::NAN, |i| i.ratio.mean)),
                    notes: heatmap::notes(grid),
                    log: false,
                    bar_label: "mean C_tot / r (linear)".into(),
                    shared: None,
                    format: |v| format!("{v:.2}"),
                },
            )
        })?;
        out.push(Figure {
            file: format!("{FOLDER}/ipc_ratio_map{}.svg", layout.suffix),
            title,
            description:
                "heat map of the mean share of the node rank that the capacity uses, C_tot / r"
                    .into(),
            svg,
        });
    }
    Ok(out)
}

fn bars(root: &Area, points: &[(&PointAgg, &IpcAgg)]) -> anyhow::Result<()> {
    let degrees = points
        .iter()
        .map(|(_, i)| i.by_degree.len())
        .max()
        .unwrap_or(0);
    let top = points
        .iter()
        .map(|(_, i)| i.total.mean.max(i.rank.mean))
        .filter(|v| v.is_finite())
        .fold(1.0, f64::max)
        * 1.08;
    let mut entries: Vec<Entry> = (0..degrees)
        .map(|n| Entry {
            name: format!("degree {}", n + 1),
            colour: palette(n),
            mark: Mark::Box,
        })
        .collect();
    entries.push(Entry::line("rank r", BLACK));
    let (root, key) = legend::split(
        root,
        legend::width(entries.iter().map(|e| e.name.as_str()), 12),
    );
    let root = &root;
    // Short tick labels: "A/τ" on an (A, τ) grid, the point's values otherwise.
    let paper_axes = points
        .iter()
        .all(|(p, _)| p.point.len() == 2 && p.slice_label().is_empty());
    let labels: Vec<String> = points
        .iter()
        .map(|(p, _)| {
            if paper_axes {
                format!("{}/{}", num(p.amplitude), num(p.tau))
            } else {
                short_label(p)
            }
        })
        .collect();
    let mut chart = ChartBuilder::on(root)
        .margin(10)
        .x_label_area_size(48)
        .y_label_area_size(56)
        .build_cartesian_2d(-0.5f64..points.len() as f64 - 0.5, 0f64..top)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(points.len().max(1))
        .x_label_formatter(&|v| {
            let i = v.round();
            if (v - i).abs() < 1e-6 && i >= 0.0 {
                labels.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .x_label_style(("sans-serif", 11))
        .x_desc(if paper_axes {
            "A / τ (s)"
        } else {
            "grid point"
        })
        .y_desc("capacity")
        .label_style(("sans-serif", 12))
        .draw()?;
    for n in 0..degrees {
        let colour = palette(n);
        let series = points.iter().enumerate().filter_map(|(x, (_, i))| {
            let below: f64 = i.by_degree[..n].iter().map(|s| s.mean).sum();
            let c = i.by_degree.get(n)?.mean;
            (c.is_finite() && c > 0.0).then(|| {
                let x = x as f64;
                Rectangle::new([(x - 0.38, below), (x + 0.38, below + c)], colour.filled())
            })
        });
        chart.draw_series(series)?;
    }
    let ticks = points
        .iter()
        .enumerate()
        .filter(|(_, (_, i))| i.rank.mean.is_finite())
        .map(|(x, (_, i))| {
            let x = x as f64;
            PathElement::new(
                vec![(x - 0.45, i.rank.mean), (x + 0.45, i.rank.mean)],
                BLACK.stroke_width(2),
            )
        });
    chart.draw_series(ticks)?;
    legend::draw(&key, &entries, 12, 10 + 12)?;
    Ok(())
}
