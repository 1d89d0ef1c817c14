//! Running a scenario: expand the grid into trials, skip those already in
//! the trial log, take this shard's slice, run the rest on all cores (or in
//! worker subprocesses), append each record as it finishes, and stop
//! cleanly on SIGINT/SIGTERM.

mod dump;
pub mod output;
mod progress;
pub mod series;

use crate::experiment::{plan, run_trial, Plan, TrialRecord, TrialStatus};
use crate::plugin::SearchPath;
use crate::scenario::{Point, Scenario};
use anyhow::{bail, Context};
use output::OutputDir;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// A slice `index` of `count` (1-based index, as `--shard 2/4`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("'{s}': expected K/N, e.g. 1/4"))?;
        let parse = |x: &str| {
            x.trim()
                .parse::<usize>()
                .map_err(|_| format!("'{s}': '{x}' is not a whole number"))
        };
        let (index, count) = (parse(k)?, parse(n)?);
        if count == 0 || index == 0 || index > count {
            return Err(format!("'{s}': need 1 <= K <= N"));
        }
        Ok(Shard { index, count })
    }
}

#[derive(Debug, Clone)]
pub struct RunOptions {
    pub output: Option<PathBuf>,
    pub jobs: usize,
    pub shard: Option<Shard>,
    pub force: bool,
    pub isolate: bool,
    pub quiet: bool,
}

/// What a run did.
pub struct RunSummary {
    pub output: PathBuf,
    pub total: usize,
    pub skipped: usize,
    pub ran: usize,
    pub failed: usize,
    pub interrupted: bool,
    /// Records of this run and earlier ones, in trial order.
    pub records: Vec<TrialRecord>,
}

/// One unit of work.
#[derive(Clone)]
struct Job {
    point: usize,
    trial: u32,
}

/// Set by the signal handler; workers stop taking jobs.
fn install_stop_flag() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        let _ = signal_hook::flag::register(signal, Arc::clone(&stop));
    }
    stop
}

pub fn run(scenario: &Scenario, options: &RunOptions) -> anyhow::Result<RunSummary> {
    let points = scenario.points()?;
    let search = SearchPath::standard(Some(&scenario.dir()));
    let plans: Vec<Plan> = points
        .iter()
        .map(|p| plan(scenario, p, &search))
        .collect::<Result<_, _>>()?;

    let out_path = options
        .output
        .clone()
        .unwrap_or_else(|| scenario.output_dir());
    let mut out = OutputDir::open(&out_path, scenario, options.force)?;
    let previous = output::read_records(&out_path.join(output::TRIALS))?;
    let done = output::finished(&previous);

    let trials = scenario.base.sweep.trials;
    let all: Vec<Job> = (0..points.len())
        .flat_map(|p| (0..trials).map(move |t| Job { point: p, trial: t }))
        .collect();
    let total = all.len();
    let mine: Vec<Job> = all
        .into_iter()
        .enumerate()
        .filter(|(i, _)| options.shard.is_none_or(|s| i % s.count == s.index - 1))
        .map(|(_, j)| j)
        .collect();
    let in_shard = mine.len();
    let todo: Vec<Job> = mine
        .into_iter()
        .filter(|j| !done.contains(&(points[j.point].label(), j.trial)))
        .collect();
    let skipped = in_shard - todo.len();

    let stop = install_stop_flag();
    let progress = progress::Progress::new(todo.len(), skipped, options.quiet);
    let next = AtomicUsize::new(0);
    let shared = Mutex::new((&mut out, Vec::<TrialRecord>::new(), None::<anyhow::Error>));
    let jobs = options.jobs.max(1).min(todo.len().max(1));
    let worker = || loop {
        if stop.load(Ordering::SeqCst) {
            break;
        }
        let i = next.fetch_add(1, Ordering::SeqCst);
        let Some(job) = todo.get(i) else { break };
        let point = &points[job.point];
        let (record, series) = if options.isolate {
            (isolated_trial(scenario, point, job.trial), None)
        } else {
            let outcome = run_trial(scenario, point, &plans[job.point], job.trial);
            let dump = &point.spec.dump;
            if dump.csv && (job.trial == 0 || dump.which.as_deref() == Some("all")) {
                if let Some(data) = &outcome.data {
                    if let Err(e) = dump::write(
                        &out_path,
                        &point.label(),
                        job.trial,
                        &plans[job.point],
                        data,
                    ) {
                        eprintln!(
                            "warning: cannot write the dump of trial {} at {}: {e}",
                            job.trial,
                            point.label()
                        );
                    }
                }
            }
            let series = if job.trial == 0 {
                series::extract(&plans[job.point], &outcome)
            } else {
                None
            };
            (outcome.record, series)
        };
        let mut guard = shared
            .lock()
            .expect("no worker panics while holding the lock");
        let (out, records, error) = &mut *guard;
        if let Err(e) = out.append(&record) {
            error.get_or_insert(e);
            stop.store(true, Ordering::SeqCst);
        }
        if let Some(series) = series {
            let _ = out.append_series(&series);
        }
        progress.finished(&record);
        records.push(record);
    };
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(worker);
        }
    });
    progress.done();
    let (_, new_records, error) = shared.into_inner().expect("workers joined");
    if let Some(e) = error {
        return Err(e.context(format!("writing the trial log in {}", out_path.display())));
    }
    let interrupted = stop.load(Ordering::SeqCst) && new_records.len() < todo.len();
    let failed = new_records
        .iter()
        .filter(|r| r.status == TrialStatus::Failed)
        .count();
    let ran = new_records.len();
    let mut records = previous;
    records.extend(new_records);
    records.sort_by(|a, b| (a.point_index, a.trial).cmp(&(b.point_index, b.trial)));
    Ok(RunSummary {
        output: out_path,
        total,
        skipped,
        ran,
        failed,
        interrupted,
        records,
    })
}

/// Run one trial in a worker subprocess (`physrc trial ...`), so a plugin
/// that crashes takes only its trial down.
fn isolated_trial(scenario: &Scenario, point: &Point, trial: u32) -> TrialRecord {
    let result = (|| -> anyhow::Result<TrialRecord> {
        let exe = std::env::current_exe().context("cannot locate the physrc binary")?;
        let child = std::process::Command::new(exe)
            .arg("trial")
            .arg(&scenario.path)
            .arg("--point")
            .arg(point.index.to_string())
            .arg("--trial")
            .arg(trial.to_string())
            .stdin(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .output()
            .context("cannot start a worker process")?;
        if child.status.success() {
            let text = String::from_utf8_lossy(&child.stdout);
            let line = text.lines().last().unwrap_or_default();
            return serde_json::from_str(line).context("the worker's record is malformed");
        }
        let stderr = String::from_utf8_lossy(&child.stderr);
        let tail: Vec<&str> = stderr.lines().rev().take(3).collect();
        bail!(
            "worker process {}: {}",
            describe_exit(&child.status),
            tail.into_iter().rev().collect::<Vec<_>>().join(" | ")
        )
    })();
    result.unwrap_or_else(|e| failed_record(scenario, point, trial, format!("{e:#}")))
}

/// A record for a trial that produced none of its own.
pub fn failed_record(scenario: &Scenario, point: &Point, trial: u32, error: String) -> TrialRecord {
    TrialRecord {
        scenario: scenario.name(),
        scenario_hash: scenario.hash.clone(),
        point_index: point.index,
        point: point.values.iter().cloned().collect(),
        point_label: point.label(),
        trial,
        seed: scenario.trial_seed(point, trial),
        status: TrialStatus::Failed,
        error: Some(error),
        amplitude: point.spec.drive.amplitude,
        tau: point.spec.timing.tau,
        input_seed: None,
        weights: Vec::new(),
        targets: Vec::new(),
        capacities: Vec::new(),
        timings: Default::default(),
        physrc_version: env!("CARGO_PKG_VERSION").to_string(),
    }
}

/// "crashed with signal 11 (SIGSEGV)" or "exited with status 3".
pub fn describe_exit(status: &std::process::ExitStatus) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(sig) = status.signal() {
            let name = match sig {
                6 => " (SIGABRT)",
                9 => " (SIGKILL)",
                11 => " (SIGSEGV)",
                7 => " (SIGBUS)",
                8 => " (SIGFPE)",
                4 => " (SIGILL)",
                _ => "",
            };
            return format!("crashed with signal {sig}{name}");
        }
    }
    match status.code() {
        Some(c) => format!("exited with status {c}"),
        None => "ended abnormally".into(),
    }
}
