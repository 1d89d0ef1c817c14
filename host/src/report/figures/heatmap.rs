//! A heat-map panel over two categorical axes, with the value printed in
//! each cell and a colour bar beside it.

use super::axis::Axis;
use super::colour::{text_on, viridis, Scale, MISSING};
use super::Area;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

pub struct HeatMap {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_ticks: Vec<String>,
    pub y_ticks: Vec<String>,
    /// `[y][x]`; NaN where there is no value.
    pub values: Vec<Vec<f64>>,
    /// `[y][x]`: a second line per cell (e.g. failed trials), or empty.
    pub notes: Vec<Vec<String>>,
    pub log: bool,
    pub format: fn(f64) -> String,
    /// What the colour bar shows, e.g. "NMSE_paper (log scale)".
    pub bar_label: String,
    /// A scale shared with other panels; None fits this panel's values.
    pub shared: Option<Scale>,
}

const BAR_WIDTH: u32 = 112;

pub fn draw(area: &Area, h: &HeatMap) -> anyhow::Result<()> {
    let (width, _) = area.dim_in_pixel();
    let (main, bar) = area.split_horizontally(width.saturating_sub(BAR_WIDTH));
    let scale = h
        .shared
        .unwrap_or_else(|| Scale::fit(h.values.iter().flatten().copied(), h.log));
    let (nx, ny) = (h.x_ticks.len().max(1), h.y_ticks.len().max(1));
    let centres = |n: usize| (0..n).map(|i| i as f64 + 0.5).collect::<Vec<_>>();
    let mut chart = ChartBuilder::on(&main)
        .caption(&h.title, ("sans-serif", 15))
        .margin(8)
        .x_label_area_size(42)
        .y_label_area_size(62)
        .build_cartesian_2d(
            Axis::new(0f64..nx as f64, centres(nx)),
            Axis::new(0f64..ny as f64, centres(ny)),
        )?;
    let tick =
        |ticks: &[String], v: f64| ticks.get(v.floor() as usize).cloned().unwrap_or_default();
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(h.x_label.as_str())
        .y_desc(h.y_label.as_str())
        .x_label_formatter(&|v| tick(&h.x_ticks, *v))
        .y_label_formatter(&|v| tick(&h.y_ticks, *v))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()?;
    let font = if nx > 8 || ny > 10 { 10 } else { 13 };
    for (j, row) in h.values.iter().enumerate() {
        for (i, &v) in row.iter().enumerate() {
            let (x, y) = (i as f64, j as f64);
            let fill = scale.position(v).map_or(MISSING, viridis);
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x, y), (x + 1.0, y + 1.0)],
                fill.filled(),
            )))?;
            let label = if v.is_nan() {
                "n/a".to_string()
            } else {
                (h.format)(v)
            };
            let note = h
                .notes
                .get(j)
                .and_then(|r| r.get(i))
                .filter(|n| !n.is_empty());
            let ink = text_on(fill);
            let style = TextStyle::from(("sans-serif", font).into_font())
                .color(&ink)
                .pos(Pos::new(HPos::Center, VPos::Center));
            let at = if note.is_some() { 0.62 } else { 0.5 };
            chart.draw_series(std::iter::once(Text::new(label, (x + 0.5, y + at), style)))?;
            if let Some(n) = note {
                let small = TextStyle::from(("sans-serif", font - 2).into_font())
                    .color(&ink)
                    .pos(Pos::new(HPos::Center, VPos::Center));
                chart.draw_series(std::iter::once(Text::new(
                    n.clone(),
                    (x + 0.5, y + 0.34),
                    small,
                )))?;
            }
        }
    }
    colour_bar(&bar, &scale, h.format, &h.bar_label)
}

/// A vertical colour bar for `scale`, its ticks in data units and its axis
/// titled `label`.
fn colour_bar(
    area: &Area,
    scale: &Scale,
    format: fn(f64) -> String,
    label: &str,
) -> anyhow::Result<()> {
    let ticks = bar_ticks(scale);
    let mut chart = ChartBuilder::on(area)
        .margin_top(34)
        .margin_bottom(50)
        .margin_left(6)
        .margin_right(4)
        .set_label_area_size(LabelAreaPosition::Right, 80)
        .build_cartesian_2d(0f64..1f64, Axis::new(scale.lo..scale.hi, ticks))?;
    let log = scale.log;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_label_formatter(&|v| {
            if log {
                format(10f64.powf(*v))
            } else {
                format(*v)
            }
        })
        .y_desc(label)
        .label_style(("sans-serif", 11))
        .axis_desc_style(("sans-serif", 12))
        .draw()?;
    let steps = 64;
    let dy = (scale.hi - scale.lo) / steps as f64;
    chart.draw_series((0..steps).map(|k| {
        let y = scale.lo + k as f64 * dy;
        Rectangle::new(
            [(0.0, y), (1.0, y + dy)],
            viridis((k as f64 + 0.5) / steps as f64).filled(),
        )
    }))?;
    Ok(())
}

/// Integer decades on a log scale when there are at least two, else five
/// evenly spaced values.
fn bar_ticks(scale: &Scale) -> Vec<f64> {
    if scale.log {
        let decades: Vec<f64> = (scale.lo.ceil() as i64..=scale.hi.floor() as i64)
            .map(|d| d as f64)
            .collect();
        if decades.len() >= 2 {
            return decades;
        }
    }
    (0..5)
        .map(|k| scale.lo + (scale.hi - scale.lo) * k as f64 / 4.0)
        .collect()
}

/// Per cell of `grid`: "all N failed", "no trials", "k failed" or "".
pub fn notes(grid: &crate::report::grid::Grid) -> Vec<Vec<String>> {
    (0..grid.taus.len())
        .map(|it| {
            (0..grid.amps.len())
                .map(|ia| match grid.get(ia, it) {
                    None => "no trials".to_string(),
                    Some(p) if p.ok == 0 => format!("all {} failed", p.failed),
                    Some(p) if p.failed > 0 => format!("{} failed", p.failed),
                    Some(_) => String::new(),
                })
                .collect()
        })
        .collect()
}
