//! The time-series figure (the paper's Figs. 2–3): the input u as a step
//! plot, every node normalized to [0, 1], and for each named target its
//! value beside the readout's output, over the first eval steps of trial 0
//! of one point.

use super::axis::Axis;
use super::colour::palette;
use super::legend::{self, Entry};
use super::{lines::nice_ticks, lines::short, render, Area};
use crate::report::grid::num;
use crate::report::series::Series;
use plotters::prelude::*;

const WIDTH: u32 = 1100;
/// At most this many points per drawn line (the figure is ~1000 px wide).
const MAX_POINTS: usize = 1500;

pub fn title(s: &Series) -> String {
    format!(
        "Time series at A = {}, τ = {} (trial {}, eval steps {}–{})",
        num(s.amplitude),
        num(s.tau),
        s.trial,
        s.first_step + 1,
        s.first_step + s.u.len()
    )
}

pub fn svg(s: &Series) -> anyhow::Result<String> {
    let names = s.target_names();
    let heights: Vec<u32> = [170, 240]
        .into_iter()
        .chain(names.iter().map(|_| 150))
        .collect();
    let total: u32 = heights.iter().sum::<u32>() + 40;
    render(WIDTH, total, &title(s), |root| {
        let mut rest = root.clone();
        let mut panels = Vec::new();
        for h in &heights {
            let (top, bottom) = rest.split_vertically(*h);
            panels.push(top);
            rest = bottom;
        }
        let x0 = s.first_step as f64;
        let x1 = x0 + s.u.len().max(1) as f64;
        // u_k held over step k: a step plot.
        let u: Vec<(f64, f64)> =
            s.u.iter()
                .enumerate()
                .flat_map(|(k, &v)| [(x0 + k as f64, v), (x0 + k as f64 + 1.0, v)])
                .collect();
        let last = panels.len() - 1;
        // One legend column for every panel, so that the x axes line up.
        let key = legend::width(
            s.node_names
                .iter()
                .map(String::as_str)
                .chain(["target", "output"]),
            LEGEND_FONT,
        );
        panel(
            &panels[0],
            &format!("input u — {}", s.point_label),
            "u (no unit)",
            x0,
            x1,
            vec![("u".into(), u, palette(0))],
            last == 0,
            key,
        )?;
        let spp = s.samples_per_step.max(1) as f64;
        let nodes: Vec<Trace> = s
            .nodes
            .iter()
            .enumerate()
            .map(|(i, node)| {
                let (lo, hi) = node
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                        (a.min(v), b.max(v))
                    });
                let norm = |v: f64| if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
                let pts = node
                    .iter()
                    .enumerate()
                    .map(|(j, &v)| (x0 + (j as f64 + 1.0) / spp, norm(v)))
                    .collect();
                (
                    s.node_names.get(i).cloned().unwrap_or_default(),
                    pts,
                    palette(i),
                )
            })
            .collect();
        panel(
            &panels[1],
            &format!("{} nodes, each normalized to [0, 1]", s.nodes.len()),
            "node (normalized)",
            x0,
            x1,
            nodes,
            last == 1,
            key,
        )?;
        for (k, name) in names.iter().enumerate() {
            let t = &s.targets[*name];
            let at = |v: &[f64]| {
                v.iter()
                    .enumerate()
                    .map(|(j, &y)| (x0 + j as f64 + 1.0, y))
                    .collect::<Vec<_>>()
            };
            panel(
                &panels[2 + k],
                &format!("{name}: target (black) and readout output (red)"),
                name,
                x0,
                x1,
                vec![
                    ("target".into(), at(&t.target), RGBColor(0, 0, 0)),
                    ("output".into(), at(&t.output), RGBColor(214, 39, 40)),
                ],
                last == 2 + k,
                key,
            )?;
        }
        Ok(())
    })
}

type Trace = (String, Vec<(f64, f64)>, RGBColor);

/// Traces up to which a panel gets a legend; beyond, colours only tell
/// lines apart and the caption names what they are.
const LEGEND_MAX: usize = 12;
/// Font size of the legend entries (px).
const LEGEND_FONT: u32 = 10;

#[allow(clippy::too_many_arguments)]
fn panel(
    area: &Area,
    caption: &str,
    y_label: &str,
    x0: f64,
    x1: f64,
    traces: Vec<Trace>,
    bottom: bool,
    key_width: u32,
) -> anyhow::Result<()> {
    let (area, key) = legend::split(area, key_width);
    let area = &area;
    let (mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, pts, _) in &traces {
        for &(_, y) in pts.iter().filter(|p| p.1.is_finite()) {
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if !(y0.is_finite() && y1 > y0) {
        (y0, y1) = if y0.is_finite() {
            (y0 - 0.5, y0 + 0.5)
        } else {
            (0.0, 1.0)
        };
    }
    let pad = 0.05 * (y1 - y0);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 13))
        .margin(6)
        .margin_right(16)
        .x_label_area_size(if bottom { 44 } else { 28 })
        .y_label_area_size(60)
        .build_cartesian_2d(
            Axis::new(x0..x1, nice_ticks(x0, x1, 10)),
            Axis::new(y0..y1, nice_ticks(y0, y1, 4)),
        )?;
    chart
        .configure_mesh()
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(235, 235, 235))
        .x_label_formatter(&|v| short(*v))
        .y_label_formatter(&|v| short(*v))
        .x_desc(if bottom {
            "timestep k (one step lasts τ s)"
        } else {
            ""
        })
        .y_desc(y_label)
        .label_style(("sans-serif", 11))
        .axis_desc_style(("sans-serif", 11))
        .draw()?;
    let many = traces.len() > 3;
    let legend = traces.len() > 1 && traces.len() <= LEGEND_MAX;
    let mut entries = Vec::new();
    for (name, pts, colour) in traces {
        let stride = pts.len().div_ceil(MAX_POINTS).max(1);
        let style = if many {
            colour.mix(0.55).stroke_width(1)
        } else {
            colour.stroke_width(1)
        };
        chart.draw_series(LineSeries::new(
            pts.into_iter().step_by(stride).filter(|p| p.1.is_finite()),
            style,
        ))?;
        if legend {
            entries.push(Entry::line(name, colour));
        }
    }
    // The first row level with the plot's top (margin, then the caption).
    legend::draw(&key, &entries, LEGEND_FONT, 6 + 20 + LEGEND_FONT as i32)?;
    Ok(())
}
