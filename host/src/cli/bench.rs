//! `physrc bench`: real-time factor (simulated s per wall s, one core) of
//! model plugins on the paper's random input, through the same host loop a
//! trial uses, and the projected wall time of the paper's 840-trial sweep.

use super::CliResult;
use crate::experiment::{plan, simulate};
use crate::plugin::SearchPath;
use crate::scenario::Scenario;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Model plugins to measure.
    #[arg(default_values_t = ["cc-arm".to_string(), "cog-arm".to_string()])]
    models: Vec<String>,
    /// Simulated seconds per measurement.
    #[arg(long, default_value_t = 250.0)]
    seconds: f64,
    /// Cores the sweep projection assumes (default: this machine's).
    #[arg(long)]
    cores: Option<usize>,
    /// Benchmark the information processing capacity analysis instead
    /// (basis functions per second on a paper-sized trial).
    #[arg(long)]
    capacity: bool,
}

/// The paper's hold times and the sweep's trials per τ (6 amplitudes × 20).
const TAUS: [f64; 7] = [0.125, 0.25, 0.5, 1.0, 2.0, 3.0, 4.0];
const TRIALS_PER_TAU: f64 = 120.0;
const STEPS_PER_TRIAL: f64 = 5000.0;

fn scenario_text(model: &str, tau: f64, steps: usize) -> String {
    format!(
        r#"seed = 1
[model]
plugin = "{model}"
[input]
plugin = "random-input"
[drive]
inputs = ["pressure[0]", "pressure[1]", "pressure[2]"]
amplitude = 6.0
offset = 100e3
unit = 100e3
[timing]
tau = {tau}
samples_per_step = 10
[readout]
nodes = ["tip[0..9]"]
[phases]
washout = 0
train = {train}
eval = {eval}
[[task]]
plugin = "narma"
"#,
        train = steps / 2,
        eval = steps - steps / 2
    )
}

pub fn run(args: Args) -> CliResult {
    if args.capacity {
        crate::capacity::bench::report(3)
            .iter()
            .for_each(|l| println!("{l}"));
        return Ok(ExitCode::SUCCESS);
    }
    let cores = args
        .cores
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let search = SearchPath::standard(None);
    println!(
        "real-time factor on the paper's random input (A = 6), one core; {} simulated s each",
        args.seconds
    );
    for model in &args.models {
        let mut projected = 0.0;
        let mut line = format!("{model:<10}");
        for tau in TAUS {
            let steps = ((args.seconds / tau).round() as usize).max(20);
            let text = scenario_text(model, tau, steps);
            let scenario = Scenario::parse(Path::new("<bench>"), &text)?;
            let point = &scenario.points()?[0];
            let plan = plan(&scenario, point, &search)?;
            let started = Instant::now();
            simulate(&plan, 1).map_err(|e| anyhow::anyhow!("{model} at τ = {tau}: {e}"))?;
            let wall = started.elapsed().as_secs_f64();
            let rtf = steps as f64 * tau / wall;
            line.push_str(&format!("  τ={tau}: {rtf:>6.0}×"));
            projected += TRIALS_PER_TAU * STEPS_PER_TRIAL * tau / rtf;
        }
        println!("{line}");
        println!(
            "{:<10}  paper sweep (840 trials, 6.5e6 simulated s): {:.1} min on 1 core, {:.1} min on {cores} cores",
            "",
            projected / 60.0,
            projected / 60.0 / cores as f64
        );
    }
    Ok(ExitCode::SUCCESS)
}
