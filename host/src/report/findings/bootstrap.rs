//! How firm each verdict is: a bootstrap over trials. Each resample draws,
//! for every grid point, as many trials as it has, with replacement, then
//! aggregates and checks the findings again; a finding's confidence is the
//! share of resamples in which it holds. A verdict decided by a hair shows
//! up near 50 %, one decided by a wide margin near 0 or 100 %. The seed is
//! fixed so a report is the same every time it is rebuilt.

use super::{evaluate, Verdict};
use crate::experiment::TrialRecord;
use crate::report::aggregate::Table;
use physrc_prng::SplitMix64;
use std::collections::{BTreeMap, BTreeSet};

/// Resamples per report.
pub const RESAMPLES: usize = 1000;
/// The resampling stream's seed (any fixed value: reports must not vary).
const SEED: u64 = 0x7077_2018;

/// Per slice label, per (finding id, second reading?): the share of
/// resamples in which it holds (None when it was not testable in any
/// resample).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Confidence {
    pub resamples: usize,
    pub holds: BTreeMap<String, BTreeMap<Reading, Option<f64>>>,
}

/// A finding's verdict (finding id, false) or its second reading (id, true).
pub type Reading = (u8, bool);

impl Confidence {
    /// The share for finding `id` in slice `label`, if known.
    pub fn of(&self, label: &str, id: u8) -> Option<f64> {
        self.holds.get(label)?.get(&(id, false)).copied().flatten()
    }

    /// The share for the second reading of finding `id` ([`super::Finding::alt`]).
    pub fn of_alt(&self, label: &str, id: u8) -> Option<f64> {
        self.holds.get(label)?.get(&(id, true)).copied().flatten()
    }
}

/// Bootstrap `resamples` times over the trials of `records` (repeated
/// (point, trial) records count once, as in the report's table).
pub fn confidence(records: &[TrialRecord], resamples: usize) -> Confidence {
    let groups = groups(records);
    let mut rng = SplitMix64::new(SEED);
    // Per slice, per finding: (resamples where it holds, where testable).
    let mut tally: BTreeMap<String, BTreeMap<Reading, (usize, usize)>> = BTreeMap::new();
    let mut drawn: Vec<&TrialRecord> = Vec::with_capacity(records.len());
    for _ in 0..resamples {
        drawn.clear();
        for g in &groups {
            for _ in 0..g.len() {
                drawn.push(g[pick(&mut rng, g.len())]);
            }
        }
        let table = Table::from_unique(drawn.clone(), false);
        for slice in table.slices() {
            let per = tally.entry(slice.label.clone()).or_default();
            for f in evaluate(&slice.points) {
                let alt = f.alt.as_ref().map(|r| ((f.id, true), &r.check));
                for (key, check) in std::iter::once(((f.id, false), &f.check)).chain(alt) {
                    let e = per.entry(key).or_default();
                    if check.verdict != Verdict::NotTestable {
                        e.1 += 1;
                        e.0 += usize::from(check.verdict == Verdict::Reproduced);
                    }
                }
            }
        }
    }
    let holds = tally
        .into_iter()
        .map(|(label, per)| {
            let shares = per
                .into_iter()
                .map(|(id, (hold, testable))| {
                    (id, (testable > 0).then(|| hold as f64 / testable as f64))
                })
                .collect();
            (label, shares)
        })
        .collect();
    Confidence { resamples, holds }
}

/// The distinct trials of each point, in (point, trial) order, so the
/// result does not depend on the order of the log.
fn groups(records: &[TrialRecord]) -> Vec<Vec<&TrialRecord>> {
    let mut seen = BTreeSet::new();
    let mut by_point: BTreeMap<(usize, &str), Vec<&TrialRecord>> = BTreeMap::new();
    for r in records {
        if seen.insert(r.key()) {
            by_point
                .entry((r.point_index, r.point_label.as_str()))
                .or_default()
                .push(r);
        }
    }
    by_point
        .into_values()
        .map(|mut g| {
            g.sort_by_key(|r| r.trial);
            g
        })
        .collect()
}

/// A uniform index below `n` (n ≥ 1); the modulo bias is below 2⁻⁵⁰ for
/// any trial count a run has.
fn pick(rng: &mut SplitMix64, n: usize) -> usize {
    (rng.next_u64() % n as u64) as usize
}

/// "94 %" (rounded to whole percent).
pub fn percent(share: f64) -> String {
    format!("{:.0} %", 100.0 * share)
}
