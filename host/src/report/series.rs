//! Reading `series.jsonl` (short time series of trial 0 of each point, see
//! `crate::run::series`) and choosing the one the time-series figure shows.

use anyhow::Context;
use std::path::Path;

pub use crate::run::series::{Series, TargetSeries};

impl Series {
    /// Target names, NARMA targets by order first, then the rest by name.
    pub fn target_names(&self) -> Vec<&str> {
        let mut names: Vec<&str> = self.targets.keys().map(String::as_str).collect();
        names.sort_by_key(|n| {
            (
                super::findings::narma_order(n).unwrap_or(u32::MAX),
                n.to_string(),
            )
        });
        names
    }
}

/// Every readable line of `path` (none if the file is missing). Lines that
/// do not parse (a torn last line, an older format) are counted, not fatal.
pub fn read(path: &Path) -> anyhow::Result<(Vec<Series>, usize)> {
    let text = match crate::files::read_own_text(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((vec![], 0)),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    let mut out = Vec::new();
    let mut bad = 0;
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        match serde_json::from_str::<Series>(line) {
            Ok(s) => out.push(s),
            Err(_) => bad += 1,
        }
    }
    Ok((out, bad))
}

/// The series closest to the paper's Fig. 2 point (A = 6, τ = 1): nearest
/// τ on a log scale first, then nearest A.
pub fn pick(series: &[Series]) -> Option<&Series> {
    series.iter().min_by(|a, b| {
        key(a)
            .partial_cmp(&key(b))
            .unwrap_or(std::cmp::Ordering::Equal)
    })
}

fn key(s: &Series) -> (f64, f64, usize) {
    let tau = if s.tau > 0.0 {
        s.tau.ln().abs()
    } else {
        f64::INFINITY
    };
    (tau, (s.amplitude - 6.0).abs(), s.point_index)
}
