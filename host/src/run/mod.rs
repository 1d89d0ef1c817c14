//! Running a scenario: expand the grid into trials, skip those already in
//! the trial log, take this shard's slice, run the rest on all cores (or in
//! worker subprocesses), append each record as it finishes, and stop
//! cleanly on SIGINT/SIGTERM.

pub mod dump;
mod interrupt;
pub mod lock;
pub mod output;
pub mod recorded;
pub mod saved;

pub use crate::experiment::failed_record;
mod progress;
pub mod series;
pub mod worker;

use interrupt::install_interrupt_flag;
pub use interrupt::INTERRUPTED_EXIT;
use worker::isolated_trial;
pub use worker::{WORKER_RECORD, WORKER_SERIES, WORKER_SETUP_FAILED};

use crate::experiment::{plan, run_shared_trial, Plan, TrialRecord, TrialStatus};
use crate::plugin::SearchPath;
use crate::scenario::{Point, Scenario};
use output::OutputDir;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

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

/// One unit of work: trial `trial` of one point, or of points that share
/// their simulation (the first is simulated, see [`share_simulations`]).
#[derive(Clone)]
struct Job {
    points: Vec<usize>,
    trial: u32,
}

impl Job {
    fn lead(&self) -> usize {
        self.points[0]
    }
}

/// What one job produced.
pub(crate) enum JobResult {
    /// A record (ok or failed) and, for the first trial of a point, its series.
    Done(Box<TrialRecord>, Option<series::Series>),
    /// Stopped from outside before it finished (a worker killed by SIGINT or
    /// SIGTERM): nothing to record, the trial runs again on resume.
    Interrupted,
    /// The run cannot go on (e.g. a worker could not set its trial up).
    Abort(anyhow::Error),
}

pub fn run(scenario: &Scenario, options: &RunOptions) -> anyhow::Result<RunSummary> {
    if scenario.base.data.is_some() {
        return recorded::run(scenario, options);
    }
    let points = scenario.points()?;
    let search = SearchPath::standard(Some(&scenario.dir()));
    // Every point is planned before any trial runs, so a bad point stops
    // the run at once; but plans are not kept (tens of kB each, too much for
    // a grid at the point limit): a trial plans its point again, which is
    // cheap since each library is opened once per process.
    for p in &points {
        plan(scenario, p, &search)?;
    }

    let out_path = options
        .output
        .clone()
        .unwrap_or_else(|| scenario.output_dir());
    let mut out = OutputDir::open(&out_path, scenario, options.force)?;
    let previous = output::read_log(&out_path)?;
    check_seeds(scenario, &points, &previous, &out_path)?;
    let done = output::finished(&previous);
    let attempts = output::attempts(&previous);

    let trials = scenario.base.sweep.trials;
    let all: Vec<Job> = (0..points.len())
        .flat_map(|p| {
            (0..trials).map(move |t| Job {
                points: vec![p],
                trial: t,
            })
        })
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
        .filter(|j| !done.contains(&(points[j.lead()].label(), j.trial)))
        .collect();
    let skipped = in_shard - todo.len();
    let todo = if options.isolate || options.trial_timeout.is_some() {
        todo
    } else {
        share_simulations(todo, &points)
    };
    let size = |p: usize| {
        let spec = &points[p].spec;
        let intervals = spec.phases.total() as f64;
        progress::Size {
            intervals,
            seconds: intervals * spec.timing.tau,
        }
    };
    let todo = in_rounds(todo, |p| size(p).seconds);

    let interrupt = install_interrupt_flag();
    // Set when the run must stop for a reason of its own (a write error).
    let stop = AtomicBool::new(false);
    // A shared simulation is charged to its first point; the other points
    // of the job cost only their fit.
    let nothing = progress::Size {
        intervals: 0.0,
        seconds: 0.0,
    };
    let sizes: Vec<progress::Size> = todo
        .iter()
        .flat_map(|j| {
            std::iter::once(size(j.lead())).chain(std::iter::repeat_n(nothing, j.points.len() - 1))
        })
        .collect();
    let jobs = options.jobs.max(1).min(todo.len().max(1));
    let progress = progress::Progress::new(&sizes, jobs, skipped, options.quiet);
    let next = AtomicUsize::new(0);
    let in_flight = AtomicUsize::new(0);
    let workers_left = AtomicUsize::new(0);
    let shared = Mutex::new((&mut out, Vec::<TrialRecord>::new(), None::<anyhow::Error>));
    let worker = || {
        // Counted down however the worker ends, a panic included, so the
        // watcher below stops and the scope can end (and report the panic).
        struct Leaving<'a>(&'a AtomicUsize);
        impl Drop for Leaving<'_> {
            fn drop(&mut self) {
                self.0.fetch_sub(1, Ordering::SeqCst);
            }
        }
        let _leaving = Leaving(&workers_left);
        loop {
            if interrupt.load(Ordering::SeqCst) || stop.load(Ordering::SeqCst) {
                break;
            }
            let i = next.fetch_add(1, Ordering::SeqCst);
            let Some(job) = todo.get(i) else { break };
            in_flight.fetch_add(1, Ordering::SeqCst);
            let started = std::time::Instant::now();
            let results = if options.isolate || options.trial_timeout.is_some() {
                let point = &points[job.lead()];
                vec![isolated_trial(
                    scenario,
                    point,
                    job.trial,
                    &out_path,
                    options.trial_timeout,
                )]
            } else {
                let members: Vec<&Point> = job.points.iter().map(|&p| &points[p]).collect();
                in_process_trials(scenario, &members, &search, job.trial, &out_path)
            };
            let took = started.elapsed().as_secs_f64();
            let mut guard = shared.lock().unwrap_or_else(|e| e.into_inner());
            let (out, records, error) = &mut *guard;
            for (i, result) in results.into_iter().enumerate() {
                let point = &points[job.points[i]];
                let (cost, took) = if i == 0 {
                    (size(job.lead()), took)
                } else {
                    (nothing, 0.0)
                };
                match result {
                    JobResult::Done(mut record, series) => {
                        let key = (point.label(), job.trial);
                        record.attempts = attempts.get(&key).map_or(1, |n| n + 1);
                        if let Err(e) = out.append(&record) {
                            error.get_or_insert(e.context(format!(
                                "writing the trial log in {}",
                                out_path.display()
                            )));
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
                        progress.finished(&record, cost, took);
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
            }
            in_flight.fetch_sub(1, Ordering::SeqCst);
        }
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
    let not_started = todo.iter().map(|j| j.points.len()).sum::<usize>() - new_records.len();
    Ok(RunSummary::new(
        out,
        out_path,
        total,
        skipped,
        previous,
        new_records,
        not_started,
    ))
}

impl RunSummary {
    /// The summary of a run that added `new_records` to the `previous`
    /// records of the folder `out`; `not_started` > 0 means interrupted.
    pub(crate) fn new(
        out: OutputDir,
        output: PathBuf,
        total: usize,
        skipped: usize,
        previous: Vec<TrialRecord>,
        new_records: Vec<TrialRecord>,
        not_started: usize,
    ) -> Self {
        let failed = new_records
            .iter()
            .filter(|r| r.status == TrialStatus::Failed)
            .count();
        let ran = new_records.len();
        let mut records = previous;
        records.extend(new_records);
        let mut records = output::settle(records);
        records.sort_by_key(|a| (a.point_index, a.trial));
        RunSummary {
            output,
            total,
            skipped,
            ran,
            failed,
            not_started,
            interrupted: not_started > 0,
            records,
            lock: out.into_lock(),
        }
    }
}

/// Refuse a log whose record carries another seed than the scenario gives
/// its trial: it was edited by hand (or copied from elsewhere), and would be
/// skipped as done with results no run of this scenario produced. Records
/// of points no longer in the grid are not checked.
fn check_seeds(
    scenario: &Scenario,
    points: &[Point],
    records: &[TrialRecord],
    out_path: &Path,
) -> anyhow::Result<()> {
    let by_label: std::collections::HashMap<String, &Point> =
        points.iter().map(|p| (p.label(), p)).collect();
    for r in records {
        let Some(point) = by_label.get(&r.point_label) else {
            continue;
        };
        let expected = scenario.trial_seed(point, r.trial);
        if r.seed != expected {
            anyhow::bail!(
                "{}: the record of trial {} at {} has seed {}, but the scenario gives that \
                 trial seed {expected}: the log was edited, or written before readout and \
                 task axes had paired seeds (docs/architecture.md \"Paired variants\"); \
                 move that line out or run into another folder",
                out_path.join(output::TRIALS).display(),
                r.trial,
                r.point_label,
                r.seed
            );
        }
    }
    Ok(())
}

/// The order the trials run in: in rounds, each taking the next trial of
/// every trial size (simulated seconds) in grid order, a round's trials from
/// the longest to the shortest. With `--jobs` workers pulling from one
/// queue the last trials are then short ones, so the cores run out of work
/// together instead of one finishing a long trial alone; and every size is
/// timed early, so the ETA knows what each costs (all longest first would
/// time only the longest for a long while). `simulated` gives a point's
/// simulated seconds per trial.
fn in_rounds(todo: Vec<Job>, simulated: impl Fn(usize) -> f64) -> Vec<Job> {
    let mut seen: Vec<(f64, usize)> = Vec::new();
    let mut keyed: Vec<(usize, f64, Job)> = todo
        .into_iter()
        .map(|j| {
            let size = simulated(j.lead());
            let round = match seen.iter_mut().find(|(s, _)| *s == size) {
                Some((_, n)) => {
                    *n += 1;
                    *n - 1
                }
                None => {
                    seen.push((size, 1));
                    0
                }
            };
            (round, size, j)
        })
        .collect();
    keyed.sort_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)));
    keyed.into_iter().map(|(_, _, j)| j).collect()
}

/// Join the jobs of one trial index whose points share a
/// [`Point::simulation_key`] (a grid over readout or task settings: their
/// trial seeds are paired, and so their simulations are equal), in grid
/// order, the first point's job taking the others. Each record stays its
/// own: resumption, shards and the log see trials as before.
fn share_simulations(todo: Vec<Job>, points: &[Point]) -> Vec<Job> {
    let mut by_key: std::collections::HashMap<(String, u32), usize> = Default::default();
    let mut shared: Vec<Job> = Vec::with_capacity(todo.len());
    for job in todo {
        let key = (points[job.lead()].simulation_key(), job.trial);
        match by_key.get(&key) {
            Some(&i) => shared[i].points.extend(job.points),
            None => {
                by_key.insert(key, shared.len());
                shared.push(job);
            }
        }
    }
    shared
}

/// Whether the dumps of `[dump]` cover this trial.
pub fn wants_dump(point: &Point, trial: u32) -> bool {
    let dump = &point.spec.dump;
    (dump.csv || dump.format.is_some()) && (trial == 0 || dump.which.as_deref() == Some("all"))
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
) -> (TrialRecord, Option<series::Series>) {
    let mut done = run_shared_in_process(scenario, &[(point, plan)], trial, out_path);
    done.pop().expect("one result per point")
}

/// [`run_in_process`] for points that share a simulation
/// ([`crate::experiment::run_shared_trial`]): one result per point, in order.
pub fn run_shared_in_process(
    scenario: &Scenario,
    members: &[(&Point, &Plan)],
    trial: u32,
    out_path: &Path,
) -> Vec<(TrialRecord, Option<series::Series>)> {
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let outcomes = run_shared_trial(scenario, members, trial);
        members
            .iter()
            .zip(outcomes)
            .map(|(&(point, plan), outcome)| {
                finish(scenario, point, plan, trial, out_path, outcome)
            })
            .collect::<Vec<_>>()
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
        members
            .iter()
            .map(|(point, _)| (failed_record(scenario, point, trial, error.clone()), None))
            .collect()
    })
}

/// A trial's dump, saved readout and series.
fn finish(
    scenario: &Scenario,
    point: &Point,
    plan: &Plan,
    trial: u32,
    out_path: &Path,
    outcome: crate::experiment::TrialOutcome,
) -> (TrialRecord, Option<series::Series>) {
    if wants_dump(point, trial) {
        if let Some(data) = &outcome.data {
            if let Err(e) = dump::write(out_path, &point.label(), trial, plan, data) {
                crate::say!(
                    "warning: cannot write the dump of trial {trial} at {}: {e}",
                    point.label()
                );
            }
        }
    }
    save_readout(scenario, point, trial, plan.layout(), &outcome, out_path);
    let series = if trial == 0 {
        series::extract(plan, &outcome)
    } else {
        None
    };
    (outcome.record, series)
}

/// With `[dump] readouts = true`, write the trial's fitted readout (a
/// warning, not a failed trial, if that cannot be done).
pub(crate) fn save_readout(
    scenario: &Scenario,
    point: &Point,
    trial: u32,
    layout: crate::experiment::Layout,
    outcome: &crate::experiment::TrialOutcome,
    out_path: &Path,
) {
    if !point.spec.dump.readouts {
        return;
    }
    if let Some(scores) = &outcome.scores {
        let saved = saved::SavedReadout::new(
            &scenario.name(),
            &point.label(),
            trial,
            layout,
            &scores.readout,
        );
        if let Err(e) = saved::write(out_path, &saved) {
            crate::say!(
                "warning: cannot save the readout of trial {trial} at {}: {e}",
                point.label()
            );
        }
    }
}

/// Plan the job's points and run its trial in this process: one result
/// per point (a point that cannot be planned aborts the run).
fn in_process_trials(
    scenario: &Scenario,
    members: &[&Point],
    search: &SearchPath,
    trial: u32,
    out_path: &Path,
) -> Vec<JobResult> {
    let mut plans = Vec::with_capacity(members.len());
    for point in members {
        match plan(scenario, point, search) {
            Ok(plan) => plans.push(plan),
            Err(e) => return vec![JobResult::Abort(e.into())],
        }
    }
    let pairs: Vec<(&Point, &Plan)> = members.iter().copied().zip(plans.iter()).collect();
    run_shared_in_process(scenario, &pairs, trial, out_path)
        .into_iter()
        .map(|(record, series)| JobResult::Done(Box::new(record), series))
        .collect()
}

pub use crate::signals::describe_exit;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_queue_runs_in_rounds_longest_first_ending_on_the_shortest() {
        let job = |point, trial| Job {
            points: vec![point],
            trial,
        };
        // Points 0..4 with hold times 0.5, 4, 0.5, 1 s (5000 steps each), 2 trials.
        let tau = [0.5, 4.0, 0.5, 1.0];
        let todo: Vec<Job> = (0..4)
            .flat_map(|p| (0..2).map(move |t| job(p, t)))
            .collect();
        let order = in_rounds(todo, |p| 5000.0 * tau[p]);
        let got: Vec<(usize, u32)> = order.iter().map(|j| (j.lead(), j.trial)).collect();
        // Round k holds the k-th trial of each size in grid order: sizes 4, 1,
        // 0.5 s, where 0.5 s has four trials (points 0 and 2).
        let expect = [
            (1, 0),
            (3, 0),
            (0, 0),
            (1, 1),
            (3, 1),
            (0, 1),
            (2, 0),
            (2, 1),
        ];
        assert_eq!(got, expect);
    }

    #[test]
    fn shards_parse_and_refuse_nonsense() {
        assert_eq!("2/4".parse::<Shard>(), Ok(Shard { index: 2, count: 4 }));
        for bad in ["0/4", "5/4", "1/0", "x/2", "3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }
}
