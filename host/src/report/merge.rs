//! Joining shard output folders (`physrc run --shard K/N`) into one: same
//! scenario hash required, trials de-duplicated by (point, trial) —
//! identical repeats are fine, conflicting ones are an error — and the
//! result checked against the scenario's grid for missing trials.

use crate::experiment::TrialRecord;
use crate::run::output::{Meta, META, SERIES, TRIALS};
use crate::run::series::Series;
use crate::scenario::Scenario;
use anyhow::{anyhow, bail, Context};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

pub const SCENARIO: &str = "scenario.toml";

/// One trial record and its line as read: the merge writes the line back
/// unchanged, so no number is re-printed.
#[derive(Clone)]
pub struct Entry {
    pub record: TrialRecord,
    pub line: String,
}

impl Entry {
    pub fn new(record: TrialRecord) -> Entry {
        let line = serde_json::to_string(&record).unwrap_or_default();
        Entry { record, line }
    }
}

/// One output folder, read.
pub struct Shard {
    pub dir: PathBuf,
    pub meta: Meta,
    pub scenario_text: Option<String>,
    pub records: Vec<Entry>,
    pub series: Vec<Series>,
}

/// Read the output folder `dir`.
pub fn load(dir: &Path) -> anyhow::Result<Shard> {
    let meta_path = dir.join(META);
    // Never through a link: a shard folder is not trusted (files.rs).
    let meta_text = crate::files::read_own_text(&meta_path).with_context(|| {
        format!(
            "{} is not a run's output folder (no readable {META})",
            dir.display()
        )
    })?;
    let meta: Meta = serde_json::from_str(&meta_text)
        .with_context(|| format!("{} is malformed", meta_path.display()))?;
    let scenario_text = crate::files::read_own_text(&dir.join(SCENARIO)).ok();
    let records = read_entries(&dir.join(TRIALS))?;
    let series = read_series(&dir.join(SERIES))?;
    Ok(Shard {
        dir: dir.to_path_buf(),
        meta,
        scenario_text,
        records,
        series,
    })
}

/// Every complete record of a trial log with its line, as
/// `output::read_records` reads them: a torn last line is skipped, any
/// other malformed line is an error.
fn read_entries(path: &Path) -> anyhow::Result<Vec<Entry>> {
    let text = match crate::files::read_own_text(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(vec![]),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::with_capacity(lines.len());
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<TrialRecord>(line) {
            Ok(record) => out.push(Entry {
                record,
                line: line.to_string(),
            }),
            Err(_) if i + 1 == lines.len() => {}
            Err(e) => bail!("{}:{}: not a trial record: {e}", path.display(), i + 1),
        }
    }
    Ok(out)
}

fn read_series(path: &Path) -> anyhow::Result<Vec<Series>> {
    let text = match crate::files::read_own_text(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(vec![]),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    // A torn line (a killed run) is skipped, like the trial log's.
    Ok(text
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect())
}

/// The joined folders.
pub struct Merged {
    pub meta: Meta,
    pub scenario_text: String,
    /// Sorted by (point index, trial).
    pub records: Vec<Entry>,
    pub series: Vec<Series>,
    /// Identical repeats dropped.
    pub duplicates: usize,
    /// (point label, trial) the grid expects but no folder has.
    pub missing: Vec<(String, u32)>,
    /// Records the grid does not expect (kept).
    pub extra: Vec<(String, u32)>,
    pub warnings: Vec<String>,
}

/// A record's content for comparison: everything but timings, attempts and version.
fn content(r: &TrialRecord) -> serde_json::Value {
    let mut v = serde_json::to_value(r).unwrap_or_default();
    if let Some(o) = v.as_object_mut() {
        o.remove("timings");
        o.remove("attempts");
        o.remove("physrc_version");
    }
    v
}

/// Join `shards` (at least one).
pub fn merge(shards: &[Shard]) -> anyhow::Result<Merged> {
    let first = shards
        .first()
        .ok_or_else(|| anyhow!("no folders to merge"))?;
    for s in &shards[1..] {
        if s.meta.scenario_hash != first.meta.scenario_hash {
            bail!(
                "cannot merge: {} holds scenario '{}' (hash {}) but {} holds scenario '{}' (hash {})",
                first.dir.display(),
                first.meta.scenario,
                first.meta.scenario_hash,
                s.dir.display(),
                s.meta.scenario,
                s.meta.scenario_hash
            );
        }
    }
    let mut warnings = Vec::new();
    let mut kept: BTreeMap<(String, u32), (&Entry, &Path)> = BTreeMap::new();
    let mut duplicates = 0;
    for s in shards {
        for e in &s.records {
            let r = &e.record;
            if r.scenario_hash != s.meta.scenario_hash {
                bail!(
                    "{}: the record of {} trial {} is of scenario hash {}, but the folder's {META} says {}",
                    s.dir.join(TRIALS).display(),
                    r.point_label,
                    r.trial,
                    r.scenario_hash,
                    s.meta.scenario_hash
                );
            }
            match kept.get(&r.key()) {
                // A transient failure gives way to any other record of its trial.
                Some((other, _)) if !other.record.is_final() => {
                    kept.insert(r.key(), (e, &s.dir));
                }
                Some(_) if !r.is_final() => {}
                None => {
                    kept.insert(r.key(), (e, &s.dir));
                }
                Some((other, _)) if content(&other.record) == content(r) => duplicates += 1,
                Some((_, from)) => bail!(
                    "conflicting records of {} trial {}: {} and {} differ (same scenario, different results)",
                    r.point_label,
                    r.trial,
                    from.display(),
                    s.dir.display()
                ),
            }
        }
    }
    let mut records: Vec<Entry> = kept.values().map(|(e, _)| (*e).clone()).collect();
    records.sort_by(|a, b| {
        let (a, b) = (&a.record, &b.record);
        (a.point_index, a.trial, &a.point_label).cmp(&(b.point_index, b.trial, &b.point_label))
    });

    // The scenario: the first folder's copy, checked against the hash.
    let (text, from) = shards
        .iter()
        .find_map(|s| s.scenario_text.as_ref().map(|t| (t.clone(), &s.dir)))
        .ok_or_else(|| anyhow!("none of the folders has a copy of its {SCENARIO}"))?;
    if shards
        .iter()
        .any(|s| s.scenario_text.as_ref().is_some_and(|t| t != &text))
    {
        warnings.push(format!(
            "the folders' {SCENARIO} copies differ outside the hashed content (e.g. [sweep] or name); the grid of {} is used",
            from.display()
        ));
    }
    let path = from.join(SCENARIO);
    let scenario = Scenario::parse(&path, &text).map_err(|e| anyhow!("{e}"))?;
    if scenario.hash != first.meta.scenario_hash {
        bail!(
            "{} has hash {}, but the folders' {META} say {}: the copy was overwritten by another scenario",
            path.display(),
            scenario.hash,
            first.meta.scenario_hash
        );
    }
    let points = scenario.points().map_err(|e| anyhow!("{e}"))?;
    let expected: BTreeSet<(String, u32)> = points
        .iter()
        .flat_map(|p| (0..scenario.base.sweep.trials).map(move |t| (p.label(), t)))
        .collect();
    let missing: Vec<(String, u32)> = expected
        .iter()
        .filter(|k| !kept.contains_key(*k))
        .cloned()
        .collect();
    let extra: Vec<(String, u32)> = kept
        .keys()
        .filter(|k| !expected.contains(*k))
        .cloned()
        .collect();
    if !extra.is_empty() {
        warnings.push(format!(
            "{} record(s) are not in the scenario's grid (kept), e.g. {} trial {}",
            extra.len(),
            extra[0].0,
            extra[0].1
        ));
    }

    let mut series_seen = BTreeSet::new();
    let mut series: Vec<Series> = Vec::new();
    for s in shards {
        for v in &s.series {
            if series_seen.insert((v.point_label.clone(), v.trial)) {
                series.push(v.clone());
            }
        }
    }
    series.sort_by_key(|v| v.point_index);

    Ok(Merged {
        meta: Meta {
            scenario: first.meta.scenario.clone(),
            scenario_hash: first.meta.scenario_hash.clone(),
            physrc_version: env!("CARGO_PKG_VERSION").into(),
        },
        scenario_text: text,
        records,
        series,
        duplicates,
        missing,
        extra,
        warnings,
    })
}

/// Write `m` into `out` (created if needed): meta, scenario copy, sorted
/// records, series. Each file is written to a temporary name and renamed,
/// so `out` may be one of the merged folders.
pub fn write(out: &Path, m: &Merged) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut trials = String::new();
    for e in &m.records {
        trials.push_str(&e.line);
        trials.push('\n');
    }
    let mut series = String::new();
    for v in &m.series {
        series.push_str(&serde_json::to_string(v)?);
        series.push('\n');
    }
    let files = [
        (META, serde_json::to_string_pretty(&m.meta)?),
        (SCENARIO, m.scenario_text.clone()),
        (TRIALS, trials),
        (SERIES, series),
    ];
    for (name, text) in files {
        crate::files::write_atomic(&out.join(name), text.as_bytes())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests;
