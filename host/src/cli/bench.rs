//! `physrc bench`: speed and accuracy of model plugins read together. Per
//! model and hold time τ, on the paper's random input through the same host
//! loop a trial uses (one core): the real-time factor (simulated s per wall
//! s), the integrator's steps and right-hand-side evaluations per simulated
//! second (when the model reports them as outputs `steps` and `rhs_evals`),
//! and the worst readout node's error against a reference run at 10⁴×
//! tighter `tolerance` on the same input (when the model has that
//! parameter). Then the projected wall time of the paper's 840-trial sweep.
//!
//! What is measured (input, drive, nodes, samples per τ) is a scenario:
//! `scenarios/bench-cc-arm.toml` for the arms, built in, or `--scenario
//! FILE` for any other model. bench sets only the model, τ and the phase
//! lengths, so the host knows nothing of arms here either.

use super::CliResult;
use crate::experiment::{plan, simulate, TrialData};
use crate::plugin::{SearchPath, Start};
use crate::scenario::{Scenario, MAX_STEPS};
use anyhow::bail;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Model plugins to measure (default: the scenario's model, or cc-arm
    /// and cog-arm on the built-in arm scenario).
    models: Vec<String>,
    /// The scenario whose input, drive and nodes are measured (default: the
    /// built-in `scenarios/bench-cc-arm.toml`); bench sets the model, τ and
    /// the phase lengths.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Simulated seconds per measurement.
    #[arg(long, default_value_t = 250.0)]
    seconds: f64,
    /// Cores the sweep projection assumes (default: this machine's).
    #[arg(long)]
    cores: Option<usize>,
    /// Benchmark the information processing capacity analysis instead
    /// (basis functions per second on a paper-sized trial).
    #[arg(long = "capacity")]
    ipc: bool,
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
/// The reference run's tolerance relative to the model's default.
const REFERENCE_FACTOR: f64 = 1e-4;
/// The arms' bench settings, so `physrc bench` works from any folder.
const ARM_SCENARIO: &str = include_str!("../../../scenarios/bench-cc-arm.toml");
const ARM_MODELS: [&str; 2] = ["cc-arm", "cog-arm"];

/// The bench scenario at one measurement: `model` at hold time `tau` for
/// `steps` steps (half training, half evaluation), with the integrator
/// counters among the nodes when the model has them, and `tolerance` when
/// given (the reference run).
fn measurement(
    base: &str,
    model: &str,
    tau: f64,
    steps: usize,
    counters: bool,
    tolerance: Option<f64>,
) -> anyhow::Result<String> {
    use toml_edit::value;
    let mut doc: toml_edit::DocumentMut = base.parse()?;
    doc["model"]["plugin"] = value(model);
    if let Some(t) = tolerance {
        doc["model"]["parameters"]["tolerance"] = value(t);
    }
    doc["timing"]["tau"] = value(tau);
    doc["phases"]["train"] = value((steps / 2) as i64);
    doc["phases"]["eval"] = value((steps - steps / 2) as i64);
    if counters {
        let Some(nodes) = doc["readout"]["nodes"].as_array_mut() else {
            bail!("the bench scenario needs a list `readout.nodes`");
        };
        nodes.push("steps");
        nodes.push("rhs_evals");
    }
    Ok(doc.to_string())
}

/// "the 90 tip nodes" when every selector takes elements of one output
/// (`tip[0..9]`), else "the N readout nodes".
fn nodes_text(selectors: &[String], per_sample: usize, samples: usize) -> String {
    let names: Vec<&str> = selectors
        .iter()
        .map(|s| s.split('[').next().unwrap_or(s))
        .collect();
    let n = per_sample * samples;
    match names.first() {
        Some(first) if names.iter().all(|n| n == first) => format!("the {n} {first} nodes"),
        _ => format!("the {n} readout nodes"),
    }
}

/// Worst over the readout nodes of rms(x − x_ref) / std(x_ref) (the metric
/// of plugins/arm-core/tests/accuracy.rs). `per_sample` columns per sample,
/// the first `nodes` of them readout nodes (the rest integrator counters).
fn worst_node_error(
    x: &TrialData,
    r: &TrialData,
    samples: usize,
    per_sample: usize,
    nodes: usize,
) -> f64 {
    let (a, b) = (&x.nodes, &r.nodes);
    let mut worst: f64 = 0.0;
    for j in 0..samples {
        for node in 0..nodes {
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
    if args.ipc {
        crate::ipc::bench::report(3)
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
    let (base, path) = match &args.scenario {
        Some(path) => (
            crate::files::read_regular_text(path, crate::files::MAX_SCENARIO_BYTES)
                .map_err(|e| anyhow::anyhow!("--scenario {}: {e}", path.display()))?,
            path.clone(),
        ),
        None => (
            ARM_SCENARIO.to_string(),
            PathBuf::from("bench-cc-arm.toml (built in)"),
        ),
    };
    let scenario = Scenario::parse(&path, &base)?;
    let spec = &scenario.base;
    let samples = spec.timing.samples_per_step as usize;
    let models: Vec<String> = match (&args.models[..], &args.scenario) {
        ([], Some(_)) => vec![spec.model.plugin.clone()],
        ([], None) => ARM_MODELS.iter().map(|m| m.to_string()).collect(),
        (given, _) => given.to_vec(),
    };
    let search = SearchPath::standard(args.scenario.as_ref().map(|_| scenario.dir()).as_deref());
    let mut header = true;
    for model in &models {
        let component =
            crate::catalog::resolve(&search, model).map_err(|e| anyhow::anyhow!("{model}: {e}"))?;
        let desc = component.desc();
        let counters = desc.variable("steps").is_some() && desc.variable("rhs_evals").is_some();
        let tolerance = match desc.variable("tolerance").map(|v| &v.start) {
            Some(Start::F64(v)) if v.len() == 1 => Some(v[0]),
            _ => None,
        };
        let plan_at = |tau: f64, steps: usize, tolerance: Option<f64>| -> anyhow::Result<_> {
            let text = measurement(&base, model, tau, steps, counters, tolerance)?;
            let scenario = Scenario::parse(&path, &text)?;
            let point = &scenario.points()?[0];
            Ok(plan(&scenario, point, &search)?)
        };
        let per_sample = plan_at(TAUS[0], 20, None)?.node_names.len();
        let nodes = per_sample - if counters { 2 } else { 0 };
        if header {
            println!(
                "paper random input (A = {}, {samples} samples per τ), one core, {} simulated s per τ; \
                 × real time over wall time, and over this thread's CPU time (what counts on a shared machine), \
                 fastest of {} runs, the slowest run's CPU-time factor beside it; \
                 error: worst of {}, rms(x − x_ref)/std(x_ref), reference at {REFERENCE_FACTOR:e}× the tolerance",
                spec.drive.amplitude,
                args.seconds,
                args.repeat,
                nodes_text(&spec.readout.nodes, nodes, samples)
            );
            header = false;
        }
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
            let run_with = |tolerance: Option<f64>| -> anyhow::Result<(TrialData, f64, f64)> {
                let plan = plan_at(tau, steps, tolerance)?;
                let (started, cpu) = (Instant::now(), thread_cpu_seconds());
                let data =
                    simulate(&plan, 1).map_err(|e| anyhow::anyhow!("{model} at τ = {tau}: {e}"))?;
                Ok((
                    data,
                    started.elapsed().as_secs_f64(),
                    thread_cpu_seconds() - cpu,
                ))
            };
            let (data, mut wall, mut cpu) = run_with(None)?;
            let mut slowest = cpu;
            for _ in 1..args.repeat {
                let (again, w, c) = run_with(None)?;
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
                    let (reference, _, _) = run_with(Some(tol * REFERENCE_FACTOR))?;
                    let worst = worst_node_error(&data, &reference, samples, per_sample, nodes);
                    format!("{worst:.2e}")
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
    use std::path::Path;

    #[test]
    fn the_longest_accepted_run_fits_the_step_limit() {
        let steps = (max_seconds() / TAUS[0]).round() as usize;
        assert_eq!(steps, MAX_STEPS);
        let text = measurement(ARM_SCENARIO, "cog-arm", TAUS[0], steps, true, Some(1e-9)).unwrap();
        let s = Scenario::parse(Path::new("b.toml"), &text).expect("the longest run is valid");
        assert_eq!(s.base.phases.eval, steps - steps / 2);
        assert_eq!(s.base.model.plugin, "cog-arm");
        assert_eq!(s.base.readout.nodes, ["tip[0..9]", "steps", "rhs_evals"]);
        assert_eq!(s.base.model.parameters["tolerance"].as_float(), Some(1e-9));
        let longer = measurement(ARM_SCENARIO, "cc-arm", TAUS[0], steps + 2, false, None).unwrap();
        assert!(Scenario::parse(Path::new("b.toml"), &longer).is_err());
    }

    #[test]
    fn nodes_are_named_by_their_output_when_they_share_one() {
        assert_eq!(nodes_text(&["tip[0..9]".into()], 9, 10), "the 90 tip nodes");
        assert_eq!(
            nodes_text(&["x[0..5]".into(), "y".into()], 6, 2),
            "the 12 readout nodes"
        );
    }
}
