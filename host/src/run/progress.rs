//! Progress of a run: a bar with rate and ETA on a terminal, plain log lines
//! (about every 5 % or 30 s) elsewhere. The ETA weighs the trials left by
//! what trials of their size have cost (see [`Estimate`]), not by count.

use crate::experiment::{TrialRecord, TrialStatus};
use indicatif::{ProgressBar, ProgressState, ProgressStyle};
use std::io::IsTerminal;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// What a trial's run time is predicted from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Size {
    /// Input intervals (steps of the drive).
    pub intervals: f64,
    /// Simulated seconds.
    pub seconds: f64,
}

/// Remaining run time from the trials finished so far. A trial's time is
/// fitted as a·intervals + b·seconds (least squares over the finished ones,
/// a, b ≥ 0: a physical model pays per input change and per simulated second
/// of hold, and short holds cost several times more per simulated second
/// than long ones); the trials left are summed with it and divided by the
/// number that run at once.
#[derive(Clone, Debug, Default)]
pub struct Estimate {
    /// Σ intervals and Σ seconds of the trials not finished.
    left: (f64, f64),
    /// Normal equations: Σ i², Σ i·s, Σ s², Σ i·t, Σ s·t.
    sums: [f64; 5],
    finished: usize,
    at_once: f64,
}

impl Estimate {
    /// `sizes`: the trials to run, `at_once` of them at a time.
    pub fn new(sizes: &[Size], at_once: usize) -> Estimate {
        let left = sizes
            .iter()
            .fold((0.0, 0.0), |(i, s), z| (i + z.intervals, s + z.seconds));
        Estimate {
            left,
            at_once: at_once.clamp(1, sizes.len().max(1)) as f64,
            ..Estimate::default()
        }
    }

    /// A trial of this size finished after `took` seconds of wall time.
    pub fn finished(&mut self, size: Size, took: f64) {
        let (i, s) = (size.intervals, size.seconds);
        self.left = ((self.left.0 - i).max(0.0), (self.left.1 - s).max(0.0));
        for (k, v) in [i * i, i * s, s * s, i * took, s * took]
            .into_iter()
            .enumerate()
        {
            self.sums[k] += v;
        }
        self.finished += 1;
    }

    /// The fitted (a, b); with one trial size seen so far, the time per
    /// interval alone.
    fn coefficients(&self) -> (f64, f64) {
        let [ii, is, ss, it, st] = self.sums;
        let det = ii * ss - is * is;
        if det > 1e-9 * ii * ss {
            let (a, b) = ((ss * it - is * st) / det, (ii * st - is * it) / det);
            if a >= 0.0 && b >= 0.0 {
                return (a, b);
            }
            if a < 0.0 && ss > 0.0 {
                return (0.0, (st / ss).max(0.0));
            }
        }
        (if ii > 0.0 { (it / ii).max(0.0) } else { 0.0 }, 0.0)
    }

    /// Seconds of wall time left (the trials in flight counted whole);
    /// `None` before a trial finished.
    pub fn eta(&self) -> Option<f64> {
        if self.finished == 0 {
            return None;
        }
        let (a, b) = self.coefficients();
        Some((a * self.left.0 + b * self.left.1) / self.at_once)
    }
}

/// `h:mm:ss` or `m:ss`.
fn clock(seconds: f64) -> String {
    let t = seconds.max(0.0).round() as u64;
    let (h, m, s) = (t / 3600, t / 60 % 60, t % 60);
    if h > 0 {
        format!("{h}:{m:02}:{s:02}")
    } else {
        format!("{m}:{s:02}")
    }
}

pub struct Progress {
    bar: Option<ProgressBar>,
    state: Mutex<State>,
    /// The ETA at the last finished trial and when that was, for the bar to
    /// count down from.
    eta: Arc<Mutex<Option<(f64, Instant)>>>,
    quiet: bool,
}

struct State {
    total: usize,
    done: usize,
    failed: usize,
    started: Instant,
    last_line: Instant,
    estimate: Estimate,
}

impl Progress {
    /// `sizes`: the trials to run, `jobs` of them at a time.
    pub fn new(sizes: &[Size], jobs: usize, skipped: usize, quiet: bool) -> Progress {
        let total = sizes.len();
        if skipped > 0 && !quiet {
            crate::say!("resuming: {skipped} trial(s) already in the log, {total} to run");
        }
        let eta: Arc<Mutex<Option<(f64, Instant)>>> = Arc::default();
        let shown = Arc::clone(&eta);
        let bar = (!quiet && std::io::stderr().is_terminal() && total > 0).then(|| {
            let bar = ProgressBar::new(total as u64);
            bar.set_style(
                ProgressStyle::with_template(
                    "{bar:40.cyan/blue} {pos}/{len} trials  {per_sec}  ETA {fitted_eta}  {msg}",
                )
                .expect("valid template")
                .with_key(
                    "fitted_eta",
                    move |_: &ProgressState, w: &mut dyn std::fmt::Write| {
                        let text = match *shown.lock().unwrap_or_else(|e| e.into_inner()) {
                            Some((eta, at)) => clock(eta - at.elapsed().as_secs_f64()),
                            None => "…".to_string(),
                        };
                        let _ = w.write_str(&text);
                    },
                ),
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
                estimate: Estimate::new(sizes, jobs),
            }),
            eta,
            quiet,
        }
    }

    /// A trial of `size` finished after `took` seconds.
    pub fn finished(&self, record: &TrialRecord, size: Size, took: f64) {
        let mut s = self.state.lock().expect("progress lock");
        s.done += 1;
        s.estimate.finished(size, took);
        let eta = s.estimate.eta();
        *self.eta.lock().unwrap_or_else(|e| e.into_inner()) = eta.map(|e| (e, Instant::now()));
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
                    None => crate::say!("{message}"),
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
                crate::say!(
                    "{}/{} trials done ({} failed), {:.2} trials/s, ETA {}",
                    s.done,
                    s.total,
                    s.failed,
                    rate,
                    eta.map_or("…".to_string(), clock)
                );
                s.last_line = Instant::now();
            }
        }
    }

    /// A line for the user that does not garble the bar.
    pub fn message(&self, text: &str) {
        match &self.bar {
            Some(bar) => bar.println(text),
            None => crate::say!("{text}"),
        }
    }

    pub fn done(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn size(tau: f64) -> Size {
        Size {
            intervals: 5000.0,
            seconds: 5000.0 * tau,
        }
    }

    /// Trials costing 1 s + 0.5 s per simulated hold second per 5000
    /// intervals, two at once.
    fn cost(tau: f64) -> f64 {
        1.0 + 0.5 * tau
    }

    #[test]
    fn the_eta_weighs_the_trials_left_by_their_fitted_cost() {
        let taus = [4.0, 1.0, 0.125, 4.0, 1.0, 0.125, 0.125, 0.125];
        let sizes: Vec<Size> = taus.iter().map(|&t| size(t)).collect();
        let mut e = Estimate::new(&sizes, 2);
        assert_eq!(e.eta(), None);
        let done: f64 = taus[..3].iter().map(|&t| cost(t)).sum();
        for &t in &taus[..3] {
            e.finished(size(t), cost(t));
        }
        let left: f64 = taus[3..].iter().map(|&t| cost(t)).sum();
        let eta = e.eta().unwrap();
        assert!(
            (eta - left / 2.0).abs() < 1e-9,
            "eta {eta} against {}",
            left / 2.0
        );
        // A count-based ETA would be off: 5 left at the mean cost so far.
        let by_count = 5.0 * done / 3.0 / 2.0;
        assert!((by_count - left / 2.0).abs() > 0.5);
    }

    #[test]
    fn one_trial_size_so_far_is_priced_per_interval() {
        let mut e = Estimate::new(&[size(2.0), size(2.0), size(2.0)], 1);
        e.finished(size(2.0), 3.0);
        assert!((e.eta().unwrap() - 6.0).abs() < 1e-12);
        assert_eq!(clock(3725.4), "1:02:05");
        assert_eq!(clock(65.0), "1:05");
    }
}
