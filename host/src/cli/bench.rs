//! `physrc bench`: speed and accuracy of model plugins read together. Per
//! model and hold time τ, on the paper's random input through the same host
//! loop a trial uses (one core): the real-time factor (simulated s per wall
//! s), the integrator's steps and right-hand-side evaluations per simulated
//! second (when the model reports them as outputs `steps` and `rhs_evals`),
//! and the worst readout node's error against a reference run at 10⁴×
//! tighter `tolerance` on the same input (when the model has that
//! parameter). Then the projected wall time of the paper's 840-trial sweep.

use super::CliResult;
use crate::experiment::{plan, simulate, TrialData};
use crate::plugin::{SearchPath, Start};
use crate::scenario::{Scenario, MAX_STEPS};
use anyhow::bail;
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
    /// Skip the reference runs (no accuracy column; ~20× less time).
    #[arg(long)]
    no_accuracy: bool,
    /// Timed runs per τ: the fastest is reported (the one least slowed by
    /// whatever else shares the machine), the slowest beside it.
    #[arg(long, default_value_t = 3)]
    repeat: usize,
}

/// The paper's hold times and the sweep's trials per τ (6 amplitudes × 20).
const TAUS: [f64; 7] = [0.125, 0.25, 0.5, 1.0, 2.0, 3.0, 4.0];
const TRIALS_PER_TAU: f64 = 120.0;
const STEPS_PER_TRIAL: f64 = 5000.0;
/// Readout samples per τ, as in the paper.
const SAMPLES: usize = 10;
/// The reference run's tolerance relative to the model's default.
const REFERENCE_FACTOR: f64 = 1e-4;

fn scenario_text(model: &str, tau: f64, steps: usize, extra_nodes: &str, params: &str) -> String {
    format!(
        r#"seed = 1
[model]
plugin = "{model}"
parameters = {{ {params} }}
[input]
plugin = "random-input"
[drive]
inputs = ["pressure[0]", "pressure[1]", "pressure[2]"]
amplitude = 6.0
offset = 100e3
unit = 100e3
[timing]
tau = {tau}
samples_per_step = {SAMPLES}
[readout]
nodes = ["tip[0..9]"{extra_nodes}]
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

/// Worst over the tip nodes of rms(x − x_ref) / std(x_ref) (the metric of
/// plugins/arm-core/tests/accuracy.rs). `per_sample` nodes per sample, the
/// first `tips` of them tip coordinates.
fn worst_node_error(x: &TrialData, r: &TrialData, per_sample: usize, tips: usize) -> f64 {
    let (a, b) = (&x.nodes, &r.nodes);
    let mut worst: f64 = 0.0;
    for j in 0..SAMPLES {
        for node in 0..tips {
            let c = j * per_sample + node;
            let mean = b.column(c).mean();
            let num: f64 = a
                .column(c)
                .iter()
                .zip(b.column(c).iter())
                .map(|(x, r)| (x - r).powi(2))
                .sum();
            let den: f64 = b.column(c).iter().map(|r| (r - mean).powi(2)).sum();
            worst = worst.max((num / den).sqrt());
        }
    }
    worst
}

/// CPU time of the calling thread (s): on a shared machine the real-time
/// factor over it is what the model costs, whatever else runs (wall time
/// also counts the time the thread waited for a core).
#[cfg(unix)]
fn thread_cpu_seconds() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid clock id and a pointer to a live timespec.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    if rc == 0 {
        t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64
    } else {
        f64::NAN
    }
}

#[cfg(not(unix))]
fn thread_cpu_seconds() -> f64 {
    f64::NAN
}

/// The largest `--seconds` whose shortest-τ run fits a scenario's step limit.
fn max_seconds() -> f64 {
    MAX_STEPS as f64 * TAUS[0]
}

pub fn run(args: Args) -> CliResult {
    if args.capacity {
        crate::capacity::bench::report(3)
            .iter()
            .for_each(|l| println!("{l}"));
        return Ok(ExitCode::SUCCESS);
    }
    if !(args.seconds.is_finite() && args.seconds > 0.0 && args.seconds <= max_seconds()) {
        bail!(
            "--seconds: simulated seconds per measurement must be a number in (0, {}], got {:?}",
            max_seconds(),
            args.seconds
        );
    }
    let cores = args
        .cores
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if cores == 0 {
        bail!("--cores: must be at least 1, got 0");
    }
    if args.repeat == 0 {
        bail!("--repeat: must be at least 1, got 0");
    }
    let search = SearchPath::standard(None);
    println!(
        "paper random input (A = 6, {SAMPLES} samples per τ), one core, {} simulated s per τ; \
         × real time over wall time, and over this thread's CPU time (what counts on a shared machine), \
         fastest of {} runs, the slowest run's CPU-time factor beside it; \
         error: worst of the 90 tip nodes, rms(x − x_ref)/std(x_ref), reference at {REFERENCE_FACTOR:e}× the tolerance",
        args.seconds, args.repeat
    );
    for model in &args.models {
        let component =
            crate::catalog::resolve(&search, model).map_err(|e| anyhow::anyhow!("{model}: {e}"))?;
        let desc = component.desc();
        let counters = desc.variable("steps").is_some() && desc.variable("rhs_evals").is_some();
        let tolerance = match desc.variable("tolerance").map(|v| &v.start) {
            Some(Start::F64(v)) if v.len() == 1 => Some(v[0]),
            _ => None,
        };
        let extra = if counters {
            r#", "steps", "rhs_evals""#
        } else {
            ""
        };
        let per_sample = 9 + if counters { 2 } else { 0 };
        println!(
            "{model:<10} {:>6} {:>12} {:>11} {:>9} {:>9} {:>12} {:>12}",
            "τ (s)",
            "× real time",
            "(CPU time)",
            "(slowest)",
            "steps/s",
            "rhs evals/s",
            "worst error"
        );
        let mut projected = 0.0;
        for tau in TAUS {
            let steps = ((args.seconds / tau).round() as usize).max(20);
            let simulated = steps as f64 * tau;
            let run_with = |params: &str| -> anyhow::Result<(TrialData, f64, f64)> {
                let text = scenario_text(model, tau, steps, extra, params);
                let scenario = Scenario::parse(Path::new("<bench>"), &text)?;
                let point = &scenario.points()?[0];
                let plan = plan(&scenario, point, &search)?;
                let (started, cpu) = (Instant::now(), thread_cpu_seconds());
                let data =
                    simulate(&plan, 1).map_err(|e| anyhow::anyhow!("{model} at τ = {tau}: {e}"))?;
                Ok((
                    data,
                    started.elapsed().as_secs_f64(),
                    thread_cpu_seconds() - cpu,
                ))
            };
            let (data, mut wall, mut cpu) = run_with("")?;
            let mut slowest = cpu;
            for _ in 1..args.repeat {
                let (again, w, c) = run_with("")?;
                if again.nodes != data.nodes {
                    bail!("{model} at τ = {tau}: a repeated run gave other results (not deterministic)");
                }
                (wall, cpu, slowest) = (wall.min(w), cpu.min(c), slowest.max(c));
            }
            let rtf = simulated / wall;
            let rtf_cpu = simulated / cpu;
            let rtf_slowest = simulated / slowest;
            // Projected from the fastest run's CPU time (wall time where the
            // platform has no thread clock).
            let rate = if rtf_cpu.is_finite() { rtf_cpu } else { rtf };
            projected += TRIALS_PER_TAU * STEPS_PER_TRIAL * tau / rate;
            let last = data.nodes.ncols() - 1;
            let rows = data.nodes.nrows() - 1;
            let (steps_s, evals_s) = if counters {
                (
                    format!("{:.0}", data.nodes[(rows, last - 1)] / simulated),
                    format!("{:.0}", data.nodes[(rows, last)] / simulated),
                )
            } else {
                ("n/a".into(), "n/a".into())
            };
            let error = match tolerance {
                Some(tol) if !args.no_accuracy => {
                    let (reference, _, _) =
                        run_with(&format!("tolerance = {:e}", tol * REFERENCE_FACTOR))?;
                    format!("{:.2e}", worst_node_error(&data, &reference, per_sample, 9))
                }
                _ => "n/a".into(),
            };
            println!(
                "{:<10} {tau:>6} {rtf:>12.0} {rtf_cpu:>11.0} {rtf_slowest:>9.0} {steps_s:>9} {evals_s:>12} {error:>12}",
                ""
            );
        }
        println!(
            "{:<10} paper sweep (840 trials, 6.5e6 simulated s; simulation only, from CPU time): {:.1} min on 1 core, {:.1} min on {cores} cores",
            "",
            projected / 60.0,
            projected / 60.0 / cores as f64
        );
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_longest_accepted_run_fits_the_step_limit() {
        let steps = (max_seconds() / TAUS[0]).round() as usize;
        assert_eq!(steps, MAX_STEPS);
        let text = scenario_text("m", TAUS[0], steps, "", "");
        assert!(text.contains(&format!("eval = {}", steps - steps / 2)));
    }
}
