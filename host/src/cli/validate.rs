//! `physrc validate SCENARIO`: everything `physrc run` checks before its
//! first trial — the file, the grid, every point planned against the
//! plugins (or, with `[data]`, against the recordings), and what the output
//! folder holds — with nothing run and nothing written.

use super::CliResult;
use crate::plugin::SearchPath;
use crate::scenario::Scenario;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (TOML).
    scenario: PathBuf,
    /// The output folder a run would use (default: the scenario's
    /// `output`, or runs/<name>).
    #[arg(long)]
    output: Option<PathBuf>,
}

pub fn run(args: Args) -> CliResult {
    let scenario = Scenario::load(&args.scenario)?;
    let points = scenario.points()?;
    if scenario.base.data.is_some() {
        crate::run::recorded::plan_all(&scenario, &points)?;
    } else {
        let search = SearchPath::standard(Some(&scenario.dir()));
        for p in &points {
            crate::experiment::plan(&scenario, p, &search)?;
        }
    }
    let trials = scenario.base.sweep.trials as usize;
    let out = args.output.unwrap_or_else(|| scenario.output_dir());
    println!(
        "{}: valid; {} point(s) × {trials} trial(s) = {} trial(s), every point planned{}",
        args.scenario.display(),
        points.len(),
        points.len() * trials,
        if scenario.base.data.is_some() {
            " against its recordings"
        } else {
            " against the plugins"
        }
    );
    println!(
        "output {}: {}",
        out.display(),
        crate::run::output::status(&out, &scenario)?
    );
    Ok(ExitCode::SUCCESS)
}
