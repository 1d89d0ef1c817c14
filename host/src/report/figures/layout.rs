//! How a table is drawn: per slice (one value of the axes other than A and
//! τ), a map over (A, τ) when both vary, a line over A or τ when one does,
//! or a one-point summary; when every slice is one point, a line over the
//! other axes instead.

use crate::report::aggregate::{value_text, PointAgg, Table, AMPLITUDE_KEY, TAU_KEY};
use crate::report::grid::{num, Grid};

pub enum Shape<'a> {
    /// Both A and τ vary.
    Map(Grid<'a>),
    /// One axis varies: tick labels and the point at each tick.
    Line {
        axis: String,
        ticks: Vec<String>,
        points: Vec<&'a PointAgg>,
    },
    /// One point.
    Single(&'a PointAgg),
}

pub struct Layout<'a> {
    /// Slice label (other axes' values), empty if none.
    pub slice: String,
    /// File name suffix, empty or `__<slice>`.
    pub suffix: String,
    pub shape: Shape<'a>,
    /// All points drawn.
    pub points: Vec<&'a PointAgg>,
}

impl Layout<'_> {
    /// " (slice)" for titles.
    pub fn title_suffix(&self) -> String {
        if self.slice.is_empty() {
            String::new()
        } else {
            format!(" — {}", self.slice)
        }
    }
}

pub fn layouts(table: &Table) -> Vec<Layout<'_>> {
    let slices = table.slices();
    if slices.len() > 1 && slices.iter().all(|s| s.points.len() == 1) {
        // A grid over other axes only: one line across them.
        let points: Vec<&PointAgg> = slices.iter().map(|s| s.points[0]).collect();
        let varying: Vec<&String> = table
            .keys
            .iter()
            .filter(|k| {
                let first = points[0].point.get(*k);
                points.iter().any(|p| p.point.get(*k) != first)
            })
            .collect();
        let (axis, ticks) = if varying.len() == 1 {
            let key = varying[0];
            let ticks = points
                .iter()
                .map(|p| p.point.get(key).map(value_text).unwrap_or_default())
                .collect();
            (key.clone(), ticks)
        } else {
            (
                "grid point".to_string(),
                points.iter().map(|p| p.slice_label()).collect(),
            )
        };
        return vec![Layout {
            slice: String::new(),
            suffix: String::new(),
            shape: Shape::Line {
                axis,
                ticks,
                points: points.clone(),
            },
            points,
        }];
    }
    slices
        .into_iter()
        .map(|s| {
            let grid = Grid::new(&s.points);
            let shape = if grid.amps.len() >= 2 && grid.taus.len() >= 2 {
                Shape::Map(grid)
            } else if grid.amps.len() >= 2 || grid.taus.len() >= 2 {
                let by_amp = grid.amps.len() >= 2;
                let mut points = s.points.clone();
                points.sort_by(|a, b| {
                    let k = |p: &PointAgg| if by_amp { p.amplitude } else { p.tau };
                    k(a).total_cmp(&k(b))
                });
                let ticks = points
                    .iter()
                    .map(|p| num(if by_amp { p.amplitude } else { p.tau }))
                    .collect();
                let axis = if by_amp { "A" } else { "τ (s)" }.to_string();
                Shape::Line {
                    axis,
                    ticks,
                    points,
                }
            } else {
                Shape::Single(s.points[0])
            };
            let suffix = if s.label.is_empty() {
                String::new()
            } else {
                format!("__{}", super::file_safe(&short_slice(s.points[0])))
            };
            Layout {
                slice: s.label,
                suffix,
                shape,
                points: s.points,
            }
        })
        .collect()
}

/// `spectral_radius-0.9`: the other axes by the last part of their key.
fn short_slice(p: &PointAgg) -> String {
    p.point
        .iter()
        .filter(|(k, _)| k.as_str() != AMPLITUDE_KEY && k.as_str() != TAU_KEY)
        .map(|(k, v)| format!("{}-{}", k.rsplit('.').next().unwrap_or(k), value_text(v)))
        .collect::<Vec<_>>()
        .join("_")
}
