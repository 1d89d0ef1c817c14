//! Scenario files: loading and parsing (unknown keys rejected), the
//! scenario's identity (name, output folder, hash) and its located errors.
//! By job: `error` (the one-line error), `sweep` (grid points), `validate`
//! (range checks), `seeds` (content hash and trial seeds), `spec` (the
//! typed file format), `locate` (spans to keys and lines).

mod error;
mod locate;
#[doc(hidden)]
pub mod mutate;
mod seeds;
mod spec;
mod sweep;
#[cfg(test)]
mod tests;
mod validate;

pub use error::ScenarioError;
use error::{one_line, plain_serde};
pub use seeds::{fnv1a, UNHASHED};
pub use spec::*;
pub use sweep::{reads_only, Point};

use std::path::{Path, PathBuf};

/// A loaded scenario file.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub path: PathBuf,
    pub text: String,
    raw: toml::Table,
    /// The scenario as written (no sweep overrides).
    pub base: ScenarioSpec,
    /// Content hash of everything that decides results (not `output`, not `[sweep]`).
    pub hash: String,
}

impl Scenario {
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        // Regular files only, and not without end: `/dev/zero` or a FIFO is refused at once.
        let text = crate::files::read_regular_text(path, crate::files::MAX_SCENARIO_BYTES)
            .map_err(|e| ScenarioError {
                file: path.to_path_buf(),
                position: None,
                key: String::new(),
                reason: format!("cannot read the file: {e}"),
            })?;
        Scenario::parse(path, &text)
    }

    pub fn parse(path: &Path, text: &str) -> Result<Scenario, ScenarioError> {
        let syntax = |e: toml::de::Error| {
            let position = e.span().map(|s| locate::line_col(text, s.start));
            let mut reason = format!("invalid TOML: {}", one_line(e.message()));
            if let Some(line) = position
                .and_then(|(l, _)| text.lines().nth(l - 1))
                .map(str::trim)
                .filter(|l| !l.is_empty())
            {
                let line: String = line.chars().take(80).collect();
                reason.push_str(&format!(" (in `{line}`)"));
            }
            ScenarioError {
                file: path.to_path_buf(),
                position,
                key: String::new(),
                reason,
            }
        };
        let raw: toml::Table = toml::from_str(text).map_err(syntax)?;
        // Schema errors (unknown key, wrong type, missing key): serde gives
        // a span but not always the key, so find the key at the span.
        let schema = |e: toml::de::Error| ScenarioError {
            file: path.to_path_buf(),
            position: e.span().map(|s| locate::line_col(text, s.start)),
            key: e
                .span()
                // An empty span at 0, or one over the whole file, is the
                // top-level table (e.g. a missing top-level key).
                .filter(|s| !(s.start == 0 && (s.end == 0 || s.end >= text.trim_end().len())))
                .and_then(|s| locate::key_at(text, s.start))
                .unwrap_or_default(),
            reason: plain_serde(&one_line(e.message())),
        };
        let base: ScenarioSpec = toml::from_str(text).map_err(schema)?;
        let hash = seeds::content_hash(&raw);
        let scenario = Scenario {
            path: path.to_path_buf(),
            text: text.to_string(),
            raw,
            base,
            hash,
        };
        scenario.validate_name()?;
        scenario.validate_sections()?;
        scenario.validate_sweep()?;
        scenario.validate(&scenario.base, &[])?;
        Ok(scenario)
    }

    /// The scenario's name: `name`, or the file stem.
    pub fn name(&self) -> String {
        self.base.name.clone().unwrap_or_else(|| {
            self.path
                .file_stem()
                .map_or("scenario".into(), |s| s.to_string_lossy().into_owned())
        })
    }

    /// The output folder: `output`, or `runs/<name>`.
    pub fn output_dir(&self) -> PathBuf {
        match &self.base.output {
            Some(dir) => PathBuf::from(dir),
            None => PathBuf::from("runs").join(self.name()),
        }
    }

    /// The folder plugin paths and the plugin search path start from.
    pub fn dir(&self) -> PathBuf {
        match self.path.parent() {
            Some(dir) if !dir.as_os_str().is_empty() => dir.to_path_buf(),
            _ => PathBuf::from("."),
        }
    }

    /// An error at a key of this file.
    pub fn error(&self, key: &str, reason: impl Into<String>) -> ScenarioError {
        let mut path: Vec<&str> = key.split('.').collect();
        // A grid axis is one quoted key holding dots: `"timing.tau" = [...]`,
        // optionally followed by an element index.
        if let Some(rest) = key.strip_prefix("sweep.grid.") {
            let (axis, element) = match rest.rsplit_once('.') {
                Some((axis, i))
                    if i.parse::<usize>().is_ok() && self.base.sweep.grid.contains_key(axis) =>
                {
                    (axis, Some(i))
                }
                _ => (rest, None),
            };
            path = vec!["sweep", "grid", axis];
            path.extend(element);
        }
        ScenarioError {
            file: self.path.clone(),
            position: locate::locate(&self.text, &path),
            key: key.to_string(),
            reason: reason.into(),
        }
    }

    /// Where an error about `key` belongs: the grid value that set it if
    /// `overrides` (a point's values) set it, else the key itself.
    pub fn override_key(&self, key: &str, overrides: &[(String, toml::Value)]) -> String {
        match overrides.iter().find(|(k, _)| k == key) {
            Some((k, value)) => {
                let index = self
                    .base
                    .sweep
                    .grid
                    .get(k)
                    .and_then(|options| options.iter().position(|v| v == value));
                match index {
                    Some(i) => format!("sweep.grid.{key}.{i}"),
                    None => format!("sweep.grid.{key}"),
                }
            }
            None => key.to_string(),
        }
    }
}

/// Largest trial count per point.
pub const MAX_TRIALS: u32 = 100_000;
/// Largest number of grid points.
pub const MAX_POINTS: usize = 100_000;
/// Largest number of trials in one scenario (points × trials).
pub const MAX_TOTAL_TRIALS: usize = 10_000_000;
/// Largest run length in steps (memory for nodes grows with it).
pub const MAX_STEPS: usize = 1_000_000;
