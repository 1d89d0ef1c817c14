//! Progress of a run: a bar with rate and ETA on a terminal, plain log lines
//! (about every 5 % or 30 s) elsewhere.

use crate::experiment::{TrialRecord, TrialStatus};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

pub struct Progress {
    bar: Option<ProgressBar>,
    state: Mutex<State>,
    quiet: bool,
}

struct State {
    total: usize,
    done: usize,
    failed: usize,
    started: Instant,
    last_line: Instant,
}

impl Progress {
    pub fn new(total: usize, skipped: usize, quiet: bool) -> Progress {
        if skipped > 0 && !quiet {
            eprintln!("resuming: {skipped} trial(s) already in the log, {total} to run");
        }
        let bar = (!quiet && std::io::stderr().is_terminal() && total > 0).then(|| {
            let bar = ProgressBar::new(total as u64);
            bar.set_style(
                ProgressStyle::with_template(
                    "{bar:40.cyan/blue} {pos}/{len} trials  {per_sec}  ETA {eta}  {msg}",
                )
                .expect("valid template"),
            );
            bar.enable_steady_tick(Duration::from_millis(500));
            bar
        });
        let now = Instant::now();
        Progress {
            bar,
            state: Mutex::new(State {
                total,
                done: 0,
                failed: 0,
                started: now,
                last_line: now,
            }),
            quiet,
        }
    }

    pub fn finished(&self, record: &TrialRecord) {
        let mut s = self.state.lock().expect("progress lock");
        s.done += 1;
        if record.status == TrialStatus::Failed {
            s.failed += 1;
            if !self.quiet {
                let message = format!(
                    "trial {} at {} failed: {}",
                    record.trial,
                    record.point_label,
                    record.error.as_deref().unwrap_or("unknown reason")
                );
                match &self.bar {
                    Some(bar) => bar.println(message),
                    None => eprintln!("{message}"),
                }
            }
        }
        if let Some(bar) = &self.bar {
            bar.inc(1);
            if s.failed > 0 {
                bar.set_message(format!("{} failed", s.failed));
            }
        } else if !self.quiet {
            let step = (s.total / 20).max(1);
            if s.done.is_multiple_of(step)
                || s.done == s.total
                || s.last_line.elapsed() > Duration::from_secs(30)
            {
                let elapsed = s.started.elapsed().as_secs_f64();
                let rate = s.done as f64 / elapsed.max(1e-9);
                let eta = (s.total - s.done) as f64 / rate.max(1e-9);
                eprintln!(
                    "{}/{} trials done ({} failed), {:.2} trials/s, ETA {:.0} s",
                    s.done, s.total, s.failed, rate, eta
                );
                s.last_line = Instant::now();
            }
        }
    }

    /// A line for the user that does not garble the bar.
    pub fn message(&self, text: &str) {
        match &self.bar {
            Some(bar) => bar.println(text),
            None => eprintln!("{text}"),
        }
    }

    pub fn done(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
