//! SVG figures of a run (plotters, SVG backend only): NMSE maps over (A, τ)
//! per named target (Fig. 4), C_n maps and MF_d profiles (Fig. 5), and the
//! time-series figure (Figs. 2–3). Grids without both an A and a τ axis
//! get line plots over the axis they have, or a one-point summary.

mod axis;
mod capacity;
pub(crate) mod colour;
pub mod comparison;
pub(crate) mod heatmap;
mod ipc;
mod layout;
pub mod legend;
pub mod lines;
mod nmse;
mod timeseries;

use super::aggregate::Table;
use super::series::{self, Series};
use anyhow::Context;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

pub use layout::{layouts, Layout};

/// The drawing surface every panel draws on.
pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// The folder, below the output folder, that holds the figures.
pub const FOLDER: &str = "figures";
/// Axis titles of the (A, τ) maps: A is a bound on dimensionless weights.
pub const AMPLITUDE_AXIS: &str = "A (input-weight bound, no unit)";
pub const TAU_AXIS: &str = "τ (s)";

/// One written figure.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Path relative to the output folder, e.g. `figures/nmse_NARMA2.svg`.
    pub file: String,
    pub title: String,
    pub description: String,
    pub svg: String,
}

/// Every figure of `table` (and of the series, if any), rendered.
pub fn build(table: &Table, series: &[Series]) -> anyhow::Result<Vec<Figure>> {
    let mut out = Vec::new();
    for layout in layouts(table) {
        out.extend(nmse::figures(table, &layout)?);
        out.extend(capacity::figures(table, &layout)?);
        out.extend(ipc::figures(table, &layout)?);
    }
    if let Some(s) = series::pick(series) {
        out.push(Figure {
            file: format!("{FOLDER}/timeseries.svg"),
            title: timeseries::title(s),
            description: format!(
                "input u (step plot), the {} nodes (normalized) and each named target against the readout output, point {}",
                s.nodes.len(),
                s.point_label
            ),
            svg: timeseries::svg(s)?,
        });
    }
    Ok(out)
}

/// Render and write every figure into `dir/figures/`; returns them.
pub fn write(dir: &Path, table: &Table, series: &[Series]) -> anyhow::Result<Vec<Figure>> {
    let figures = build(table, series)?;
    save(dir, &figures)?;
    Ok(figures)
}

/// Write `figures` into `dir/figures/`.
pub fn save(dir: &Path, figures: &[Figure]) -> anyhow::Result<()> {
    let folder = dir.join(FOLDER);
    // The output folder is not trusted: no link is followed (files.rs).
    crate::files::ensure_dir(&folder)
        .with_context(|| format!("cannot create {}", folder.display()))?;
    for f in figures {
        crate::files::write_atomic(&dir.join(&f.file), f.svg.as_bytes())?;
    }
    Ok(())
}

/// An SVG document of `width` × `height` with `title` on top; `draw` fills
/// the area below the title.
pub fn render(
    width: u32,
    height: u32,
    title: &str,
    draw: impl FnOnce(&Area) -> anyhow::Result<()>,
) -> anyhow::Result<String> {
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE)?;
        let inner = root.titled(title, ("sans-serif", 19))?;
        draw(&inner)?;
        root.present()?;
    }
    Ok(buf)
}

/// A file-name-safe version of a label.
pub(crate) fn file_safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

#[cfg(test)]
mod tests;
