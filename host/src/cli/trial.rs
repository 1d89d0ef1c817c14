//! `physrc trial`: run one trial of a scenario and print its record as one
//! line. This is the worker process of `physrc run --isolate`; its protocol
//! (both sides) is `run::worker`.

use super::CliResult;
use crate::run::worker::{serve, Request};
use std::path::PathBuf;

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
    /// Write the record to this file descriptor instead of stdout (the
    /// private pipe of `physrc run --isolate`).
    #[arg(long)]
    result_fd: Option<i32>,
}

pub fn run(args: Args) -> CliResult {
    serve(&Request {
        scenario: args.scenario,
        stdin: args.stdin,
        point: args.point,
        trial: args.trial,
        hash: args.hash,
        output: args.output,
        result_fd: args.result_fd,
    })
}
