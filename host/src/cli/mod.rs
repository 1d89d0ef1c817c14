//! Command-line interface: argument parsing and one module per subcommand.
//! Subcommands print for people by default; `--json` where offered is for
//! tools and scripts.

mod analyse;
mod args;
mod bench;
mod check;
mod compare;
mod fmu;
mod input_table;
mod inspect;
mod ipc_lines;
mod list;
mod merge;
mod number_table;
mod plot;
mod predict;
mod report;
mod run;
mod simulate;
mod trial;
mod validate;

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
    /// Check a scenario as `run` would before its first trial (plan every point); run nothing.
    Validate(validate::Args),
    /// Analyse recordings made outside physrc (CSV, .npy, .npz) as `run` analyses a simulation.
    Analyse(analyse::Args),
    /// Apply a saved readout (`[dump] readouts = true`) to node data; print NMSE where targets are given.
    Predict(predict::Args),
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
    /// Compare a run's means with a reference run's, in standard errors of the reference.
    Compare(compare::Args),
    /// Run one trial of a scenario and print its record (the worker of `run --isolate`).
    #[command(hide = true)]
    Trial(trial::Args),
    /// Load one library and report by exit status (the search-path probe).
    #[command(hide = true, name = "probe-library")]
    ProbeLibrary { library: std::path::PathBuf },
}

/// Parse arguments, run the subcommand, map errors to an exit status. A
/// reader that closed its end of stdout early (`physrc list | head`) ends
/// the command quietly with status 0, as it does for other Unix tools.
pub fn main() -> ExitCode {
    quiet_broken_pipes();
    match std::panic::catch_unwind(dispatch) {
        Ok(code) => code,
        Err(payload) if is_broken_pipe(panic_text(&*payload)) => ExitCode::SUCCESS,
        Err(payload) => std::panic::resume_unwind(payload),
    }
}

/// The message of a panic payload (`panic!` gives `&str` or `String`).
fn panic_text(payload: &(dyn std::any::Any + Send)) -> &str {
    payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("")
}

/// What `println!` panics with when stdout's reader has gone away.
fn is_broken_pipe(message: &str) -> bool {
    message.starts_with("failed printing to std") && message.contains("Broken pipe")
}

/// Keep the default panic message for every panic but a broken pipe's.
fn quiet_broken_pipes() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if !is_broken_pipe(panic_text(info.payload())) {
            default(info);
        }
    }));
}

fn dispatch() -> ExitCode {
    let cli = Cli::parse();
    match execute(cli.command) {
        Ok(code) => code,
        Err(e) => {
            crate::say!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// One command line (without the program name) run in this process, for a
/// host embedding physrc (the Python package in `python/`): a bad command
/// line or a failed command comes back as its message instead of ending
/// the process. Ok(true) is exit status 0.
pub fn run_command(args: &[String]) -> Result<bool, String> {
    let argv = std::iter::once("physrc".to_string()).chain(args.iter().cloned());
    let cli = Cli::try_parse_from(argv).map_err(|e| e.to_string())?;
    execute(cli.command)
        .map(|code| code == ExitCode::SUCCESS)
        .map_err(|e| format!("{e:#}"))
}

fn execute(command: Command) -> CliResult {
    match command {
        Command::List(args) => list::run(args),
        Command::Inspect(args) => inspect::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Check(args) => check::run(args),
        Command::Run(args) => run::run_cmd(args),
        Command::Analyse(args) => analyse::run(args),
        Command::Predict(args) => predict::run(args),
        Command::Report(args) => report::run(args),
        Command::Merge(args) => merge::run(args),
        Command::Compare(args) => compare::run(args),
        Command::Validate(args) => validate::run(args),
        Command::Trial(args) => trial::run(args),
        Command::ProbeLibrary { library } => {
            Ok(ExitCode::from(crate::catalog::probe_child(&library) as u8))
        }
        Command::Bench(args) => bench::run(args),
        Command::Plot(args) => plot::run(args),
        Command::Fmu(args) => fmu::run(args),
    }
}

/// Errors of the CLI layer: a message for the user.
pub type CliResult = Result<ExitCode, anyhow::Error>;
