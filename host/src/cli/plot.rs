//! `physrc plot`: line plots of CSV columns against a column (by default
//! `time`), stacked panels, as SVG — enough to look at a `physrc simulate`
//! run without leaving the terminal toolchain.

use super::number_table::NumberTable;
use super::CliResult;
use crate::plugin::SearchPath;
use crate::report::figures::lines::{draw, Legend, Line, LinePanel};
use crate::report::figures::render;
use anyhow::{anyhow, bail, Context};
use physrc_abi::Causality;
use std::collections::HashMap;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
#[command(after_help = "\
Without --y, each quantity gets a panel of its own: the elements of an array \
(tip[0], tip[1], …) share one, and so do scalar columns with the same unit \
when --units knows it; an array of more than 10 elements is split evenly over \
several panels. When a panel has more than one line, every panel gets a \
legend column beside its plot, naming its lines, where it covers no data.

Examples:
  physrc simulate cc-arm --input docs/figures/step.csv --stop-time 3 --step 0.02 \\
      --outputs tip,kinetic_energy --output step.csv
  physrc plot step.csv --units cc-arm -o step.svg
  physrc plot step.csv --y 'tip[6],tip[7],tip[8]' --y-label 'arm tip (m)' \\
      --title 'A pressure step' -o step.svg")]
pub struct Args {
    /// The CSV file: a header row, then rows of numbers (what `physrc
    /// simulate` writes; a byte-order mark, quoted headers and `#` comment
    /// lines are fine).
    csv: PathBuf,
    /// Column for the x axis. Labelled `time (s)` when it is `time`, else
    /// with the column's name.
    #[arg(long, value_name = "COL", default_value = "time")]
    x: String,
    /// Columns for one panel, comma-separated (at most 10); repeat --y for
    /// more panels, stacked top to bottom in the order given. Default: one
    /// panel per quantity (see below).
    #[arg(long = "y", value_name = "LIST")]
    panels: Vec<String>,
    /// The y-axis label of a panel: the first --y-label labels the first
    /// panel, and so on. Default: the panel's quantity, with its unit when
    /// --units knows it (`tip (m)`).
    #[arg(long = "y-label", value_name = "LABEL")]
    y_labels: Vec<String>,
    /// Title above the panels (default: none).
    #[arg(long, value_name = "TEXT")]
    title: Option<String>,
    /// Plugin id, plugin library or FMU whose declared outputs give the
    /// columns' units, for the default y-axis labels and panels: the
    /// component the CSV came from (e.g. `cc-arm`).
    #[arg(long, value_name = "PLUGIN")]
    units: Option<String>,
    /// Write the SVG here.
    #[arg(long, short = 'o', value_name = "FIG.svg")]
    output: PathBuf,
}

/// Series drawn in one panel at most: the categorical palette's colours.
const PANEL_SERIES: usize = 10;
/// Panels one figure holds at most.
const MAX_PANELS: usize = 12;

/// The quantity a column shows: `tip[3]` → `tip`, `kinetic_energy` → itself.
fn quantity(column: &str) -> &str {
    match column.split_once('[') {
        Some((name, rest)) if !name.is_empty() && rest.ends_with(']') => name,
        _ => column,
    }
}

/// A default panel: its columns and its y-axis label.
#[derive(Debug, PartialEq)]
struct Panel {
    columns: Vec<String>,
    label: String,
}

/// The default panels of `columns`: one per quantity (an array's elements
/// together, split evenly into panels of at most `PANEL_SERIES`), and the
/// scalars that share a known unit together, so that no axis mixes units.
fn default_panels(columns: &[&str], units: &HashMap<String, String>) -> Vec<Panel> {
    // Quantities in the order they first appear, each with its columns.
    let mut groups: Vec<(String, Vec<String>)> = Vec::new();
    for &c in columns {
        let q = quantity(c);
        match groups.iter_mut().find(|(name, _)| name == q) {
            Some((_, cols)) => cols.push(c.to_string()),
            None => groups.push((q.to_string(), vec![c.to_string()])),
        }
    }
    let unit = |q: &str| units.get(q).filter(|u| !u.is_empty()).cloned();
    let label = |name: &str, unit: Option<String>| match unit {
        Some(u) => format!("{name} ({u})"),
        None => name.to_string(),
    };
    let mut panels: Vec<Panel> = Vec::new();
    // Where the panel of scalars of each unit went.
    let mut scalar_panel: HashMap<String, usize> = HashMap::new();
    for (q, cols) in groups {
        let u = unit(&q);
        if cols.len() == 1 && cols[0] == q {
            if let Some(u) = &u {
                if let Some(&k) = scalar_panel.get(u) {
                    let p: &mut Panel = &mut panels[k];
                    if p.columns.len() < PANEL_SERIES {
                        p.columns.push(q.clone());
                        p.label = format!("{} ({u})", shared_word(&p.columns));
                        continue;
                    }
                }
                scalar_panel.insert(u.clone(), panels.len());
            }
            panels.push(Panel {
                columns: cols,
                label: label(&q, u),
            });
            continue;
        }
        let parts = cols.len().div_ceil(PANEL_SERIES);
        let size = cols.len().div_ceil(parts);
        for chunk in cols.chunks(size) {
            panels.push(Panel {
                columns: chunk.to_vec(),
                label: label(&q, u.clone()),
            });
        }
    }
    panels
}

/// The last word (after `_`) all `names` end with, e.g. `energy` for
/// `kinetic_energy` and `potential_energy`, else `value`.
fn shared_word(names: &[String]) -> &str {
    let last = |n: &str| n.rsplit('_').next().unwrap_or(n).to_string();
    let word = names[0].rsplit('_').next().unwrap_or(&names[0]);
    if names.len() > 1 && names.iter().all(|n| n.contains('_') && last(n) == word) {
        word
    } else {
        "value"
    }
}

/// The units `plugin` declares for its outputs, by name.
fn declared_units(plugin: &str) -> anyhow::Result<HashMap<String, String>> {
    let component = crate::catalog::resolve(&SearchPath::standard(None), plugin)
        .with_context(|| format!("--units {plugin}"))?;
    Ok(component
        .desc()
        .with_causality(Causality::Output)
        .map(|v| (v.name.clone(), v.unit.clone()))
        .collect())
}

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
    let units = match &args.units {
        Some(plugin) => declared_units(plugin)?,
        None => HashMap::new(),
    };
    let panels: Vec<Panel> = if args.panels.is_empty() {
        let others: Vec<&str> = header.iter().copied().filter(|h| *h != args.x).collect();
        let panels = default_panels(&others, &units);
        if panels.len() > MAX_PANELS {
            bail!(
                "{}: its columns would need {} panels, more than {MAX_PANELS}; choose some \
                 with --y LIST (repeat --y for more panels)",
                args.csv.display(),
                panels.len()
            );
        }
        panels
    } else {
        args.panels
            .iter()
            .map(|p| {
                let columns: Vec<String> = p.split(',').map(|s| s.trim().to_string()).collect();
                // One quantity: its name and unit; several: no guess.
                let q = quantity(&columns[0]);
                let label = if columns.iter().all(|c| quantity(c) == q) {
                    match units.get(q).filter(|u| !u.is_empty()) {
                        Some(u) => format!("{q} ({u})"),
                        None => q.to_string(),
                    }
                } else {
                    String::new()
                };
                Panel { columns, label }
            })
            .collect()
    };
    if panels
        .iter()
        .any(|p| p.columns.is_empty() || p.columns.iter().any(|s| s.is_empty()))
    {
        bail!("--y: every list must name at least one column");
    }
    if let Some(p) = panels.iter().find(|p| p.columns.len() > PANEL_SERIES) {
        bail!(
            "--y '{}': {} columns in one panel, at most {PANEL_SERIES} stay readable; split \
             them over several --y lists",
            p.columns.join(","),
            p.columns.len()
        );
    }
    let mut specs = Vec::new();
    for (k, panel) in panels.iter().enumerate() {
        let mut series = Vec::new();
        for name in &panel.columns {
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
            y_label: args
                .y_labels
                .get(k)
                .cloned()
                .unwrap_or_else(|| panel.label.clone()),
            x_ticks: None,
            log_y: false,
            lines: series,
            legend: Legend::None,
        });
    }
    // Stacked panels share one legend column width, so their x axes line up.
    if panels.iter().any(|p| p.columns.len() > 1) {
        let width = specs.iter().map(LinePanel::fitted_legend_width).max();
        for spec in &mut specs {
            spec.legend = Legend::Width(width.unwrap_or(0));
        }
    }
    let height = 80 + 300 * specs.len() as u32;
    let svg = render(900, height, args.title.as_deref().unwrap_or(""), |area| {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn units() -> HashMap<String, String> {
        [
            ("tip", "m"),
            ("q", "m"),
            ("kinetic_energy", "J"),
            ("potential_energy", "J"),
            ("steps", ""),
        ]
        .into_iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect()
    }

    fn columns(panels: &[Panel]) -> Vec<Vec<&str>> {
        panels
            .iter()
            .map(|p| p.columns.iter().map(String::as_str).collect())
            .collect()
    }

    /// A `simulate` output of the arm: the tips in one panel in metres,
    /// the energies together in joules, the step count alone.
    #[test]
    fn default_panels_keep_one_unit_to_an_axis() {
        let tip: Vec<String> = (0..9).map(|i| format!("tip[{i}]")).collect();
        let mut cols: Vec<&str> = tip.iter().map(String::as_str).collect();
        cols.extend(["kinetic_energy", "potential_energy", "steps"]);
        let panels = default_panels(&cols, &units());
        assert_eq!(
            columns(&panels),
            vec![
                tip.iter().map(String::as_str).collect(),
                vec!["kinetic_energy", "potential_energy"],
                vec!["steps"],
            ]
        );
        let labels: Vec<&str> = panels.iter().map(|p| p.label.as_str()).collect();
        assert_eq!(labels, ["tip (m)", "energy (J)", "steps"]);
    }

    /// Without units no scalars are merged (their units are unknown), and
    /// an array longer than a panel holds is split evenly.
    #[test]
    fn default_panels_without_units_and_long_arrays() {
        let q: Vec<String> = (0..12).map(|i| format!("q[{i}]")).collect();
        let mut cols: Vec<&str> = q.iter().map(String::as_str).collect();
        cols.extend(["kinetic_energy", "potential_energy"]);
        let panels = default_panels(&cols, &HashMap::new());
        let sizes: Vec<usize> = panels.iter().map(|p| p.columns.len()).collect();
        assert_eq!(sizes, [6, 6, 1, 1]);
        let labels: Vec<&str> = panels.iter().map(|p| p.label.as_str()).collect();
        assert_eq!(labels, ["q", "q", "kinetic_energy", "potential_energy"]);
    }

    #[test]
    fn a_column_names_its_quantity() {
        assert_eq!(quantity("tip[10]"), "tip");
        assert_eq!(quantity("kinetic_energy"), "kinetic_energy");
        assert_eq!(quantity("[3]"), "[3]");
        assert_eq!(quantity("a[b"), "a[b");
    }
}
