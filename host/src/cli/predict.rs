//! `physrc predict`: apply a saved readout (`[dump] readouts = true`) to
//! node data: a dump of a trial (CSV or .npz) or a recording with the
//! readout's node columns. Writes the predictions as CSV and, for targets
//! the data holds too, prints their NMSE.

use super::CliResult;
use crate::recorded::table::{list, Column};
use crate::recorded::Table;
use crate::run::saved::SavedReadout;
use nalgebra::DMatrix;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// A saved readout (readouts/*.json of a run's output folder).
    readout: PathBuf,
    /// Node data: a dump (CSV or .npz) or a recording (CSV, .npy, .npz).
    data: PathBuf,
    /// Only the rows of this phase of a dump ("washout", "train", "eval").
    #[arg(long)]
    phase: Option<String>,
    /// Write the predictions here (default: standard output).
    #[arg(long)]
    output: Option<PathBuf>,
}

/// The feature columns of `table` for `saved`: the dump's names, an .npz
/// dump's `nodes` array, or the recording's node columns with S rows per
/// step. Returns the columns and the rows per step.
fn features<'a>(
    saved: &SavedReadout,
    table: &'a Table,
) -> anyhow::Result<(Vec<&'a Column>, usize)> {
    let by_name: Option<Vec<&Column>> = saved.features.iter().map(|f| table.column(f)).collect();
    if let Some(columns) = by_name {
        return Ok((columns, 1));
    }
    let array: Vec<&Column> = table.matching("nodes");
    if array.len() == saved.features.len() && array.iter().all(|c| c.array.is_some()) {
        return Ok((array, 1));
    }
    let nodes: Option<Vec<&Column>> = saved.node_names.iter().map(|n| table.column(n)).collect();
    if let Some(columns) = nodes {
        return Ok((columns, saved.samples_per_step));
    }
    let missing = saved
        .features
        .iter()
        .find(|f| table.column(f).is_none())
        .cloned()
        .unwrap_or_default();
    anyhow::bail!(
        "{}: column `{missing}`: no such column; the readout needs its features ({}) or its \
         nodes ({}); the file has {}",
        table.file.display(),
        list(
            &saved
                .features
                .iter()
                .map(String::as_str)
                .collect::<Vec<_>>()
        ),
        list(
            &saved
                .node_names
                .iter()
                .map(String::as_str)
                .collect::<Vec<_>>()
        ),
        list(&table.names())
    )
}

pub fn run(args: Args) -> CliResult {
    let saved = SavedReadout::load(&args.readout)?;
    let table = Table::load(&args.data)?;
    let (columns, s) = features(&saved, &table)?;
    for c in &columns {
        table.check_finite(c)?;
    }
    let rows = columns[0].values.len();
    if rows % s != 0 {
        anyhow::bail!(
            "{}: {rows} rows do not split into steps of samples_per_step = {s} rows",
            table.file.display()
        );
    }
    let mut steps: Vec<usize> = (0..rows / s).collect();
    if let Some(phase) = &args.phase {
        let column = table
            .column("phase")
            .and_then(|c| c.text.as_ref())
            .ok_or_else(|| {
                anyhow::anyhow!(
                    "{}: column `phase`: no such text column (--phase needs a dump)",
                    table.file.display()
                )
            })?;
        if s != 1 {
            anyhow::bail!("--phase needs one row per step (a dump), not a recording");
        }
        steps.retain(|&k| column[k] == *phase);
        if steps.is_empty() {
            anyhow::bail!(
                "{}: column `phase`: no row is in phase '{phase}'",
                table.file.display()
            );
        }
    }
    let n = saved.node_names.len();
    let x = DMatrix::from_fn(steps.len(), saved.features.len(), |r, c| {
        let k = steps[r];
        if s == 1 {
            columns[c].values[k]
        } else {
            columns[c % n].values[k * s + c / n]
        }
    });
    let y = saved.predict(&x);

    let names = crate::run::dump::target_columns(&saved.targets, &saved.features);
    let mut text = names.join(",");
    text.push('\n');
    for r in 0..y.nrows() {
        let row: Vec<String> = y.row(r).iter().map(|v| format!("{v:?}")).collect();
        text.push_str(&row.join(","));
        text.push('\n');
    }
    match &args.output {
        Some(path) => std::fs::write(path, text)
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?,
        None => std::io::stdout().write_all(text.as_bytes())?,
    }

    // The data's own targets, where it has them: by name in a CSV dump, by
    // position in an .npz dump's `targets` array.
    let targets = table.matching("targets");
    for (p, (name, column)) in saved.targets.iter().zip(&names).enumerate() {
        let found = table
            .column(column)
            .or_else(|| table.column(name))
            .or_else(|| (targets.len() == saved.targets.len()).then(|| targets[p]));
        let Some(found) = found else { continue };
        if found.text.is_some() || s != 1 {
            continue;
        }
        let target: Vec<f64> = steps.iter().map(|&k| found.values[k]).collect();
        let output: Vec<f64> = y.column(p).iter().copied().collect();
        crate::say!(
            "{name}: nmse_paper = {} nmse_var = {} ({} rows)",
            crate::metrics::nmse_paper(&target, &output),
            crate::metrics::nmse_var(&target, &output),
            target.len()
        );
    }
    Ok(ExitCode::SUCCESS)
}
