//! `physrc run`: run a scenario (one point or a sweep), then print its
//! scores and write the summary, figures and report.

use super::CliResult;
use crate::experiment::{TrialRecord, TrialStatus};
use crate::report::aggregate::{PointAgg, Table};
use crate::run::{run, RunOptions, Shard};
use crate::scenario::Scenario;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (TOML).
    scenario: PathBuf,
    /// Output folder (default: the scenario's `output`, or runs/<name>).
    #[arg(long)]
    output: Option<PathBuf>,
    /// Trials run at once (default: all cores).
    #[arg(long, short = 'j')]
    jobs: Option<usize>,
    /// Run only slice K of N of the trials (for batch schedulers); join with `physrc merge`.
    #[arg(long, value_name = "K/N")]
    shard: Option<Shard>,
    /// Use an output folder that holds another scenario's results: they are
    /// moved to a `previous-<hash>` folder inside it first, nothing is deleted.
    #[arg(long)]
    force: bool,
    /// Run each trial in a worker subprocess, so a crashing plugin loses only
    /// its trial (also `[run] isolate = true`); costs a process start per trial.
    #[arg(long)]
    isolate: bool,
    /// Kill a trial that runs longer than this many seconds and record it as
    /// failed (also `[run] trial_timeout`); implies --isolate.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    trial_timeout: Option<f64>,
    /// No progress output.
    #[arg(long, short = 'q')]
    quiet: bool,
}

pub fn run_cmd(args: Args) -> CliResult {
    if args.jobs == Some(0) {
        anyhow::bail!("--jobs must be at least 1, got 0");
    }
    let scenario = Scenario::load(&args.scenario)?;
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let options = RunOptions {
        output: args.output,
        jobs,
        shard: args.shard,
        force: args.force,
        isolate: args.isolate || scenario.base.run.isolate.unwrap_or(false),
        trial_timeout: match (args.trial_timeout, scenario.base.run.trial_timeout) {
            (Some(s), _) => Some(super::args::seconds("--trial-timeout", s)?),
            (None, Some(s)) => Some(super::args::seconds(
                &format!("{}: [run] trial_timeout", args.scenario.display()),
                s,
            )?),
            (None, None) => None,
        },
        quiet: args.quiet,
    };
    let summary = run(&scenario, &options)?;
    conclude(summary, args.quiet, args.shard.is_some())
}

/// After a run (of a simulation or of recordings): the console tables, the
/// report and the exit status.
pub(super) fn conclude(summary: crate::run::RunSummary, quiet: bool, sharded: bool) -> CliResult {
    print_point_tables(&summary.records);
    let complete = summary.records.len() == summary.total;
    if !sharded && complete {
        crate::report::write_all(&summary.output, !quiet)?;
    }
    println!(
        "{} trial(s) run, {} skipped (already done), {} failed this run; results in {}",
        summary.ran,
        summary.skipped,
        summary.failed,
        summary.output.display()
    );
    if summary.interrupted {
        crate::say!(
            "interrupted: {} trial(s) of this run are saved in {}; {} did not run. \
             Resume with the same command:\n  {}",
            summary.ran,
            summary.output.join(crate::run::output::TRIALS).display(),
            summary.not_started,
            resume_command()
        );
        return Ok(ExitCode::from(crate::run::INTERRUPTED_EXIT as u8));
    }
    let failed_total = summary
        .records
        .iter()
        .filter(|r| r.status == TrialStatus::Failed)
        .count();
    if failed_total > 0 {
        crate::say!("{failed_total} trial(s) failed:");
        for line in failure_reasons(&summary.records, MAX_REASONS) {
            crate::say!("  {line}");
        }
        crate::say!("(every reason is in the 'error' field of its record in trials.jsonl)");
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

/// How many distinct failure reasons the terminal gets.
const MAX_REASONS: usize = 5;

/// The failed records' reasons, most frequent first (ties in trial order),
/// each with how many trials gave it and the first of them; at most `max`
/// lines, then one saying how many more there are.
fn failure_reasons(records: &[TrialRecord], max: usize) -> Vec<String> {
    let mut reasons: Vec<(&str, usize, &TrialRecord)> = Vec::new();
    for r in records.iter().filter(|r| r.status == TrialStatus::Failed) {
        let text = r.error.as_deref().unwrap_or("no reason recorded");
        match reasons.iter_mut().find(|(t, _, _)| *t == text) {
            Some((_, n, _)) => *n += 1,
            None => reasons.push((text, 1, r)),
        }
    }
    reasons.sort_by_key(|(_, n, _)| std::cmp::Reverse(*n));
    let mut lines: Vec<String> = reasons
        .iter()
        .take(max)
        .map(|(text, n, first)| {
            let more = if *n > 1 {
                format!(" and {} more", n - 1)
            } else {
                String::new()
            };
            format!(
                "{n}× {text} (trial {} at {}{more})",
                first.trial, first.point_label
            )
        })
        .collect();
    if reasons.len() > max {
        lines.push(format!("… and {} other reason(s)", reasons.len() - max));
    }
    lines
}

/// This process's command line, quoted for a POSIX shell.
fn resume_command() -> String {
    std::env::args()
        .map(|a| {
            let plain = !a.is_empty()
                && a.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c));
            if plain {
                a
            } else {
                format!("'{}'", a.replace('\'', "'\\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Points beyond which the console shows no tables (the report has them).
const CONSOLE_POINTS: usize = 4;

/// One table per grid point, each labelled by its own point (never an
/// average across points); none for a larger grid. The means are the
/// report's (`report::aggregate::Table`), so the console and `report.md`
/// cannot disagree.
pub fn print_point_tables(records: &[TrialRecord]) {
    let table = Table::from_records(records);
    if table.points.len() > CONSOLE_POINTS {
        println!(
            "{} grid points: see the report for the scores of each",
            table.points.len()
        );
        return;
    }
    for p in &table.points {
        let ok: Vec<&TrialRecord> = records
            .iter()
            .filter(|r| r.point_index == p.index && r.status == TrialStatus::Ok)
            .collect();
        print_point_table(&table, p, &ok);
    }
}

/// The scores of the trials of one point, averaged, each beside its
/// baselines; `ok` are the point's successful records, for its labels.
fn print_point_table(table: &Table, p: &PointAgg, ok: &[&TrialRecord]) {
    let Some(first) = ok.first() else {
        println!("no successful trials to report");
        return;
    };
    // A recorded trial has no input layer, so no amplitude to show.
    let drive = if first.weights.is_empty() {
        "recorded".to_string()
    } else {
        format!("A = {}", first.amplitude)
    };
    println!(
        "\n{} — {drive}, τ = {} s, {} trial(s){}",
        first.scenario,
        first.tau,
        p.ok,
        if first.point_label != "base" {
            format!(" at {}", first.point_label)
        } else {
            String::new()
        }
    );
    if !p.targets.is_empty() {
        println!(
            "\n{:<10} {:>12} {:>12} {:>12} {:>10} {:>10} {:>10} {:>9}",
            "target",
            "NMSE_paper",
            "(mean-only)",
            "(input-only)",
            "NMSE_var",
            "(mean)",
            "(input)",
            "λ"
        );
        for t in &p.targets {
            println!(
                "{:<10} {:>12.3e} {:>12.3e} {:>12.3e} {:>10.4} {:>10.4} {:>10.4} {:>9.1e}",
                t.name,
                t.readout.nmse_paper.mean,
                t.mean_only.nmse_paper.mean,
                t.input_only.nmse_paper.mean,
                t.readout.nmse_var.mean,
                t.mean_only.nmse_var.mean,
                t.input_only.nmse_var.mean,
                t.lambda.mean,
            );
        }
    }
    for ((task, _, delays), c) in table.capacities.iter().zip(&p.capacities) {
        println!("\n{task} capacities (Σ over {delays} delays of MF)");
        println!("{:<6} {:>10} {:>12}", "degree", "C_n", "(input-only)");
        for (n, (cap, input)) in c.capacity.iter().zip(&c.input_only).enumerate() {
            println!(
                "{:<6} {:>10.4} {:>12.4}",
                format!("C_{}", n + 1),
                cap.mean,
                input.mean
            );
        }
        let total: f64 = c.capacity.iter().map(|s| s.mean).sum();
        println!("{:<6} {:>10.4}", "total", total);
    }
    for line in p.ipc.iter().flat_map(super::ipc_lines::lines) {
        println!("{line}");
    }
    println!();
}
