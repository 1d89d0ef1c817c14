//! `physrc report DIR`: rebuild a run's summary, figures and report from its
//! trial log (e.g. after a partial run, or with a newer physrc).

use super::CliResult;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// A run's output folder (holds trials.jsonl).
    dir: PathBuf,
}

pub fn run(args: Args) -> CliResult {
    let _lock = crate::run::lock::FolderLock::acquire(&args.dir, "report")?;
    let w = crate::report::write_all(&args.dir, false)?;
    println!(
        "{} trial(s) ok, {} failed; report: {}; summary: {}; {} figure(s) in {}",
        w.ok,
        w.failed,
        w.report.display(),
        w.summary.display(),
        w.figures.len(),
        args.dir.join(crate::report::figures::FOLDER).display()
    );
    Ok(ExitCode::SUCCESS)
}
