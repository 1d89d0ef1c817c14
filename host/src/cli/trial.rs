//! `physrc trial`: run one trial of a scenario and print its record as one
//! line. This is the worker process of `physrc run --isolate`.
//!
//! Protocol with the parent: the record goes to stdout as one line starting
//! `physrc-record `, followed for the first trial of a point by its series
//! as a line starting `physrc-series ` (other stdout lines, e.g. a plugin's
//! own prints, are ignored). Exit status 0 means a record was printed, ok or
//! failed; [`WORKER_SETUP_FAILED`] that the trial could not be set up (an
//! environment problem: the parent stops the run); death by a signal is the
//! plugin's crash, which the parent records as the trial's failure.

use super::CliResult;
use crate::experiment::plan;
use crate::plugin::SearchPath;
use crate::run::{run_in_process, WORKER_RECORD, WORKER_SERIES, WORKER_SETUP_FAILED};
use crate::scenario::Scenario;
use anyhow::{anyhow, bail, Context};
use std::io::Read;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    scenario: PathBuf,
    /// Read the scenario text from stdin (SCENARIO still names it and
    /// anchors relative plugin paths).
    #[arg(long)]
    stdin: bool,
    /// Grid point index.
    #[arg(long)]
    point: usize,
    /// Trial index within the point.
    #[arg(long)]
    trial: u32,
    /// Refuse to run unless the scenario has this content hash.
    #[arg(long)]
    hash: Option<String>,
    /// Output folder, for the trial's dump (`[dump]`).
    #[arg(long)]
    output: Option<PathBuf>,
}

pub fn run(args: Args) -> CliResult {
    die_with_parent();
    let (scenario, point, plan) = match set_up(&args) {
        Ok(set) => set,
        Err(e) => {
            eprintln!("error: {e:#}");
            return Ok(ExitCode::from(WORKER_SETUP_FAILED));
        }
    };
    let out = args.output.clone().unwrap_or_else(|| scenario.output_dir());
    let (record, series) = run_in_process(&scenario, &point, &plan, args.trial, &out);
    let mut text = format!("{WORKER_RECORD}{}\n", serde_json::to_string(&record)?);
    if let Some(series) = series {
        text.push_str(&format!(
            "{WORKER_SERIES}{}\n",
            serde_json::to_string(&series)?
        ));
    }
    print!("{text}");
    Ok(ExitCode::SUCCESS)
}

fn set_up(
    args: &Args,
) -> anyhow::Result<(Scenario, crate::scenario::Point, crate::experiment::Plan)> {
    let scenario = if args.stdin {
        let mut text = String::new();
        std::io::stdin()
            .read_to_string(&mut text)
            .context("cannot read the scenario from stdin")?;
        Scenario::parse(&args.scenario, &text)?
    } else {
        Scenario::load(&args.scenario)?
    };
    if let Some(hash) = &args.hash {
        if *hash != scenario.hash {
            bail!(
                "{} has content hash {}, the run expects {hash}",
                args.scenario.display(),
                scenario.hash
            );
        }
    }
    let point = scenario
        .points()?
        .into_iter()
        .nth(args.point)
        .ok_or_else(|| anyhow!("--point {}: the grid has fewer points", args.point))?;
    let search = SearchPath::standard(Some(&scenario.dir()));
    let plan = plan(&scenario, &point, &search)?;
    Ok((scenario, point, plan))
}

/// A worker whose parent is gone (killed, or quit on a second Ctrl-C) has
/// no one to report to: have the kernel end it with the parent.
fn die_with_parent() {
    #[cfg(target_os = "linux")]
    // SAFETY: prctl with PR_SET_PDEATHSIG takes a signal number and no pointers.
    unsafe {
        libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
    }
}
