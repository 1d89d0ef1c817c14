//! `physrc trial`: run one trial of a scenario and print its record as one
//! JSON line. This is the worker process of `physrc run --isolate`.

use super::CliResult;
use crate::experiment::{plan, run_trial};
use crate::plugin::SearchPath;
use crate::scenario::Scenario;
use anyhow::anyhow;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    scenario: PathBuf,
    /// Grid point index.
    #[arg(long)]
    point: usize,
    /// Trial index within the point.
    #[arg(long)]
    trial: u32,
}

pub fn run(args: Args) -> CliResult {
    let scenario = Scenario::load(&args.scenario)?;
    let points = scenario.points()?;
    let point = points.get(args.point).ok_or_else(|| {
        anyhow!(
            "--point {}: the grid has {} points",
            args.point,
            points.len()
        )
    })?;
    let search = SearchPath::standard(Some(&scenario.dir()));
    let plan = plan(&scenario, point, &search)?;
    let outcome = run_trial(&scenario, point, &plan, args.trial);
    println!("{}", serde_json::to_string(&outcome.record)?);
    Ok(ExitCode::SUCCESS)
}
