//! `physrc check`: hold a plugin to the ABI contract, one line per check.

use super::CliResult;
use crate::check::{self, Options, Verdict};
use anyhow::Context;
use std::io::Write;
use std::process::ExitCode;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Plugin id (e.g. `delay-line`), path to a plugin library, or an FMU
    /// (`*.fmu`); every component of a library is checked.
    #[arg(required_unless_present = "list")]
    plugin: Option<String>,
    /// Wall-clock limit of one check (s); a check that takes longer fails.
    #[arg(
        long,
        value_name = "SECS",
        default_value_t = 20.0,
        allow_negative_numbers = true
    )]
    timeout: f64,
    /// Checks run at once (default: the number of CPUs).
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
    /// List the checks and what each holds a plugin to, then exit.
    #[arg(long)]
    list: bool,
    /// Run one check in this process (the worker the checker spawns).
    #[arg(long, hide = true, value_name = "CHECK")]
    run_one: Option<String>,
    /// The component the --run-one check is for.
    #[arg(long, hide = true, value_name = "ID")]
    component: Option<String>,
}

pub fn run(args: Args) -> CliResult {
    if args.list {
        println!("{:<24} {}", check::LOAD, check::LOAD_ABOUT);
        for c in check::CHECKS {
            println!("{:<24} {}", c.name, c.about);
        }
        return Ok(ExitCode::SUCCESS);
    }
    let plugin = args.plugin.expect("clap requires it without --list");
    if let Some(name) = &args.run_one {
        return Ok(check::run_child(name, args.component.as_deref(), &plugin));
    }
    let timeout = super::args::seconds("--timeout", args.timeout)?;
    if args.jobs == Some(0) {
        anyhow::bail!("--jobs must be at least 1, got 0");
    }
    let options = Options {
        exe: std::env::current_exe().context("cannot find the physrc executable to re-run")?,
        timeout,
        jobs: args
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
    };
    let started = Instant::now();
    // Written, not println!: a closed pipe (`| head`) must not panic the checker.
    let mut stdout = std::io::stdout();
    let outcomes = check::check_plugin(&plugin, &options, |outcome| {
        let _ = writeln!(stdout, "{outcome}");
    });
    let count = |f: fn(&Verdict) -> bool| outcomes.iter().filter(|o| f(&o.verdict)).count();
    let passed = count(|v| matches!(v, Verdict::Pass(_)));
    let failed = count(|v| matches!(v, Verdict::Fail(_)));
    let skipped = count(|v| matches!(v, Verdict::Skip(_)));
    let not_applicable = count(|v| matches!(v, Verdict::NotApplicable(_)));
    let mut skipped = if skipped > 0 {
        format!(", {skipped} skipped")
    } else {
        String::new()
    };
    if not_applicable > 0 {
        skipped.push_str(&format!(", {not_applicable} not applicable"));
    }
    let _ = writeln!(
        stdout,
        "summary: {plugin}: {passed} passed, {failed} failed{skipped} ({:.1} s)",
        started.elapsed().as_secs_f64()
    );
    Ok(if failed > 0 {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    })
}
