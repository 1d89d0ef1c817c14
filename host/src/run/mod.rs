//! Running a scenario: expand the grid into trials, skip those already in
//! the trial log, take this shard's slice, run the rest on all cores (or in
//! worker subprocesses), append each record as it finishes, and stop
//! cleanly on SIGINT/SIGTERM.

mod dump;
pub mod lock;
pub mod output;

pub use crate::experiment::failed_record;
mod progress;
pub mod series;

use crate::experiment::{plan, run_trial, Plan, TrialRecord, TrialStatus};
use crate::plugin::SearchPath;
use crate::scenario::{Point, Scenario};
use anyhow::Context;
use output::OutputDir;
use std::path::{Path, PathBuf};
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
    /// Kill a trial's worker after this long (implies `isolate`).
    pub trial_timeout: Option<std::time::Duration>,
    pub quiet: bool,
}

/// What a run did.
pub struct RunSummary {
    pub output: PathBuf,
    pub total: usize,
    pub skipped: usize,
    pub ran: usize,
    pub failed: usize,
    /// Trials of this run (or shard) that did not start: interrupted.
    pub not_started: usize,
    pub interrupted: bool,
    /// Records of this run and earlier ones, in trial order.
    pub records: Vec<TrialRecord>,
    /// The output folder stays locked until the summary is dropped, so the
    /// report written after the run cannot interleave with another run.
    pub lock: lock::FolderLock,
}

/// One unit of work.
#[derive(Clone)]
struct Job {
    point: usize,
    trial: u32,
}

/// Exit status of the `physrc trial` worker when it could not set the
/// trial up (scenario or plugins unusable): an environment problem, not a
/// result of the trial, so the parent stops the run instead of recording it.
pub const WORKER_SETUP_FAILED: u8 = 97;
/// Prefix of the worker's record line on stdout (plugins may print too).
pub const WORKER_RECORD: &str = "physrc-record ";
/// Prefix of the worker's series line on stdout.
pub const WORKER_SERIES: &str = "physrc-series ";

/// Exit status of a run stopped by SIGINT or SIGTERM.
pub const INTERRUPTED_EXIT: i32 = 130;

/// The flag set by SIGINT/SIGTERM: workers stop taking jobs and the trials
/// in flight finish. A second signal exits at once (status 130); the trial
/// log stays resumable either way.
fn install_interrupt_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // Order matters: the shutdown is armed by the flag the next line sets.
        let _ = signal_hook::flag::register_conditional_shutdown(
            signal,
            INTERRUPTED_EXIT,
            Arc::clone(&flag),
        );
        let _ = signal_hook::flag::register(signal, Arc::clone(&flag));
    }
    flag
}

/// What one job produced.
enum JobResult {
    /// A record (ok or failed) and, for the first trial of a point, its series.
    Done(Box<TrialRecord>, Option<serde_json::Value>),
    /// Stopped from outside before it finished (a worker killed by SIGINT or
    /// SIGTERM): nothing to record, the trial runs again on resume.
    Interrupted,
    /// The run cannot go on (e.g. a worker could not set its trial up).
    Abort(anyhow::Error),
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
    let previous = output::read_log(&out_path)?;
    let done = output::finished(&previous);
    let attempts = output::attempts(&previous);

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

    let interrupt = install_interrupt_flag();
    // Set when the run must stop for a reason of its own (a write error).
    let stop = AtomicBool::new(false);
    let progress = progress::Progress::new(todo.len(), skipped, options.quiet);
    let next = AtomicUsize::new(0);
    let in_flight = AtomicUsize::new(0);
    let workers_left = AtomicUsize::new(0);
    let shared = Mutex::new((&mut out, Vec::<TrialRecord>::new(), None::<anyhow::Error>));
    let jobs = options.jobs.max(1).min(todo.len().max(1));
    let worker = || {
        loop {
            if interrupt.load(Ordering::SeqCst) || stop.load(Ordering::SeqCst) {
                break;
            }
            let i = next.fetch_add(1, Ordering::SeqCst);
            let Some(job) = todo.get(i) else { break };
            in_flight.fetch_add(1, Ordering::SeqCst);
            let point = &points[job.point];
            let result = if options.isolate || options.trial_timeout.is_some() {
                isolated_trial(scenario, point, job.trial, &out_path, options.trial_timeout)
            } else {
                in_process_trial(scenario, point, &plans[job.point], job.trial, &out_path)
            };
            let mut guard = shared.lock().unwrap_or_else(|e| e.into_inner());
            let (out, records, error) = &mut *guard;
            match result {
                JobResult::Done(mut record, series) => {
                    let key = (point.label(), job.trial);
                    record.attempts = attempts.get(&key).map_or(1, |n| n + 1);
                    if let Err(e) = out.append(&record) {
                        error.get_or_insert(
                            e.context(format!("writing the trial log in {}", out_path.display())),
                        );
                        stop.store(true, Ordering::SeqCst);
                    }
                    if let Some(series) = series {
                        if let Err(e) = out.append_series(&series) {
                            progress.message(&format!(
                                "warning: cannot append to {}: {e:#}",
                                output::SERIES
                            ));
                        }
                    }
                    progress.finished(&record);
                    records.push(*record);
                }
                JobResult::Interrupted => {
                    interrupt.store(true, Ordering::SeqCst);
                }
                JobResult::Abort(e) => {
                    error.get_or_insert(e);
                    stop.store(true, Ordering::SeqCst);
                }
            }
            in_flight.fetch_sub(1, Ordering::SeqCst);
        }
        workers_left.fetch_sub(1, Ordering::SeqCst);
    };
    std::thread::scope(|s| {
        workers_left.store(jobs, Ordering::SeqCst);
        for _ in 0..jobs {
            s.spawn(worker);
        }
        // Tell the user once that a signal was seen and what happens next.
        s.spawn(|| {
            while workers_left.load(Ordering::SeqCst) > 0 {
                if interrupt.load(Ordering::SeqCst) {
                    if in_flight.load(Ordering::SeqCst) > 0 && !options.quiet {
                        progress.message(
                            "stopping: no new trials; waiting for those in flight to finish \
                             (send the signal again to quit at once, the log stays resumable)",
                        );
                    }
                    break;
                }
                std::thread::sleep(std::time::Duration::from_millis(50));
            }
        });
    });
    progress.done();
    let (_, new_records, error) = shared.into_inner().unwrap_or_else(|e| e.into_inner());
    if let Some(e) = error {
        return Err(e);
    }
    let not_started = todo.len() - new_records.len();
    let interrupted = not_started > 0;
    let failed = new_records
        .iter()
        .filter(|r| r.status == TrialStatus::Failed)
        .count();
    let ran = new_records.len();
    let mut records = previous;
    records.extend(new_records);
    let mut records = output::settle(records);
    records.sort_by_key(|a| (a.point_index, a.trial));
    Ok(RunSummary {
        output: out_path,
        total,
        skipped,
        ran,
        failed,
        not_started,
        interrupted,
        records,
        lock: out.into_lock(),
    })
}

/// Whether the dumps of `[dump]` cover this trial.
pub fn wants_dump(point: &Point, trial: u32) -> bool {
    let dump = &point.spec.dump;
    dump.csv && (trial == 0 || dump.which.as_deref() == Some("all"))
}

/// Run one trial in this process; also write its dump and extract its
/// series. A panic of the host's own code becomes a failed record rather
/// than ending the run.
pub fn run_in_process(
    scenario: &Scenario,
    point: &Point,
    plan: &Plan,
    trial: u32,
    out_path: &Path,
) -> (TrialRecord, Option<serde_json::Value>) {
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let outcome = run_trial(scenario, point, plan, trial);
        if wants_dump(point, trial) {
            if let Some(data) = &outcome.data {
                if let Err(e) = dump::write(out_path, &point.label(), trial, plan, data) {
                    eprintln!(
                        "warning: cannot write the dump of trial {trial} at {}: {e}",
                        point.label()
                    );
                }
            }
        }
        let series = if trial == 0 {
            series::extract(plan, &outcome)
        } else {
            None
        };
        (outcome.record, series)
    }));
    caught.unwrap_or_else(|payload| {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic payload".into());
        let error = format!(
            "physrc itself panicked during this trial (a bug, please report it): {message}"
        );
        (failed_record(scenario, point, trial, error), None)
    })
}

fn in_process_trial(
    scenario: &Scenario,
    point: &Point,
    plan: &Plan,
    trial: u32,
    out_path: &Path,
) -> JobResult {
    let (record, series) = run_in_process(scenario, point, plan, trial, out_path);
    JobResult::Done(Box::new(record), series)
}

/// Run one trial in a worker subprocess (`physrc trial ...`), so a plugin
/// that crashes takes only its trial down. The worker reads the scenario
/// text from stdin (so editing the file during a run changes nothing), runs
/// in its own process group (so a Ctrl-C at the terminal reaches only the
/// parent, which lets it finish), writes its own dump, and prints its record
/// and series as prefixed lines.
fn isolated_trial(
    scenario: &Scenario,
    point: &Point,
    trial: u32,
    out_path: &Path,
    timeout: Option<std::time::Duration>,
) -> JobResult {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let spawn = || -> anyhow::Result<(std::process::Output, bool)> {
        let exe = std::env::current_exe().context("cannot locate the physrc binary")?;
        let mut command = Command::new(exe);
        command
            .arg("trial")
            .arg(&scenario.path)
            .arg("--stdin")
            .arg("--point")
            .arg(point.index.to_string())
            .arg("--trial")
            .arg(trial.to_string())
            .arg("--hash")
            .arg(&scenario.hash)
            .arg("--output")
            .arg(out_path)
            // This process has probed the search path while planning.
            .env(crate::plugin::probe::TRUSTED_ENV, "1")
            .stdin(Stdio::piped())
            .stderr(Stdio::piped())
            .stdout(Stdio::piped());
        #[cfg(unix)]
        {
            use std::os::unix::process::CommandExt;
            command.process_group(0);
        }
        let mut child = command.spawn().context("cannot start a worker process")?;
        let mut stdin = child.stdin.take().expect("stdin is piped");
        // The worker reads all of stdin before anything else; a worker that
        // died early closes the pipe, and its exit status tells why.
        let _ = stdin.write_all(scenario.text.as_bytes());
        drop(stdin);
        let Some(limit) = timeout else {
            let output = child
                .wait_with_output()
                .context("cannot wait for a worker process")?;
            return Ok((output, false));
        };
        // Drain the pipes while waiting, so a chatty worker cannot block.
        let drain = |pipe: Option<Box<dyn std::io::Read + Send>>| {
            std::thread::spawn(move || {
                let mut bytes = Vec::new();
                if let Some(mut pipe) = pipe {
                    let _ = pipe.read_to_end(&mut bytes);
                }
                bytes
            })
        };
        let stdout = drain(child.stdout.take().map(|p| Box::new(p) as _));
        let stderr = drain(child.stderr.take().map(|p| Box::new(p) as _));
        let deadline = std::time::Instant::now() + limit;
        let (status, timed_out) = loop {
            if let Some(status) = child.try_wait().context("cannot wait for a worker")? {
                break (status, false);
            }
            if std::time::Instant::now() >= deadline {
                let _ = child.kill();
                break (child.wait().context("cannot wait for a worker")?, true);
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        };
        let output = std::process::Output {
            status,
            stdout: stdout.join().unwrap_or_default(),
            stderr: stderr.join().unwrap_or_default(),
        };
        Ok((output, timed_out))
    };
    let (child, timed_out) = match spawn() {
        Ok(child) => child,
        Err(e) => return JobResult::Abort(e),
    };
    if timed_out {
        let limit = timeout.map_or(0.0, |t| t.as_secs_f64());
        let error = format!(
            "the trial ran longer than the trial timeout of {limit} s; its worker was killed"
        );
        return transient(scenario, point, trial, error);
    }
    let stdout = String::from_utf8_lossy(&child.stdout);
    let stderr = String::from_utf8_lossy(&child.stderr);
    let tail = stderr_tail(&stderr);
    let line = |prefix: &str| stdout.lines().find_map(|l| l.strip_prefix(prefix));
    // A printed record is the trial's result, even if the worker crashed
    // afterwards (e.g. in a plugin's teardown).
    let record = line(WORKER_RECORD).map(serde_json::from_str::<TrialRecord>);
    if let Some(Ok(record)) = record {
        let series = line(WORKER_SERIES).and_then(|s| serde_json::from_str(s).ok());
        return JobResult::Done(Box::new(record), series);
    }
    if child.status.success() {
        let error = match record {
            Some(Err(e)) => format!("the worker's record is malformed: {e}"),
            _ => "the worker exited without printing a record".to_string(),
        };
        return transient(scenario, point, trial, error);
    }
    if child.status.code() == Some(WORKER_SETUP_FAILED as i32) {
        return JobResult::Abort(anyhow::anyhow!(
            "a worker process could not set up trial {trial} at {}: {tail}",
            point.label()
        ));
    }
    if stopped_from_outside(&child.status) {
        return JobResult::Interrupted;
    }
    let mut error = format!("worker process {}", describe_exit(&child.status));
    if !tail.is_empty() {
        error.push_str(": ");
        error.push_str(&tail);
    }
    if killed_from_outside(&child.status) {
        return transient(scenario, point, trial, error);
    }
    JobResult::Done(Box::new(failed_record(scenario, point, trial, error)), None)
}

/// A failure from outside the trial: recorded, and retried by the next run.
fn transient(scenario: &Scenario, point: &Point, trial: u32, error: String) -> JobResult {
    let mut record = failed_record(scenario, point, trial, error);
    record.transient = true;
    JobResult::Done(Box::new(record), None)
}

/// SIGKILL (the out-of-memory killer, an administrator) and SIGXCPU (a
/// CPU-time limit) come from outside: the trial itself may well be fine.
fn killed_from_outside(status: &std::process::ExitStatus) -> bool {
    #[cfg(unix)]
    {
        matches!(
            crate::signals::of(status),
            Some(libc::SIGKILL | libc::SIGXCPU)
        )
    }
    #[cfg(not(unix))]
    {
        let _ = status;
        false
    }
}

/// The last few non-empty lines of a worker's stderr, on one line.
fn stderr_tail(stderr: &str) -> String {
    let lines: Vec<&str> = stderr
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let tail = lines[lines.len().saturating_sub(3)..].join(" | ");
    if tail.chars().count() > 400 {
        let cut: String = tail.chars().take(400).collect();
        format!("{cut}…")
    } else {
        tail
    }
}

/// A worker ended by SIGINT, SIGTERM or SIGHUP was stopped, not crashed
/// (e.g. a batch scheduler's time limit signals every process of the job).
fn stopped_from_outside(status: &std::process::ExitStatus) -> bool {
    #[cfg(unix)]
    {
        matches!(
            crate::signals::of(status),
            Some(libc::SIGHUP | libc::SIGINT | libc::SIGTERM)
        )
    }
    #[cfg(not(unix))]
    {
        let _ = status;
        false
    }
}

pub use crate::signals::describe_exit;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_worker_tail_is_its_last_lines_on_one_line() {
        assert_eq!(stderr_tail("a\n\n b \nc\nd\n"), "b | c | d");
        assert_eq!(stderr_tail(""), "");
        assert!(stderr_tail(&"x".repeat(1000)).chars().count() <= 401);
    }

    #[cfg(unix)]
    #[test]
    fn crashes_are_named_and_stop_signals_are_not_crashes() {
        use std::os::unix::process::ExitStatusExt;
        let signalled = |sig| std::process::ExitStatus::from_raw(sig);
        assert_eq!(
            describe_exit(&signalled(11)),
            "crashed with signal 11 (SIGSEGV)"
        );
        assert_eq!(
            describe_exit(&signalled(6)),
            "crashed with signal 6 (SIGABRT)"
        );
        assert_eq!(
            describe_exit(&std::process::ExitStatus::from_raw(3 << 8)),
            "exited with status 3"
        );
        assert!(stopped_from_outside(&signalled(2)) && stopped_from_outside(&signalled(15)));
        assert!(!stopped_from_outside(&signalled(11)) && !stopped_from_outside(&signalled(9)));
    }

    #[test]
    fn shards_parse_and_refuse_nonsense() {
        assert_eq!("2/4".parse::<Shard>(), Ok(Shard { index: 2, count: 4 }));
        for bad in ["0/4", "5/4", "1/0", "x/2", "3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }
}
