//! Findings profiles: a paper's claims, decided from an aggregated table —
//! for each, whether this run reproduces it, with the numbers that decide
//! it. A scenario opts in with `[report] findings = "<profile>"`; a run
//! without one gets the generic report only. This module is the one place
//! that knows any paper: today the one profile `torres2018` (Torres,
//! Nakajima & Godage 2018); a second paper's would sit beside it as its own
//! submodules, an entry in `scenario::FINDINGS_PROFILES` and one in [`section`].
//!
//! Pure functions of the aggregates (no I/O), so each criterion is
//! unit-tested on synthetic tables where it holds and where it does not.
//!
//! Findings 1–4 are decided on the paper's NMSE (NMSE_paper), 5–8 on the
//! capacities. NMSE_var is no second opinion: it differs from NMSE_paper by
//! a per-target factor that varies only 4–5 % across cells (issue 24), so
//! the two agree almost by construction; the summary keeps it.
//!
//! Where the paper's words allow two readings, a finding carries both: the
//! verdict that counts is the first, the other is reported beside it,
//! labelled ([`Finding::alt`]).

pub mod bootstrap;
mod calibration;
#[cfg(test)]
mod calibration_tests;
mod capacity;
mod figure;
mod nmse;
pub mod robustness;
#[cfg(test)]
mod robustness_tests;
mod section;
#[cfg(test)]
mod tests;

use super::aggregate::{PointAgg, Table};
use super::figures::Figure;
use crate::experiment::TrialRecord;
pub use bootstrap::Confidence;
pub use robustness::Variants;

/// The profiles a scenario may name in `[report] findings` (the scenario
/// owns the list, so that validating one needs nothing of the report).
pub use crate::scenario::FINDINGS_PROFILES as PROFILES;

/// The report section of `profile` (one of [`PROFILES`]) for table `t`,
/// with each verdict's bootstrap share when `conf` is given and the
/// robustness table over `variants`.
pub fn section(profile: &str, t: &Table, conf: Option<&Confidence>, variants: &Variants) -> String {
    match profile {
        "torres2018" => section::section(t, conf, variants),
        other => format!("\n(unknown findings profile '{other}': no findings section)\n"),
    }
}

/// The report's headline for `profile`: how many of the paper's findings
/// this run reproduces, per slice of the grid when it has axes besides A
/// and τ. None for a profile without one.
pub fn headline(profile: &str, t: &Table) -> Option<String> {
    if profile != "torres2018" {
        return None;
    }
    let slices = calibration::by_slice(t);
    let of = |s: &calibration::SliceFindings| {
        format!("{} of {}", s.count(Verdict::Reproduced), s.found.len())
    };
    let paper = "findings of Torres, Nakajima & Godage (2018) reproduced";
    Some(match slices.as_slice() {
        [] => return None,
        [one] => format!(
            "**{} {paper}** ({} not reproduced, {} not testable).",
            of(one),
            one.count(Verdict::NotReproduced),
            one.count(Verdict::NotTestable)
        ),
        many if many.len() > 8 => {
            let counts = many.iter().map(|s| s.count(Verdict::Reproduced));
            let (lo, hi) = (counts.clone().min().unwrap(), counts.max().unwrap());
            let n = many[0].found.len();
            format!(
                "**F{}**: {lo} to {hi} of {n} over the {} slices of the grid (the overview table below).",
                &paper[1..],
                many.len()
            )
        }
        many => {
            let each: Vec<String> = many
                .iter()
                .map(|s| format!("{} at {}", of(s), s.label))
                .collect();
            format!(
                "**F{}**, per slice of the grid: {}.",
                &paper[1..],
                each.join("; ")
            )
        }
    })
}

/// The bootstrap confidence of `profile`'s verdicts over `records`.
pub fn confidence(profile: &str, records: &[TrialRecord]) -> Option<Confidence> {
    (profile == "torres2018").then(|| bootstrap::confidence(records, bootstrap::RESAMPLES))
}

/// The profile's figures: findings reproduced over (damping, stiffness)
/// when the grid has both axes.
pub fn figures(profile: &str, t: &Table) -> anyhow::Result<Vec<Figure>> {
    match profile {
        "torres2018" => figure::figures(&calibration::by_slice(t)),
        _ => Ok(Vec::new()),
    }
}
use super::grid::{num, Grid};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Reproduced,
    NotReproduced,
    NotTestable,
}

impl Verdict {
    pub fn text(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::NotReproduced => "not reproduced",
            Verdict::NotTestable => "not testable",
        }
    }
}

/// One decision and its numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    pub verdict: Verdict,
    pub evidence: String,
}

impl Check {
    fn decided(holds: bool, evidence: String) -> Check {
        Check {
            verdict: if holds {
                Verdict::Reproduced
            } else {
                Verdict::NotReproduced
            },
            evidence,
        }
    }

    fn untestable(why: impl Into<String>) -> Check {
        Check {
            verdict: Verdict::NotTestable,
            evidence: why.into(),
        }
    }
}

/// One of the paper's findings, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    pub id: u8,
    /// What the paper found.
    pub claim: &'static str,
    /// How this run decides it.
    pub criterion: &'static str,
    /// The verdict that counts (on NMSE_paper for 1–4, the capacities for 5–8).
    pub check: Check,
    /// A second reading of the paper's words, reported beside the first and
    /// not counted (findings 3 and 6).
    pub alt: Option<Reading>,
}

/// A second reading of a finding.
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    /// Its short name in tables, e.g. "lenient".
    pub label: &'static str,
    pub criterion: &'static str,
    pub check: Check,
}

/// Mean over trials of NMSE_paper of `target` at `p` (NaN if absent).
fn nmse(p: &PointAgg, target: &str) -> f64 {
    p.target(target)
        .map_or(f64::NAN, |t| t.readout.nmse_paper.mean)
}

/// Check every finding on the points of one slice (one value of any grid
/// axes other than A and τ). Points without successful trials are ignored.
pub fn evaluate(points: &[&PointAgg]) -> Vec<Finding> {
    let ok: Vec<&PointAgg> = points.iter().copied().filter(|p| p.ok > 0).collect();
    let grid = Grid::new(&ok);
    let narma = narma_targets(&ok);
    let one = |id, claim, criterion, check| Finding {
        id,
        claim,
        criterion,
        check,
        alt: None,
    };
    let (f3, f3_lenient) = nmse::narma2_good_at_1(&grid);
    let (f6_cell, f6_column) = capacity::c1_c2_peaks(&grid);
    vec![
        one(
            1,
            "NARMA3 performs best (lowest NMSE) at τ = 1",
            "the (A, τ) cell with the lowest mean NMSE of NARMA3 has τ = 1",
            nmse::narma3_best_at_1(&grid),
        ),
        one(
            2,
            "the other NARMA orders perform best at τ = 0.125",
            "for every NARMA target other than NARMA3, the cell with the lowest mean NMSE has τ = 0.125",
            nmse::others_best_at_0125(&grid, &narma),
        ),
        Finding {
            alt: Some(Reading {
                label: "lenient",
                criterion: "lenient reading (the rule before issue 24; not counted): τ = 1 ranks within the best max(2, ⌊n_τ/2⌋), first included (needs ≥ 3 τ values)",
                check: f3_lenient,
            }),
            ..one(
                3,
                "NARMA2 also performs well at τ = 1, although it was not the best there",
                "ranking the τ values by NARMA2's lowest mean NMSE over A, τ = 1 ranks 2nd or 3rd: among the best three and not first, as the paper words it (needs ≥ 4 τ values)",
                f3,
            )
        },
        one(
            4,
            "τ affects performance more than A",
            "mean over NARMA targets of the range of log10 mean NMSE over τ (per A, averaged) exceeds the range over A (per τ, averaged)",
            nmse::tau_dominates(&grid, &narma),
        ),
        one(
            5,
            "C_n ≈ 0 for n > 6 everywhere",
            "mean C_n < 0.1 for every degree n ≥ 7 at every point",
            capacity::high_degrees_vanish(&grid),
        ),
        Finding {
            alt: Some(Reading {
                label: "column",
                criterion: "column reading (not counted): averaging the mean C_n over the A values of each τ, the τ with the highest average C_1 is 0.125 and that with the highest average C_2 is 0.5",
                check: f6_column,
            }),
            ..one(
                6,
                "highest C_1 at τ = 0.125 and highest C_2 at τ = 0.5",
                "cell reading: the single (A, τ) cell with the highest mean C_1 has τ = 0.125 and the one with the highest mean C_2 has τ = 0.5",
                f6_cell,
            )
        },
        one(
            7,
            "C_n for n > 3 is highest at τ > 1 with A > 4",
            "for most degrees n = 4..6, the cell with the highest mean C_n has τ > 1 and A > 4",
            capacity::high_degree_region(&grid),
        ),
        one(
            8,
            "there (τ > 1, A > 4) the memory function is dominated by d = 0",
            "over the cells with τ > 1 and A > 4, Σ mean MF_{n,0} / Σ mean C_n > 0.5 for every degree n = 4..6 with nonzero capacity",
            capacity::delay_zero_dominates(&grid),
        ),
    ]
}

/// NARMA targets present (named `NARMA<n>`), by order n.
fn narma_targets(points: &[&PointAgg]) -> Vec<String> {
    let mut names: Vec<(u32, String)> = Vec::new();
    for p in points {
        for t in &p.targets {
            if let Some(n) = narma_order(&t.name) {
                if !names.iter().any(|(_, s)| s == &t.name) {
                    names.push((n, t.name.clone()));
                }
            }
        }
    }
    names.sort();
    names.into_iter().map(|(_, s)| s).collect()
}

pub fn narma_order(name: &str) -> Option<u32> {
    name.strip_prefix("NARMA")?.parse().ok()
}

/// "A = 6, τ = 1".
fn at(grid: &Grid, ia: usize, it: usize) -> String {
    format!("A = {}, τ = {}", num(grid.amps[ia]), num(grid.taus[it]))
}

fn list(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| num(*v))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Why a criterion over τ cannot be decided, if it cannot.
fn needs_taus(grid: &Grid, required: &[f64], min_values: usize) -> Option<Check> {
    if grid.taus.len() < min_values.max(2) {
        return Some(Check::untestable(format!(
            "needs a τ axis with ≥ {} values; this run has τ = {}",
            min_values.max(2),
            if grid.taus.is_empty() {
                "(none)".into()
            } else {
                list(&grid.taus)
            }
        )));
    }
    let missing: Vec<f64> = required
        .iter()
        .copied()
        .filter(|t| grid.tau_index(*t).is_none())
        .collect();
    if !missing.is_empty() {
        return Some(Check::untestable(format!(
            "needs τ = {} in the grid; this run has τ = {}",
            list(&missing),
            list(&grid.taus)
        )));
    }
    None
}

/// The cell with the lowest finite `f`.
fn argmin(grid: &Grid, f: impl Fn(&PointAgg) -> f64) -> Option<(usize, usize, f64)> {
    extreme(grid, f, |a, b| a < b)
}

/// The cell with the highest finite `f`.
fn argmax(grid: &Grid, f: impl Fn(&PointAgg) -> f64) -> Option<(usize, usize, f64)> {
    extreme(grid, f, |a, b| a > b)
}

fn extreme(
    grid: &Grid,
    f: impl Fn(&PointAgg) -> f64,
    better: impl Fn(f64, f64) -> bool,
) -> Option<(usize, usize, f64)> {
    let mut best: Option<(usize, usize, f64)> = None;
    for (ia, it, p) in grid.cells() {
        let v = f(p);
        if v.is_finite() && best.is_none_or(|(_, _, b)| better(v, b)) {
            best = Some((ia, it, v));
        }
    }
    best
}

/// Numbers in evidence text.
fn sci(x: f64) -> String {
    format!("{x:.3e}")
}
