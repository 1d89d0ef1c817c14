//! The parent side of `physrc check`: every check runs in its own child
//! process (this executable, re-invoked with the hidden `--run-one`), a few
//! at a time, each against a deadline. A crash, abort, hang or stray exit
//! becomes that check's failure; results are reported in a fixed order as
//! they complete.

use super::child::PREFIX;
use super::{CHECKS, LOAD};
use std::io::{BufRead, BufReader, Read};
use std::path::PathBuf;
use std::process::{Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// How the checker runs.
#[derive(Debug, Clone)]
pub struct Options {
    /// The `physrc` executable to re-invoke for each check.
    pub exe: PathBuf,
    /// Wall-clock limit of one check.
    pub timeout: Duration,
    /// Checks run at once.
    pub jobs: usize,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Verdict {
    /// Passed; the note (possibly empty) says what was (not) checked.
    Pass(String),
    Fail(String),
    /// Not run, and why.
    Skip(String),
    /// Run, but physrc cannot test this on the component (no inputs to
    /// drive, no snapshots advertised, …): no rule was broken.
    NotApplicable(String),
}

/// The verdict of one check, e.g. `delay-line/reset`.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub name: String,
    pub verdict: Verdict,
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.verdict {
            Verdict::Pass(note) if note.is_empty() => write!(f, "PASS {}", self.name),
            Verdict::Pass(note) => write!(f, "PASS {} ({note})", self.name),
            Verdict::Fail(reason) => write!(f, "FAIL {}: {reason}", self.name),
            Verdict::Skip(reason) => write!(f, "SKIP {}: {reason}", self.name),
            Verdict::NotApplicable(reason) => write!(f, "N/A {}: {reason}", self.name),
        }
    }
}

/// Check every component of `plugin` (an id or a library path), calling
/// `report` with each outcome in order as soon as it is known.
pub fn check_plugin(
    plugin: &str,
    opts: &Options,
    mut report: impl FnMut(&Outcome),
) -> Vec<Outcome> {
    let loaded = run_child(opts, LOAD, None, plugin);
    let load = Outcome {
        name: LOAD.to_string(),
        verdict: loaded.verdict(opts.timeout),
    };
    report(&load);
    let mut outcomes = vec![load];
    let library = match (&outcomes[0].verdict, &loaded.library) {
        (Verdict::Pass(_), Some(library)) => library.clone(),
        _ => {
            for check in CHECKS {
                let skipped = Outcome {
                    name: check.name.to_string(),
                    verdict: Verdict::Skip("the library did not load".into()),
                };
                report(&skipped);
                outcomes.push(skipped);
            }
            return outcomes;
        }
    };

    let jobs: Vec<(String, &str, &str)> = loaded
        .components
        .iter()
        .flat_map(|id| {
            CHECKS
                .iter()
                .map(move |c| (format!("{id}/{}", c.name), c.name, id.as_str()))
        })
        .collect();
    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel();
    std::thread::scope(|scope| {
        for _ in 0..opts.jobs.max(1).min(jobs.len()) {
            let tx = tx.clone();
            let (jobs, next, library) = (&jobs, &next, &library);
            scope.spawn(move || loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some((name, check, id)) = jobs.get(i) else {
                    break;
                };
                let child = run_child(opts, check, Some(id), library);
                let outcome = Outcome {
                    name: name.clone(),
                    verdict: child.verdict(opts.timeout),
                };
                if tx.send((i, outcome)).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        // Report in job order: hold back results that finish early.
        let mut pending: Vec<Option<Outcome>> = vec![None; jobs.len()];
        let mut shown = 0;
        for (i, outcome) in rx {
            pending[i] = Some(outcome);
            while let Some(Some(outcome)) = pending.get_mut(shown).map(Option::take) {
                report(&outcome);
                outcomes.push(outcome);
                shown += 1;
            }
        }
    });
    outcomes
}

/// What one child process said and how it ended.
#[derive(Default)]
struct ChildReport {
    /// `None` if it was killed at the deadline.
    status: Option<ExitStatus>,
    /// Error starting the child.
    spawn_error: Option<String>,
    /// (verdict word: PASS, FAIL or NA; note or reason).
    result: Option<(String, String)>,
    /// The last progress mark before the result (what was running at a crash).
    last_mark: Option<String>,
    library: Option<String>,
    components: Vec<String>,
    /// The last meaningful line on stderr, for crashes that explain themselves.
    stderr_last: Option<String>,
}

fn run_child(opts: &Options, check: &str, component: Option<&str>, plugin: &str) -> ChildReport {
    let mut cmd = Command::new(&opts.exe);
    cmd.args(["check", "--run-one", check]);
    if let Some(id) = component {
        cmd.args(["--component", id]);
    }
    cmd.arg("--")
        .arg(plugin)
        .env("RUST_BACKTRACE", "0")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = match cmd.spawn() {
        Ok(child) => child,
        Err(e) => {
            return ChildReport {
                spawn_error: Some(format!(
                    "checker error: cannot run {}: {e}",
                    opts.exe.display()
                )),
                ..ChildReport::default()
            }
        }
    };
    let stdout = child.stdout.take().expect("piped");
    let stderr = child.stderr.take().expect("piped");
    let out_reader = std::thread::spawn(move || parse_protocol(stdout));
    let err_reader = std::thread::spawn(move || last_stderr_line(stderr));

    let deadline = Instant::now() + opts.timeout;
    let mut pause = Duration::from_millis(1);
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break Some(status),
            Ok(None) if Instant::now() >= deadline => {
                let _ = child.kill();
                let _ = child.wait();
                break None;
            }
            Ok(None) => {
                std::thread::sleep(pause);
                pause = (pause * 2).min(Duration::from_millis(20));
            }
            Err(_) => break child.wait().ok(),
        }
    };
    let mut report = out_reader.join().unwrap_or_default();
    report.status = status;
    report.stderr_last = err_reader.join().unwrap_or_default();
    report
}

fn parse_protocol(stdout: impl Read) -> ChildReport {
    let mut report = ChildReport::default();
    for line in BufReader::new(stdout).lines() {
        let Ok(line) = line else { break };
        // Searched, not matched at the start: plugin output without a
        // trailing newline may precede a protocol line.
        let Some(rest) = line
            .find(PREFIX)
            .and_then(|at| line[at + PREFIX.len()..].strip_prefix(' '))
        else {
            continue;
        };
        let (kind, text) = rest.split_once(' ').unwrap_or((rest, ""));
        match kind {
            "at" => report.last_mark = Some(text.to_string()),
            "library" => report.library = Some(text.to_string()),
            "component" => report.components.push(text.to_string()),
            "result" => {
                let (verdict, text) = text.split_once(' ').unwrap_or((text, ""));
                report.result = Some((verdict.to_string(), text.to_string()));
            }
            _ => {}
        }
    }
    report
}

fn last_stderr_line(stderr: impl Read) -> Option<String> {
    let mut last = None;
    for line in BufReader::new(stderr).lines() {
        let Ok(line) = line else { break };
        let line = line.trim();
        if !line.is_empty() && !line.starts_with("note: run with `RUST_BACKTRACE") {
            last = Some(line.chars().take(300).collect());
        }
    }
    last
}

impl ChildReport {
    fn verdict(&self, timeout: Duration) -> Verdict {
        if let Some(e) = &self.spawn_error {
            return Verdict::Fail(e.clone());
        }
        let result = self
            .result
            .as_ref()
            .map(|(word, text)| match word.as_str() {
                "PASS" => Verdict::Pass(text.clone()),
                "NA" => Verdict::NotApplicable(text.clone()),
                _ => Verdict::Fail(text.clone()),
            });
        match (result, self.abnormal_end(timeout)) {
            (Some(Verdict::Fail(reason)), None) => Verdict::Fail(reason),
            (Some(passed), None) => passed,
            (None, None) => Verdict::Fail(format!(
                "checker error: the check process printed no result{}",
                self.stderr_suffix()
            )),
            (None, Some(end)) => Verdict::Fail(end),
            (Some(Verdict::Fail(reason)), Some(end)) => {
                Verdict::Fail(format!("{reason}; then {end}"))
            }
            // The check had finished; the process died on the way out
            // (a plugin's destructor, for example).
            (Some(_), Some(end)) => Verdict::Fail(end),
        }
    }

    /// How the process ended, if not by exiting normally.
    fn abnormal_end(&self, timeout: Duration) -> Option<String> {
        let during = match (&self.result, &self.last_mark) {
            (Some(_), _) => " after the check finished (at process exit)".to_string(),
            (None, Some(mark)) => format!(" in {mark}"),
            (None, None) => String::new(),
        };
        let Some(status) = self.status else {
            return Some(format!(
                "timed out after {} s{during}",
                timeout.as_secs_f64()
            ));
        };
        if let Some(signal) = crate::signals::of(&status) {
            let name = crate::signals::name(signal);
            let what = if name == "SIGABRT" {
                "aborted"
            } else {
                "crashed"
            };
            return Some(format!(
                "{what}: signal {signal} ({name}){during}{}",
                self.stderr_suffix()
            ));
        }
        if !status.success() {
            let code = status.code().map_or("?".into(), |c| c.to_string());
            return Some(format!(
                "exited with status {code}{during}{}",
                self.stderr_suffix()
            ));
        }
        None
    }

    fn stderr_suffix(&self) -> String {
        self.stderr_last
            .as_ref()
            .map(|l| format!("; stderr: {l}"))
            .unwrap_or_default()
    }
}
