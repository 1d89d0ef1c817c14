//! `physrc compare REFERENCE RUN`: how far a run's means lie from a
//! reference run's, in standard errors of the reference mean (see
//! `report::compare`). Exit status: 0, or 1 with `--max-z` when a deviation
//! exceeds it; 2 on an error.

use super::CliResult;
use crate::report::compare::{self, Comparison};
use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// The reference: a run's output folder or its summary.csv (e.g. a run
    /// at a tighter integrator tolerance).
    reference: PathBuf,
    /// The run compared with it (folder or summary.csv). Only the points,
    /// targets and metrics both hold are compared.
    run: PathBuf,
    /// Compare only this metric (repeatable; e.g. `C_n`, `nmse_paper`).
    /// Default: every metric of the body's readout, without the mean-only
    /// and input-only baselines.
    #[arg(long = "metric", value_name = "METRIC")]
    metrics: Vec<String>,
    /// How many of the largest deviations to list.
    #[arg(long, default_value_t = 10)]
    top: usize,
    /// Exit with status 1 if any deviation exceeds this many standard errors.
    #[arg(long, value_name = "Z")]
    max_z: Option<f64>,
    /// Compare only the trials both runs hold (same point and trial number,
    /// which must have the same seed), read from their trial logs: for a
    /// run still in progress, a check on a few trials, or one with failed
    /// trials. The standard error stays that of the reference's mean over
    /// all its trials.
    #[arg(long)]
    paired: bool,
    /// Draw the largest deviation of each (A, τ) cell as a heat map (SVG).
    #[arg(long, value_name = "FILE.svg")]
    figure: Option<PathBuf>,
}

fn short(v: f64) -> String {
    if v != 0.0 && (v.abs() < 1e-2 || v.abs() >= 1e4) {
        format!("{v:.4e}")
    } else {
        format!("{v:.5}")
    }
}

pub fn run(args: Args) -> CliResult {
    if let Some(z) = args.max_z {
        if !(z.is_finite() && z >= 0.0) {
            anyhow::bail!("--max-z: must be a number ≥ 0, got {z}");
        }
    }
    let (reference, run) = if args.paired {
        let (reference, run, p) = compare::paired(&args.reference, &args.run)?;
        println!(
            "paired: {} trial(s) in both runs; {} only in the reference, {} only in the run (left out)",
            p.common, p.reference_only, p.run_only
        );
        (reference, run)
    } else {
        (compare::read(&args.reference)?, compare::read(&args.run)?)
    };
    let c = Comparison::new(&reference, &run, &args.metrics);
    if c.values.is_empty() {
        anyhow::bail!(
            "{} and {}: no point, target and metric in common{}",
            compare::summary_path(&args.reference).display(),
            compare::summary_path(&args.run).display(),
            if args.metrics.is_empty() {
                String::new()
            } else {
                format!(" for --metric {}", args.metrics.join(", "))
            }
        );
    }
    let points: std::collections::BTreeSet<&str> =
        c.values.iter().map(|d| d.key.0.as_str()).collect();
    println!(
        "{} value(s) at {} point(s) compared ({} only in the reference, {} only in the run); {} identical to the last bit",
        c.values.len(),
        points.len(),
        c.reference_only,
        c.run_only,
        c.identical()
    );
    let with_se = c.values.iter().filter(|d| d.z.is_some()).count();
    match (c.rms(), c.max_abs()) {
        (Some(rms), Some(max)) => println!(
            "deviation in standard errors of the reference mean, over the {with_se} with a spread: rms {rms:.2}, max {max:.2}"
        ),
        _ => println!("no value has a spread in the reference (one trial per point?): no deviation in standard errors"),
    }
    let by_run = c.by_run();
    if by_run > 0 {
        println!(
            "{by_run} of them moved where every reference trial gave the same value: their z is in the run's standard error (∞ without a spread on either side)"
        );
    }
    let bare = c.differ_without_spread();
    if bare > 0 {
        println!("{bare} value(s) differ where the reference cannot judge them (one trial): no z");
    }
    let worst = c.worst(args.top);
    if !worst.is_empty() {
        println!(
            "\n{:>8}  {:<12} {:<16} {:>13} {:>13} {:>10}  point",
            "z", "target", "metric", "reference", "run", "change"
        );
        for d in worst {
            let change = if d.reference.mean != 0.0 {
                format!(
                    "{:+.2} %",
                    100.0 * (d.run.mean - d.reference.mean) / d.reference.mean.abs()
                )
            } else {
                "—".into()
            };
            println!(
                "{:>+8.2}  {:<12} {:<16} {:>13} {:>13} {:>10}  {}{}",
                d.z.unwrap_or(f64::NAN),
                d.key.2,
                d.key.3,
                short(d.reference.mean),
                short(d.run.mean),
                change,
                d.key.0,
                if d.by_run { "  (run's SE)" } else { "" }
            );
        }
    }
    if let Some(file) = &args.figure {
        let title = format!(
            "{} against {}{}",
            args.run.display(),
            args.reference.display(),
            if args.paired { " (paired trials)" } else { "" }
        );
        let Some(svg) = crate::report::figures::comparison::svg(&c, &title, args.max_z)? else {
            anyhow::bail!(
                "--figure {}: no compared value has an amplitude and a hold time with a deviation, so there is no (A, τ) map to draw",
                file.display()
            );
        };
        std::fs::write(file, svg)
            .with_context(|| format!("--figure: cannot write {}", file.display()))?;
        println!("figure: {}", file.display());
    }
    if let (Some(limit), Some(max)) = (args.max_z, c.max_abs()) {
        if max > limit {
            println!("\nthe largest deviation, {max:.2} standard errors, exceeds --max-z {limit}");
            return Ok(ExitCode::from(1));
        }
    }
    Ok(ExitCode::SUCCESS)
}
