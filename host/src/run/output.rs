//! The output folder of a scenario run: `scenario.toml` (a copy of what was
//! run), `meta.json` (content hash, version), `trials.jsonl` (one record per
//! finished trial, appended and flushed as each finishes), `series.jsonl`
//! (short time series for figures). Appending is the only write, so a
//! killed run loses at most the trials in flight.

use crate::experiment::TrialRecord;
use crate::scenario::Scenario;
use anyhow::{bail, Context};
use std::collections::BTreeSet;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

pub const TRIALS: &str = "trials.jsonl";
pub const SERIES: &str = "series.jsonl";
pub const META: &str = "meta.json";

#[derive(serde::Serialize, serde::Deserialize)]
pub struct Meta {
    pub scenario: String,
    pub scenario_hash: String,
    pub physrc_version: String,
}

/// An output folder opened for appending.
pub struct OutputDir {
    pub path: PathBuf,
    trials: File,
    series: File,
}

impl OutputDir {
    /// Create or reopen `path` for `scenario`. A folder holding results of
    /// a different scenario (by content hash) is refused unless `force`.
    pub fn open(path: &Path, scenario: &Scenario, force: bool) -> anyhow::Result<OutputDir> {
        std::fs::create_dir_all(path)
            .with_context(|| format!("cannot create output folder {}", path.display()))?;
        let meta_path = path.join(META);
        if meta_path.exists() {
            let text = std::fs::read_to_string(&meta_path)?;
            let meta: Meta = serde_json::from_str(&text)
                .with_context(|| format!("{} is malformed", meta_path.display()))?;
            if meta.scenario_hash != scenario.hash && !force {
                bail!(
                    "{} holds results of another scenario ('{}', hash {}; this one is '{}', hash {}). \
                     Use another output folder, or --force to append anyway.",
                    path.display(),
                    meta.scenario,
                    meta.scenario_hash,
                    scenario.name(),
                    scenario.hash
                );
            }
        } else {
            let meta = Meta {
                scenario: scenario.name(),
                scenario_hash: scenario.hash.clone(),
                physrc_version: env!("CARGO_PKG_VERSION").into(),
            };
            std::fs::write(&meta_path, serde_json::to_string_pretty(&meta)?)?;
        }
        std::fs::write(path.join("scenario.toml"), &scenario.text)?;
        let append = |name: &str| {
            OpenOptions::new()
                .create(true)
                .append(true)
                .open(path.join(name))
                .with_context(|| format!("cannot open {}", path.join(name).display()))
        };
        Ok(OutputDir {
            path: path.to_path_buf(),
            trials: append(TRIALS)?,
            series: append(SERIES)?,
        })
    }

    /// Append one record as one line and flush it to disk.
    pub fn append(&mut self, record: &TrialRecord) -> anyhow::Result<()> {
        let mut line = serde_json::to_string(record)?;
        line.push('\n');
        self.trials.write_all(line.as_bytes())?;
        self.trials.sync_data()?;
        Ok(())
    }

    pub fn append_series(&mut self, value: &serde_json::Value) -> anyhow::Result<()> {
        let mut line = serde_json::to_string(value)?;
        line.push('\n');
        self.series.write_all(line.as_bytes())?;
        self.series.flush()?;
        Ok(())
    }
}

/// Read every complete record of a trial log. A torn last line (a run
/// killed mid-write) is skipped; any other malformed line is an error.
pub fn read_records(path: &Path) -> anyhow::Result<Vec<TrialRecord>> {
    let file = match File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    let lines: Vec<String> = BufReader::new(file).lines().collect::<Result<_, _>>()?;
    let mut records = Vec::with_capacity(lines.len());
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<TrialRecord>(line) {
            Ok(r) => records.push(r),
            Err(_) if i + 1 == lines.len() => {}
            Err(e) => bail!("{}:{}: not a trial record: {e}", path.display(), i + 1),
        }
    }
    Ok(records)
}

/// Keys of the trials a log already holds (ok or failed: both are final).
pub fn finished(records: &[TrialRecord]) -> BTreeSet<(String, u32)> {
    records.iter().map(TrialRecord::key).collect()
}
