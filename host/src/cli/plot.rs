//! `physrc plot`: line plots of CSV columns against a column (by default
//! `time`), one panel per `--y` list, as SVG — enough to look at a
//! `physrc simulate` run without leaving the terminal toolchain.

use super::number_table::NumberTable;
use super::CliResult;
use crate::report::figures::lines::{draw, Line, LinePanel};
use crate::report::figures::render;
use anyhow::{anyhow, bail, Context};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// The CSV file (a header row, then numbers).
    csv: PathBuf,
    /// Column for the x axis.
    #[arg(long, default_value = "time")]
    x: String,
    /// Comma-separated columns for one panel (at most 8); repeat for more
    /// panels (default: every column but x, 8 to a panel).
    #[arg(long = "y", value_name = "LIST")]
    panels: Vec<String>,
    /// Label each panel's y axis (one per --y, in order).
    #[arg(long = "y-label")]
    y_labels: Vec<String>,
    /// Figure title.
    #[arg(long, default_value = "")]
    title: String,
    /// Write the SVG here.
    #[arg(long, short = 'o')]
    output: PathBuf,
}

/// Series drawn in one panel at most: beyond, colours and the legend blur.
const PANEL_SERIES: usize = 8;
/// Panels one figure holds at most.
const MAX_PANELS: usize = 12;

pub fn run(args: Args) -> CliResult {
    let table = NumberTable::read(&args.csv)?;
    let header: Vec<&str> = table.header.iter().map(String::as_str).collect();
    let column = |name: &str| {
        header.iter().position(|h| *h == name).ok_or_else(|| {
            anyhow!(
                "{}: no column '{name}' (columns: {})",
                args.csv.display(),
                header.join(", ")
            )
        })
    };
    let rows: Vec<Vec<f64>> = table.rows.into_iter().map(|(_, r)| r).collect();
    let xi = column(&args.x)?;
    let panels: Vec<Vec<String>> = if args.panels.is_empty() {
        // Every column but x, at most PANEL_SERIES to a panel.
        let all: Vec<String> = header
            .iter()
            .filter(|h| **h != args.x)
            .map(|h| h.to_string())
            .collect();
        if all.len() > PANEL_SERIES * MAX_PANELS {
            bail!(
                "{}: {} columns would need more than {MAX_PANELS} panels; choose some with \
                 --y LIST (repeat --y for more panels)",
                args.csv.display(),
                all.len()
            );
        }
        all.chunks(PANEL_SERIES).map(<[String]>::to_vec).collect()
    } else {
        args.panels
            .iter()
            .map(|p| p.split(',').map(|s| s.trim().to_string()).collect())
            .collect()
    };
    if panels
        .iter()
        .any(|p| p.is_empty() || p.iter().any(|s| s.is_empty()))
    {
        bail!("--y: every list must name at least one column");
    }
    if let Some(p) = panels.iter().find(|p| p.len() > PANEL_SERIES) {
        bail!(
            "--y '{}': {} columns in one panel, at most {PANEL_SERIES} stay readable; split \
             them over several --y lists",
            p.join(","),
            p.len()
        );
    }
    let mut specs = Vec::new();
    for (k, names) in panels.iter().enumerate() {
        let mut series = Vec::new();
        for name in names {
            let c = column(name)?;
            series.push(Line {
                name: name.clone(),
                points: rows.iter().map(|r| (r[xi], r[c], f64::NAN)).collect(),
            });
        }
        specs.push(LinePanel {
            title: String::new(),
            x_label: if args.x == "time" {
                "time (s)".to_string()
            } else {
                args.x.clone()
            },
            y_label: args.y_labels.get(k).cloned().unwrap_or_default(),
            x_ticks: None,
            log_y: false,
            lines: series,
        });
    }
    let height = 80 + 300 * specs.len() as u32;
    let svg = render(900, height, &args.title, |area| {
        for (panel, spec) in area.split_evenly((specs.len(), 1)).iter().zip(&specs) {
            draw(panel, spec)?;
        }
        Ok(())
    })?;
    std::fs::write(&args.output, svg)
        .with_context(|| format!("cannot write {}", args.output.display()))?;
    println!("wrote {}", args.output.display());
    Ok(ExitCode::SUCCESS)
}
