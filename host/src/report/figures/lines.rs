//! A line panel: series of mean ± std (error bars) over a numeric or
//! categorical x axis, on a linear or log y axis, with a legend beside it.

use super::axis::Axis;
use super::colour::palette;
use super::legend::{self, Entry};
use super::Area;
use plotters::prelude::*;

pub struct Line {
    pub name: String,
    /// (x, mean, std); NaN means are skipped, NaN std draws no bar.
    pub points: Vec<(f64, f64, f64)>,
}

pub struct LinePanel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Categorical x: the labels of x = 0, 1, …; None for a numeric axis.
    pub x_ticks: Option<Vec<String>>,
    pub log_y: bool,
    pub lines: Vec<Line>,
    /// Whether a legend column at the right names the lines, and how wide.
    pub legend: Legend,
}

/// The legend column of a [`LinePanel`]. Panels stacked in one figure
/// should have the same width, so that their x axes line up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Legend {
    None,
    /// As wide as the panel's line names need.
    Fit,
    /// This many pixels wide.
    Width(u32),
}

impl LinePanel {
    /// The width [`Legend::Fit`] gives this panel's legend column (px).
    pub fn fitted_legend_width(&self) -> u32 {
        legend::width(self.lines.iter().map(|l| l.name.as_str()), LEGEND_FONT)
    }
}

/// Font size of the legend entries (px).
const LEGEND_FONT: u32 = 11;

pub fn draw(area: &Area, p: &LinePanel) -> anyhow::Result<()> {
    let width = match p.legend {
        Legend::None => None,
        Legend::Fit => Some(p.fitted_legend_width()),
        Legend::Width(w) => Some(w),
    };
    let (area, key) = match width {
        Some(w) => {
            let (plot, key) = legend::split(area, w);
            (plot, Some(key))
        }
        None => (area.clone(), None),
    };
    let area = &area;
    let ty = |v: f64| -> Option<f64> {
        if !v.is_finite() || (p.log_y && v <= 0.0) {
            None
        } else if p.log_y {
            Some(v.log10())
        } else {
            Some(v)
        }
    };
    // Ranges from the means and the error-bar ends that can be shown.
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for l in &p.lines {
        for &(x, m, s) in &l.points {
            if let Some(ym) = ty(m) {
                x0 = x0.min(x);
                x1 = x1.max(x);
                for y in [Some(ym), ty(m + s), ty(m - s)].into_iter().flatten() {
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
        }
    }
    if !y0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if p.log_y {
        // Never let a lower bar end stretch the axis by more than it shows.
        y0 = y0.max(y1 - 12.0);
    } else if y0 > 0.0 && y0 < 0.5 * y1 {
        y0 = 0.0;
    }
    let pad = 0.06 * (y1 - y0).max(1e-9);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let (x0, x1) = match &p.x_ticks {
        Some(t) => (-0.5, t.len().max(1) as f64 - 0.5),
        None if x1 > x0 => (x0, x1),
        None => (x0 - 0.5, x0 + 0.5),
    };
    let x_keys: Vec<f64> = match &p.x_ticks {
        Some(t) => (0..t.len()).map(|i| i as f64).collect(),
        None => nice_ticks(x0, x1, 8),
    };
    let y_keys: Vec<f64> = if p.log_y {
        let decades: Vec<f64> = (y0.ceil() as i64..=y1.floor() as i64)
            .map(|d| d as f64)
            .collect();
        if decades.len() >= 2 {
            decades
        } else {
            nice_ticks(y0, y1, 5)
        }
    } else {
        nice_ticks(y0, y1, 6)
    };
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 15))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(66)
        .build_cartesian_2d(Axis::new(x0..x1, x_keys), Axis::new(y0..y1, y_keys))?;
    let log = p.log_y;
    let x_fmt = |v: &f64| match &p.x_ticks {
        Some(t) => t.get(v.round() as usize).cloned().unwrap_or_default(),
        None => short(*v),
    };
    chart
        .configure_mesh()
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(235, 235, 235))
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&|v| {
            if !log {
                short(*v)
            } else if (v - v.round()).abs() < 1e-9 {
                format!("{:.0e}", 10f64.powf(*v))
            } else {
                format!("{:.1e}", 10f64.powf(*v))
            }
        })
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .draw()?;
    for (i, l) in p.lines.iter().enumerate() {
        let colour = palette(i);
        let pts: Vec<(f64, f64, Option<f64>, Option<f64>)> = l
            .points
            .iter()
            .filter_map(|&(x, m, s)| {
                ty(m).map(|ym| {
                    (
                        x,
                        ym,
                        ty(m + s),
                        ty(m - s).or(Some(y0)).filter(|_| s.is_finite()),
                    )
                })
            })
            .collect();
        chart.draw_series(LineSeries::new(
            pts.iter().map(|p| (p.0, p.1)),
            colour.stroke_width(2),
        ))?;
        chart.draw_series(
            pts.iter()
                .map(|p| Circle::new((p.0, p.1), 3, colour.filled())),
        )?;
        let cap = 0.08 * (x1 - x0) / (pts.len().max(4) as f64);
        for &(x, _, hi, lo) in &pts {
            if let (Some(hi), Some(lo)) = (hi, lo) {
                let style = colour.stroke_width(1);
                chart.draw_series([
                    PathElement::new(vec![(x, lo), (x, hi)], style),
                    PathElement::new(vec![(x - cap, hi), (x + cap, hi)], style),
                    PathElement::new(vec![(x - cap, lo), (x + cap, lo)], style),
                ])?;
            }
        }
    }
    if let Some(key) = key {
        let entries: Vec<Entry> = p
            .lines
            .iter()
            .enumerate()
            .map(|(i, l)| Entry::line(l.name.clone(), palette(i)))
            .collect();
        // The first row level with the plot's top (margin, then the caption).
        let top = 10 + if p.title.is_empty() { 0 } else { 22 } + LEGEND_FONT as i32;
        legend::draw(&key, &entries, LEGEND_FONT, top)?;
    }
    Ok(())
}

/// About `count` round tick values covering [lo, hi].
pub fn nice_ticks(lo: f64, hi: f64, count: usize) -> Vec<f64> {
    let span = (hi - lo).abs().max(1e-12);
    let raw = span / count.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// Compact numeric label.
pub fn short(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}
