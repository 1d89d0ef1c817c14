//! The output folder of a scenario run: `scenario.toml` (a copy of what was
//! run), `meta.json` (content hash, version), `trials.jsonl` (one record per
//! finished trial, appended and flushed as each finishes), `series.jsonl`
//! (short time series for figures), `.physrc.lock` (see [`super::lock`]).
//! Appending is the only write, so a killed run loses at most the trials in
//! flight.
//!
//! The folder is not trusted (docs/user-guide.md, "Security"): its files are opened
//! without following links and replaced only when regular
//! ([`crate::files`]); each record is appended whole or not at all; a line
//! of the log that is not a record (cut short, glued to another, added by
//! hand) is moved to [`QUARANTINE`] with a warning, so it cannot make the
//! folder unusable.

use super::lock::FolderLock;
use crate::experiment::TrialRecord;
use crate::scenario::Scenario;
use anyhow::{bail, Context};
use std::collections::BTreeSet;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

pub const TRIALS: &str = "trials.jsonl";
pub const SERIES: &str = "series.jsonl";
pub const META: &str = "meta.json";
/// Where unreadable lines of the trial log are kept.
pub const QUARANTINE: &str = "trials.quarantine.jsonl";
/// The largest `meta.json` read.
const MAX_META_BYTES: u64 = 1 << 20;

#[derive(serde::Serialize, serde::Deserialize)]
pub struct Meta {
    pub scenario: String,
    pub scenario_hash: String,
    pub physrc_version: String,
}

/// An output folder opened for appending, locked while open.
pub struct OutputDir {
    pub path: PathBuf,
    trials: File,
    series: File,
    lock: FolderLock,
}

impl OutputDir {
    /// Create or reopen `path` for `scenario`. A folder holding results of
    /// a different scenario (by content hash) is refused unless `force`;
    /// with `force` its files are first moved to `previous-<hash>/` inside
    /// it, so the folder always holds one scenario and nothing is deleted.
    pub fn open(path: &Path, scenario: &Scenario, force: bool) -> anyhow::Result<OutputDir> {
        std::fs::create_dir_all(path)
            .with_context(|| format!("cannot create output folder {}", path.display()))?;
        let lock = FolderLock::acquire(path, "run")?;
        if let Some((name, hash)) = existing_scenario(path)? {
            if hash != scenario.hash {
                if !force {
                    bail!(
                        "{} holds results of another scenario ('{name}', hash {hash}; this one is \
                         '{}', hash {}). Use another output folder, or --force to move those \
                         results to {}/previous-{hash}/ and start afresh.",
                        path.display(),
                        scenario.name(),
                        scenario.hash,
                        path.display(),
                    );
                }
                let moved = archive(path, &hash)?;
                crate::say!(
                    "--force: moved the results of '{name}' (hash {hash}) to {}",
                    moved.display()
                );
            }
        }
        let meta_path = path.join(META);
        if std::fs::symlink_metadata(&meta_path).is_err() {
            let meta = Meta {
                scenario: scenario.name(),
                scenario_hash: scenario.hash.clone(),
                physrc_version: env!("CARGO_PKG_VERSION").into(),
            };
            write_atomic(&meta_path, serde_json::to_string_pretty(&meta)?.as_bytes())?;
        }
        write_atomic(&path.join("scenario.toml"), scenario.text.as_bytes())?;
        let append = |name: &str| -> anyhow::Result<File> {
            let file = path.join(name);
            let side = (name == TRIALS).then(|| path.join(QUARANTINE));
            repair_torn_tail(&file, side.as_deref())?;
            if name == TRIALS {
                quarantine(path)?;
            }
            crate::files::open_rw(&file, true, true)
                .with_context(|| format!("cannot open {}", file.display()))
        };
        Ok(OutputDir {
            path: path.to_path_buf(),
            trials: append(TRIALS)?,
            series: append(SERIES)?,
            lock,
        })
    }

    /// Close the files but keep the folder locked, for writers that follow
    /// the run (its report).
    pub fn into_lock(self) -> FolderLock {
        self.lock
    }

    /// Append one record as one whole line (or nothing) and flush it to disk.
    pub fn append(&mut self, record: &TrialRecord) -> anyhow::Result<()> {
        let mut line = serde_json::to_string(record)?;
        line.push('\n');
        crate::files::append_line(&mut self.trials, line.as_bytes())
            .with_context(|| format!("cannot append to {}", self.path.join(TRIALS).display()))
    }

    pub fn append_series(&mut self, value: &super::series::Series) -> anyhow::Result<()> {
        let mut line = serde_json::to_string(value)?;
        line.push('\n');
        crate::files::append_line(&mut self.series, line.as_bytes())
            .with_context(|| format!("cannot append to {}", self.path.join(SERIES).display()))
    }
}

/// What a run of `scenario` would find in `dir`, in words: a new folder,
/// trials of this scenario to resume from, or another scenario's results
/// (which `run` refuses without `--force`). Reads only.
pub fn status(dir: &Path, scenario: &Scenario) -> anyhow::Result<String> {
    if std::fs::symlink_metadata(dir).is_err() {
        return Ok("new (created by the run)".into());
    }
    Ok(match existing_scenario(dir)? {
        None => "holds no results; the run starts afresh".into(),
        Some((name, hash)) if hash != scenario.hash => format!(
            "holds results of another scenario ('{name}', hash {hash}): `physrc run` refuses              it without --force"
        ),
        Some(_) => {
            let done = finished(&read_log(dir)?).len();
            format!("holds {done} finished trial(s) of this scenario; the run resumes after them")
        }
    })
}

/// The (name, hash) of the scenario whose results `dir` holds: from
/// `meta.json`, or else from the first record of the trial log (a folder
/// whose meta file was deleted); None for a new folder.
fn existing_scenario(dir: &Path) -> anyhow::Result<Option<(String, String)>> {
    let meta_path = dir.join(META);
    if std::fs::symlink_metadata(&meta_path).is_ok() {
        let text = crate::files::read_own(&meta_path, MAX_META_BYTES)
            .with_context(|| format!("cannot read {}", meta_path.display()))?;
        let meta: Meta = serde_json::from_slice(&text).with_context(|| {
            format!(
                "{} is malformed (delete it to have it rewritten)",
                meta_path.display()
            )
        })?;
        return Ok(Some((meta.scenario, meta.scenario_hash)));
    }
    Ok(read_lines(&dir.join(TRIALS))?
        .0
        .into_iter()
        .next()
        .map(|(_, r)| (r.scenario, r.scenario_hash)))
}

/// Move every file a run writes into `dir/previous-<hash>[-n]/`.
fn archive(dir: &Path, hash: &str) -> anyhow::Result<PathBuf> {
    let mut target = dir.join(format!("previous-{hash}"));
    let mut n = 1;
    while target.exists() {
        n += 1;
        target = dir.join(format!("previous-{hash}-{n}"));
    }
    std::fs::create_dir(&target).with_context(|| format!("cannot create {}", target.display()))?;
    let names = [
        META,
        TRIALS,
        QUARANTINE,
        SERIES,
        "scenario.toml",
        "summary.csv",
        "report.md",
        "figures",
        "dumps",
    ];
    for name in names {
        let from = dir.join(name);
        if from.exists() {
            std::fs::rename(&from, target.join(name)).with_context(|| {
                format!("cannot move {} to {}", from.display(), target.display())
            })?;
        }
    }
    Ok(target)
}

/// Write a whole file so a reader never sees half of it (temp + rename).
fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    Ok(crate::files::write_atomic(path, bytes)?)
}

/// A run killed while appending can leave a last line without its newline.
/// Appending after it would glue the next record onto it, so complete the
/// line if it holds valid JSON, and cut it off otherwise (that trial simply
/// runs again), keeping the cut bytes in `side` when given.
fn repair_torn_tail(path: &Path, side: Option<&Path>) -> anyhow::Result<()> {
    let mut file = match crate::files::open_rw(path, false, false) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(e).with_context(|| format!("cannot open {}", path.display())),
    };
    let mut bytes = Vec::new();
    file.read_to_end(&mut bytes)
        .with_context(|| format!("cannot read {}", path.display()))?;
    if bytes.is_empty() || bytes.ends_with(b"\n") {
        return Ok(());
    }
    let start = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if serde_json::from_slice::<serde_json::Value>(&bytes[start..]).is_ok() {
        file.seek(SeekFrom::End(0))?;
        file.write_all(b"\n")?;
    } else {
        if let Some(side) = side {
            let mut kept = crate::files::open_rw(side, true, true)
                .with_context(|| format!("cannot open {}", side.display()))?;
            let mut line = bytes[start..].to_vec();
            line.push(b'\n');
            crate::files::append_line(&mut kept, &line)
                .with_context(|| format!("cannot append to {}", side.display()))?;
        }
        file.set_len(start as u64)?;
        crate::say!(
            "note: dropped an incomplete last line of {} (left by a killed run){}",
            path.display(),
            side.map_or(String::new(), |s| format!("; kept it in {}", s.display()))
        );
    }
    file.sync_data()?;
    Ok(())
}

/// Move every line of the trial log of `dir` that is not a trial record
/// into [`QUARANTINE`] (appended there first, so a crash loses nothing),
/// rewrite the log without them, and say so. Their trials run again.
fn quarantine(dir: &Path) -> anyhow::Result<()> {
    let path = dir.join(TRIALS);
    let (_, bad, _) = read_lines(&path)?;
    if bad.is_empty() {
        return Ok(());
    }
    let bytes = crate::files::read_own(&path, u64::MAX)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let side = dir.join(QUARANTINE);
    let mut kept = crate::files::open_rw(&side, true, true)
        .with_context(|| format!("cannot open {}", side.display()))?;
    let mut good = Vec::with_capacity(bytes.len());
    let mut numbers = Vec::new();
    for (i, line) in bytes.split_inclusive(|&b| b == b'\n').enumerate() {
        if bad.contains(&(i + 1)) {
            let mut line = line.to_vec();
            if !line.ends_with(b"\n") {
                line.push(b'\n');
            }
            crate::files::append_line(&mut kept, &line)
                .with_context(|| format!("cannot append to {}", side.display()))?;
            numbers.push((i + 1).to_string());
        } else {
            good.extend_from_slice(line);
        }
    }
    crate::files::write_atomic(&path, &good)?;
    crate::say!(
        "warning: {}: line(s) {} are not trial records (cut short, glued together or added by \
         hand); moved them to {} and kept the rest; their trials run again",
        path.display(),
        numbers.join(", "),
        side.display()
    );
    Ok(())
}

/// Read every complete record of a trial log. A torn last line (a run
/// killed mid-write) is skipped; any other malformed line is an error.
pub fn read_records(path: &Path) -> anyhow::Result<Vec<TrialRecord>> {
    Ok(read_numbered(path)?.into_iter().map(|(_, r)| r).collect())
}

/// The records with their 1-based line numbers.
fn read_numbered(path: &Path) -> anyhow::Result<Vec<(usize, TrialRecord)>> {
    let (records, bad, lines) = read_lines(path)?;
    match bad.iter().find(|&&n| n != lines) {
        Some(&n) => {
            let line = crate::files::read_own(path, u64::MAX)
                .ok()
                .and_then(|b| b.split(|&c| c == b'\n').nth(n - 1).map(<[u8]>::to_vec))
                .unwrap_or_default();
            let e = serde_json::from_slice::<TrialRecord>(&line)
                .err()
                .map_or("unreadable".to_string(), |e| e.to_string());
            bail!("{}:{n}: not a trial record: {e}", path.display())
        }
        None => Ok(records),
    }
}

/// The records of a log with their 1-based line numbers, the numbers of
/// the non-empty lines that are not records, and the number of lines.
type Lines = (Vec<(usize, TrialRecord)>, Vec<usize>, usize);

fn read_lines(path: &Path) -> anyhow::Result<Lines> {
    let bytes = match crate::files::read_own(path, u64::MAX) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Ok((Vec::new(), Vec::new(), 0))
        }
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    let lines: Vec<&[u8]> = bytes.split_inclusive(|&b| b == b'\n').collect();
    let mut records = Vec::with_capacity(lines.len());
    let mut bad = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        if line.trim_ascii().is_empty() {
            continue;
        }
        match serde_json::from_slice::<TrialRecord>(line) {
            Ok(r) => records.push((i + 1, r)),
            Err(_) => bad.push(i + 1),
        }
    }
    Ok((records, bad, lines.len()))
}

/// Read the trial log of the output folder `dir`, refusing it if any
/// record is of another scenario than the folder's (`meta.json`, or else
/// the first record): such a log mixes two runs and no report of it is
/// right. Transient failures that a later record of the same trial
/// replaces are dropped (see [`settle`]).
pub fn read_log(dir: &Path) -> anyhow::Result<Vec<TrialRecord>> {
    let path = dir.join(TRIALS);
    // Every caller holds the folder lock, so the log can be cleaned here.
    repair_torn_tail(&path, Some(&dir.join(QUARANTINE)))?;
    quarantine(dir)?;
    let records = read_numbered(&path)?;
    if let Some((name, hash)) = existing_scenario(dir)? {
        check_hashes(&path, &records, &name, &hash)?;
    }
    Ok(settle(records.into_iter().map(|(_, r)| r).collect()))
}

/// The located error for the first record not of scenario `hash`.
fn check_hashes(
    path: &Path,
    records: &[(usize, TrialRecord)],
    name: &str,
    hash: &str,
) -> anyhow::Result<()> {
    if let Some((line, r)) = records.iter().find(|(_, r)| r.scenario_hash != hash) {
        bail!(
            "{}:{line}: a record of scenario '{}' (hash {}), but the folder holds '{name}' \
             (hash {hash}, {META}): the log mixes two scenarios; move the foreign lines out \
             or run into another folder",
            path.display(),
            r.scenario,
            r.scenario_hash,
        );
    }
    Ok(())
}

/// The log as its final word per trial: a transient failure is dropped
/// when a later record of the same trial exists; of several transient
/// failures of a trial still to be retried, the last one stays. Order is
/// kept otherwise.
pub fn settle(records: Vec<TrialRecord>) -> Vec<TrialRecord> {
    let settled: BTreeSet<(String, u32)> = finished(&records);
    let mut last_transient = std::collections::BTreeMap::new();
    for (i, r) in records.iter().enumerate().filter(|(_, r)| !r.is_final()) {
        last_transient.insert(r.key(), i);
    }
    records
        .into_iter()
        .enumerate()
        .filter(|(i, r)| {
            r.is_final() || (!settled.contains(&r.key()) && last_transient.get(&r.key()) == Some(i))
        })
        .map(|(_, r)| r)
        .collect()
}

/// Keys of the trials a log holds for good (ok, or failed for a reason of
/// their own); transient failures are not among them, so they run again.
pub fn finished(records: &[TrialRecord]) -> BTreeSet<(String, u32)> {
    records
        .iter()
        .filter(|r| r.is_final())
        .map(TrialRecord::key)
        .collect()
}

/// How many times each trial was attempted, by the log.
pub fn attempts(records: &[TrialRecord]) -> std::collections::BTreeMap<(String, u32), u32> {
    let mut n = std::collections::BTreeMap::new();
    for r in records {
        let a = n.entry(r.key()).or_insert(0);
        *a = (*a).max(r.attempts);
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("physrc-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_torn_last_line_is_cut_and_a_complete_one_is_ended() {
        let dir = scratch("torn");
        let file = dir.join("log.jsonl");
        std::fs::write(&file, "{\"a\":1}\n{\"b\":").unwrap();
        repair_torn_tail(&file, None).unwrap();
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "{\"a\":1}\n");
        std::fs::write(&file, "{\"a\":1}\n{\"b\":2}").unwrap();
        repair_torn_tail(&file, None).unwrap();
        assert_eq!(
            std::fs::read_to_string(&file).unwrap(),
            "{\"a\":1}\n{\"b\":2}\n"
        );
        std::fs::write(&file, "{\"a").unwrap();
        repair_torn_tail(&file, None).unwrap();
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "");
        repair_torn_tail(&dir.join("missing.jsonl"), None).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn archiving_moves_every_run_file_and_keeps_earlier_archives() {
        let dir = scratch("archive");
        for name in [
            META,
            TRIALS,
            QUARANTINE,
            SERIES,
            "scenario.toml",
            "report.md",
        ] {
            std::fs::write(dir.join(name), name).unwrap();
        }
        std::fs::create_dir(dir.join("figures")).unwrap();
        let first = archive(&dir, "abc").unwrap();
        assert_eq!(first, dir.join("previous-abc"));
        assert_eq!(std::fs::read_to_string(first.join(TRIALS)).unwrap(), TRIALS);
        assert!(first.join("figures").is_dir() && !dir.join(TRIALS).exists());
        assert!(first.join(QUARANTINE).is_file() && !dir.join(QUARANTINE).exists());
        std::fs::write(dir.join(TRIALS), "again").unwrap();
        assert_eq!(archive(&dir, "abc").unwrap(), dir.join("previous-abc-2"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
