//! `physrc merge DIR... --output OUT`: join the output folders of a sharded
//! run (`physrc run --shard K/N`) into one and write its report.
//!
//! Folders of different scenarios (by hash) are refused; a trial found in
//! several folders must be identical there (timings aside). Missing trials
//! (against the scenario's grid) are listed and make the exit status 1,
//! but what there is still gets written — unless `--strict`, which writes
//! nothing then. If OUT already holds an output folder of the same scenario,
//! its records join the merge. Exit status: 0 complete, 1 missing or failed
//! trials, 2 error.

use super::CliResult;
use crate::report::merge::{self, Shard};
use crate::run::lock::LOCK;
use anyhow::{bail, Context};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// The shard output folders.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// The merged output folder (may be one of the inputs).
    #[arg(long, short = 'o')]
    output: PathBuf,
    /// Write nothing if any trial of the grid is missing.
    #[arg(long)]
    strict: bool,
    /// Do not print the missing trials one by one.
    #[arg(long, short = 'q')]
    quiet: bool,
}

fn same(a: &std::path::Path, b: &std::path::Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

pub fn run(args: Args) -> CliResult {
    // Held from the first read to the report: no run may append meanwhile.
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("cannot create {}", args.output.display()))?;
    let _lock = crate::run::lock::FolderLock::acquire(&args.output, "merge")?;
    let mut shards: Vec<Shard> = Vec::new();
    for d in &args.dirs {
        if shards.iter().any(|s| same(&s.dir, d)) {
            continue;
        }
        // A shard still being run would be merged half-written.
        if !same(d, &args.output) {
            if let Some(who) = crate::run::lock::holder(d)? {
                bail!(
                    "{} is in use by {who}; wait for it to finish before merging it",
                    d.display()
                );
            }
        }
        shards.push(merge::load(d)?);
    }
    let out = &args.output;
    if out.exists() && !args.dirs.iter().any(|d| same(d, out)) {
        if out.join(crate::run::output::META).exists() {
            crate::say!(
                "note: {} already holds an output folder; its records join the merge",
                out.display()
            );
            shards.push(merge::load(out)?);
        } else if std::fs::read_dir(out)
            .map(|mut d| d.any(|e| e.map_or(true, |e| e.file_name() != LOCK)))
            .unwrap_or(false)
        {
            bail!(
                "{} exists, is not empty and is not an output folder",
                out.display()
            );
        }
    }
    let merged = merge::merge(&shards)?;
    for w in &merged.warnings {
        crate::say!("warning: {w}");
    }
    if !merged.missing.is_empty() {
        crate::say!("{} trial(s) of the grid are missing:", merged.missing.len());
        if !args.quiet {
            for (label, trial) in merged.missing.iter().take(50) {
                crate::say!("  {label} trial {trial}");
            }
            if merged.missing.len() > 50 {
                crate::say!("  … and {} more", merged.missing.len() - 50);
            }
        }
        if args.strict {
            bail!("--strict: nothing written");
        }
    }
    merge::write(out, &merged)?;
    let report = crate::report::write_all(out, false)?;
    println!(
        "merged {} folder(s): {} record(s) ({} duplicate(s) dropped), {} missing; {} ok, {} failed; report: {}",
        shards.len(),
        merged.records.len(),
        merged.duplicates,
        merged.missing.len(),
        report.ok,
        report.failed,
        report.report.display()
    );
    if !merged.missing.is_empty() || report.failed > 0 {
        if report.failed > 0 {
            crate::say!(
                "{} trial(s) failed; see the 'error' field of their records in trials.jsonl",
                report.failed
            );
        }
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}
