//! Command-line interface: argument parsing and one module per subcommand.
//! Subcommands print for people by default; `--json` where offered is for
//! tools and scripts.

mod bench;
mod check;
mod fmu;
mod inspect;
mod list;
mod merge;
mod plot;
mod report;
mod run;
mod simulate;
mod trial;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "physrc",
    version,
    about = "Co-simulation host for physical reservoir computing"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List the plugins found on the search path and their components.
    List(list::Args),
    /// Show a component's descriptor and variable table.
    Inspect(inspect::Args),
    /// Drive one component with parameters and inputs; write its outputs as CSV.
    Simulate(simulate::Args),
    /// Check a plugin against the ABI contract (each check in its own process).
    Check(check::Args),
    /// Run a scenario: one point or a sweep, resumable; writes records, summary, figures and report.
    Run(run::Args),
    /// FMI: export a component as a co-simulation FMU (FMUs are run wherever a plugin is accepted).
    Fmu(fmu::Args),
    /// Plot CSV columns (e.g. a `simulate` output) as an SVG line figure.
    Plot(plot::Args),
    /// Measure the real-time factor of model plugins and project the paper sweep's wall time.
    Bench(bench::Args),
    /// Rebuild a run's summary.csv, figures and report.md from its trial log.
    Report(report::Args),
    /// Join the output folders of a sharded run into one, checked for missing trials.
    Merge(merge::Args),
    /// Run one trial of a scenario and print its record (the worker of `run --isolate`).
    #[command(hide = true)]
    Trial(trial::Args),
}

/// Parse arguments, run the subcommand, map errors to an exit status.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::List(args) => list::run(args),
        Command::Inspect(args) => inspect::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Check(args) => check::run(args),
        Command::Run(args) => run::run_cmd(args),
        Command::Report(args) => report::run(args),
        Command::Merge(args) => merge::run(args),
        Command::Trial(args) => trial::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Plot(args) => plot::run(args),
        Command::Fmu(args) => fmu::run(args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Errors of the CLI layer: a message for the user.
pub type CliResult = Result<ExitCode, anyhow::Error>;
