//! The worker protocol of `physrc run --isolate`, both sides in one place:
//! the parent starts `physrc trial SCENARIO --stdin --point P --trial T
//! --hash H --output DIR` per trial ([`isolated_trial`]) and the child
//! ([`serve`], behind the hidden `trial` subcommand) runs that one trial.
//!
//! - The child reads the scenario text from stdin, so editing the file
//!   during a run changes nothing, and refuses a text of another hash.
//! - It writes its record as one line starting [`WORKER_RECORD`], then,
//!   for the first trial of a point, its series as a line starting
//!   [`WORKER_SERIES`], to a pipe of its own (`--result-fd`, on Unix), not
//!   to stdout: a plugin's prints (a stray `.`, a forged record line) go to
//!   stdout and are ignored. The parent accepts only a record of the
//!   scenario, point and trial it asked for. It writes its own dump.
//! - Exit status 0: a record was printed, ok or failed.
//!   [`WORKER_SETUP_FAILED`]: the trial could not be set up (an environment
//!   problem): the parent stops the run. Death by SIGINT, SIGTERM or SIGHUP:
//!   stopped from outside, nothing recorded, the trial runs on resume. By
//!   SIGKILL or SIGXCPU, or past the trial timeout: a transient failure,
//!   retried by the next run. By any other signal: the plugin crashed, a
//!   deterministic failure.
//! - The child runs in its own process group (a Ctrl-C at the terminal
//!   reaches only the parent, which lets it finish) and, on Linux, dies
//!   with its parent.

use super::{failed_record, run_in_process, JobResult};
use crate::experiment::{plan, Plan, TrialRecord};
use crate::plugin::SearchPath;
use crate::scenario::{Point, Scenario};
use crate::signals::describe_exit;
use anyhow::{anyhow, bail, Context};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Exit status of the `physrc trial` worker when it could not set the
/// trial up (scenario or plugins unusable): an environment problem, not a
/// result of the trial, so the parent stops the run instead of recording it.
pub const WORKER_SETUP_FAILED: u8 = 97;
/// Prefix of the worker's record line on stdout (plugins may print too).
pub const WORKER_RECORD: &str = "physrc-record ";
/// Prefix of the worker's series line on stdout.
pub const WORKER_SERIES: &str = "physrc-series ";

/// What the parent asks the child to run.
pub struct Request {
    pub scenario: PathBuf,
    /// Read the scenario text from stdin (`scenario` still names it).
    pub stdin: bool,
    pub point: usize,
    pub trial: u32,
    pub hash: Option<String>,
    pub output: Option<PathBuf>,
    /// The file descriptor to write the result to (else stdout).
    pub result_fd: Option<i32>,
}

/// The channel the result is written to: the parent's pipe, taken before
/// any plugin is loaded and closed on exec, so nothing the trial starts
/// inherits it.
fn result_channel(fd: Option<i32>) -> anyhow::Result<Box<dyn std::io::Write>> {
    let Some(fd) = fd else {
        return Ok(Box::new(std::io::stdout()));
    };
    #[cfg(unix)]
    {
        use std::os::unix::io::FromRawFd;
        // SAFETY: F_GETFD/F_SETFD on a descriptor number with integer flags.
        if fd < 0 || unsafe { libc::fcntl(fd, libc::F_SETFD, libc::FD_CLOEXEC) } < 0 {
            bail!("--result-fd {fd}: not an open file descriptor");
        }
        // SAFETY: the parent opened this descriptor for this process alone
        // (see `isolated_trial`), and nothing else here owns it.
        Ok(Box::new(unsafe { std::fs::File::from_raw_fd(fd) }))
    }
    #[cfg(not(unix))]
    bail!("--result-fd {fd}: not supported on this platform")
}

/// The child's side: run the trial and print its record (and series).
pub fn serve(request: &Request) -> anyhow::Result<ExitCode> {
    die_with_parent();
    let mut channel = result_channel(request.result_fd)?;
    let (scenario, point, plan) = match set_up(request) {
        Ok(set) => set,
        Err(e) => {
            crate::say!("error: {e:#}");
            return Ok(ExitCode::from(WORKER_SETUP_FAILED));
        }
    };
    let out = request
        .output
        .clone()
        .unwrap_or_else(|| scenario.output_dir());
    let (record, series) = run_in_process(&scenario, &point, &plan, request.trial, &out);
    let mut text = format!("{WORKER_RECORD}{}\n", serde_json::to_string(&record)?);
    if let Some(series) = series {
        text.push_str(&format!(
            "{WORKER_SERIES}{}\n",
            serde_json::to_string(&series)?
        ));
    }
    channel
        .write_all(text.as_bytes())
        .and_then(|()| channel.flush())
        .context("cannot pass the trial's record to the parent")?;
    Ok(ExitCode::SUCCESS)
}

fn set_up(args: &Request) -> anyhow::Result<(Scenario, Point, Plan)> {
    let scenario = if args.stdin {
        let mut text = String::new();
        std::io::stdin()
            .read_to_string(&mut text)
            .context("cannot read the scenario from stdin")?;
        Scenario::parse(&args.scenario, &text)?
    } else {
        Scenario::load(&args.scenario)?
    };
    if let Some(hash) = &args.hash {
        if *hash != scenario.hash {
            bail!(
                "{} has content hash {}, the run expects {hash}",
                args.scenario.display(),
                scenario.hash
            );
        }
    }
    let point = scenario
        .points()?
        .into_iter()
        .nth(args.point)
        .ok_or_else(|| anyhow!("--point {}: the grid has fewer points", args.point))?;
    let search = SearchPath::standard(Some(&scenario.dir()));
    let plan = plan(&scenario, &point, &search)?;
    Ok((scenario, point, plan))
}

/// A worker whose parent is gone (killed, or quit on a second Ctrl-C) has
/// no one to report to: have the kernel end it with the parent.
fn die_with_parent() {
    #[cfg(target_os = "linux")]
    // SAFETY: prctl with PR_SET_PDEATHSIG takes a signal number and no pointers.
    unsafe {
        libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
    }
}

/// Run one trial in a worker subprocess (`physrc trial ...`), so a plugin
/// that crashes takes only its trial down. The worker reads the scenario
/// text from stdin (so editing the file during a run changes nothing), runs
/// in its own process group (so a Ctrl-C at the terminal reaches only the
/// parent, which lets it finish), writes its own dump, and prints its record
/// and series as prefixed lines.
pub(super) fn isolated_trial(
    scenario: &Scenario,
    point: &Point,
    trial: u32,
    out_path: &Path,
    timeout: Option<std::time::Duration>,
) -> JobResult {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let spawn = || -> anyhow::Result<(std::process::Output, Vec<u8>, bool)> {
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
        #[cfg(unix)]
        let (channel, write_end) = {
            let (read_end, write_end) = result_pipe()?;
            let raw = std::os::unix::io::AsRawFd::as_raw_fd(&write_end);
            command.arg("--result-fd").arg(RESULT_FD.to_string());
            // SAFETY: the closure runs in the child between fork and exec
            // and calls only async-signal-safe functions (dup2, fcntl).
            unsafe {
                std::os::unix::process::CommandExt::pre_exec(&mut command, move || {
                    let rc = if raw == RESULT_FD {
                        libc::fcntl(raw, libc::F_SETFD, 0)
                    } else {
                        libc::dup2(raw, RESULT_FD)
                    };
                    if rc < 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                    Ok(())
                });
            }
            (
                drain(Some(Box::new(std::fs::File::from(read_end)) as _)),
                write_end,
            )
        };
        let spawned = command.spawn().context("cannot start a worker process");
        // The child has its copy; the parent's must close, or the read never ends.
        #[cfg(unix)]
        drop(write_end);
        let mut child = spawned?;
        let mut stdin = child.stdin.take().expect("stdin is piped");
        // The worker reads all of stdin before anything else; a worker that
        // died early closes the pipe, and its exit status tells why.
        let _ = stdin.write_all(scenario.text.as_bytes());
        drop(stdin);
        #[cfg(unix)]
        let result = move || channel.join().unwrap_or_default();
        #[cfg(not(unix))]
        let result = || Vec::new();
        let Some(limit) = timeout else {
            let output = child
                .wait_with_output()
                .context("cannot wait for a worker process")?;
            return Ok((output, result(), false));
        };
        // Drain the pipes while waiting, so a chatty worker cannot block.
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
        Ok((output, result(), timed_out))
    };
    let (child, channel, timed_out) = match spawn() {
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
    // Unix: the worker's own pipe; elsewhere its stdout, as before.
    let result = if cfg!(unix) {
        String::from_utf8_lossy(&channel)
    } else {
        String::from_utf8_lossy(&child.stdout)
    };
    let stderr = String::from_utf8_lossy(&child.stderr);
    let tail = stderr_tail(&stderr);
    let line = |prefix: &str| result.lines().find_map(|l| l.strip_prefix(prefix));
    // A record passed on is the trial's result, even if the worker crashed
    // afterwards (e.g. in a plugin's teardown), but only if it is the
    // record of the trial asked for.
    let record = line(WORKER_RECORD).map(|text| {
        serde_json::from_str::<TrialRecord>(text)
            .map_err(|e| e.to_string())
            .and_then(|r| {
                if r.scenario_hash == scenario.hash
                    && r.point_index == point.index
                    && r.trial == trial
                {
                    Ok(r)
                } else {
                    Err(format!(
                        "it is of scenario hash {}, point {}, trial {}, not of the trial asked for",
                        r.scenario_hash, r.point_index, r.trial
                    ))
                }
            })
    });
    if let Some(Ok(record)) = record {
        let series = line(WORKER_SERIES).and_then(|s| serde_json::from_str(s).ok());
        return JobResult::Done(Box::new(record), series);
    }
    if child.status.success() {
        let error = match record {
            Some(Err(e)) => format!("the worker's record is malformed: {e}"),
            _ => "the worker exited without passing on a record".to_string(),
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

/// The descriptor number the worker finds its result pipe at.
#[cfg(unix)]
const RESULT_FD: i32 = 3;

/// The most bytes read from a worker's result pipe.
const MAX_RESULT_BYTES: u64 = 256 << 20;

/// A pipe, both ends closed on exec (the child gets its end by `dup2`).
#[cfg(unix)]
fn result_pipe() -> anyhow::Result<(std::os::fd::OwnedFd, std::os::fd::OwnedFd)> {
    use std::os::fd::FromRawFd;
    let mut fds = [0i32; 2];
    // SAFETY: pipe2 writes two descriptors into the array it is given.
    if unsafe { libc::pipe2(fds.as_mut_ptr(), libc::O_CLOEXEC) } < 0 {
        return Err(std::io::Error::last_os_error()).context("cannot create a pipe for a worker");
    }
    // SAFETY: both descriptors were just created and are owned here alone.
    Ok(unsafe {
        (
            std::os::fd::OwnedFd::from_raw_fd(fds[0]),
            std::os::fd::OwnedFd::from_raw_fd(fds[1]),
        )
    })
}

/// Read a pipe to its end on a thread of its own, so a chatty worker cannot block.
fn drain(pipe: Option<Box<dyn std::io::Read + Send>>) -> std::thread::JoinHandle<Vec<u8>> {
    std::thread::spawn(move || {
        let mut bytes = Vec::new();
        if let Some(pipe) = pipe {
            let mut pipe = pipe.take(MAX_RESULT_BYTES);
            let _ = pipe.read_to_end(&mut bytes);
            // Past the cap, keep draining so the writer never blocks.
            let _ = std::io::copy(pipe.get_mut(), &mut std::io::sink());
        }
        bytes
    })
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
        assert!(killed_from_outside(&signalled(9)) && !killed_from_outside(&signalled(11)));
    }
}
