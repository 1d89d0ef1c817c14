//! Scenario files: parsing (unknown keys rejected), validation with
//! file:line:column errors, sweep expansion into grid points, and the seed
//! of every trial.

mod locate;
mod spec;

pub use spec::*;

use std::fmt;
use std::path::{Path, PathBuf};

/// A problem with a scenario file, pointing at the text.
#[derive(Debug, Clone)]
pub struct ScenarioError {
    pub file: PathBuf,
    pub position: Option<(usize, usize)>,
    /// Dotted key path, empty for syntax errors.
    pub key: String,
    pub reason: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((line, col)) = self.position {
            write!(f, ":{line}:{col}")?;
        }
        if !self.key.is_empty() {
            write!(f, ": key '{}'", self.key)?;
        }
        write!(f, ": {}", self.reason)
    }
}

impl std::error::Error for ScenarioError {}

/// One point of the sweep grid: the overrides and the resulting spec.
#[derive(Debug, Clone)]
pub struct Point {
    pub index: usize,
    /// (dotted key, value) per grid axis, in axis order.
    pub values: Vec<(String, toml::Value)>,
    pub spec: ScenarioSpec,
}

impl Point {
    /// Stable text naming the point, e.g. `drive.amplitude=6,timing.tau=1`
    /// (or `base` without a grid); also the seed input.
    pub fn label(&self) -> String {
        if self.values.is_empty() {
            return "base".into();
        }
        self.values
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(",")
    }
}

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
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            file: path.to_path_buf(),
            position: None,
            key: String::new(),
            reason: format!("cannot read the file: {e}"),
        })?;
        Scenario::parse(path, &text)
    }

    pub fn parse(path: &Path, text: &str) -> Result<Scenario, ScenarioError> {
        let syntax = |e: toml::de::Error| ScenarioError {
            file: path.to_path_buf(),
            position: e.span().map(|s| locate::line_col(text, s.start)),
            key: String::new(),
            reason: e.message().trim().to_string(),
        };
        let raw: toml::Table = toml::from_str(text).map_err(syntax)?;
        let base: ScenarioSpec = toml::from_str(text).map_err(syntax)?;
        let mut hashed = raw.clone();
        hashed.remove("output");
        hashed.remove("sweep");
        hashed.remove("name");
        hashed.remove("description");
        hashed.remove("run");
        hashed.remove("dump");
        let hash = format!(
            "{:016x}",
            fnv1a(
                serde_json::to_string(&hashed)
                    .unwrap_or_default()
                    .as_bytes()
            )
        );
        let scenario = Scenario {
            path: path.to_path_buf(),
            text: text.to_string(),
            raw,
            base,
            hash,
        };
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
        self.path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default()
    }

    /// An error at a key of this file.
    pub fn error(&self, key: &str, reason: impl Into<String>) -> ScenarioError {
        let path: Vec<&str> = key.split('.').collect();
        ScenarioError {
            file: self.path.clone(),
            position: locate::locate(&self.text, &path),
            key: key.to_string(),
            reason: reason.into(),
        }
    }

    /// Every grid point, in a fixed order (axes sorted by key, values as listed).
    pub fn points(&self) -> Result<Vec<Point>, ScenarioError> {
        let axes: Vec<(&String, &Vec<toml::Value>)> = self.base.sweep.grid.iter().collect();
        let count: usize = axes.iter().map(|(_, v)| v.len()).product();
        let mut points = Vec::with_capacity(count);
        for index in 0..count {
            let mut rest = index;
            let mut values = Vec::with_capacity(axes.len());
            // Last axis varies fastest.
            for (key, options) in axes.iter().rev() {
                values.push(((*key).clone(), options[rest % options.len()].clone()));
                rest /= options.len();
            }
            values.reverse();
            let mut table = self.raw.clone();
            for (key, value) in &values {
                set_path(&mut table, key, value.clone())
                    .map_err(|r| self.error(&format!("sweep.grid.{key}"), r))?;
            }
            let spec: ScenarioSpec =
                toml::Value::Table(table)
                    .try_into()
                    .map_err(|e: toml::de::Error| {
                        self.error(
                            "sweep.grid",
                            format!("a grid value does not fit: {}", e.message()),
                        )
                    })?;
            let key_label = values
                .iter()
                .map(|(k, v)| format!("{k}={v}"))
                .collect::<Vec<_>>()
                .join(", ");
            self.validate(&spec, &values).map_err(|mut e| {
                e.reason = format!("{} (at grid point {key_label})", e.reason);
                e
            })?;
            points.push(Point {
                index,
                values,
                spec,
            });
        }
        Ok(points)
    }

    fn validate_sweep(&self) -> Result<(), ScenarioError> {
        let sweep = &self.base.sweep;
        if sweep.trials == 0 {
            return Err(self.error("sweep.trials", "must be at least 1"));
        }
        if sweep.trials > MAX_TRIALS {
            return Err(self.error(
                "sweep.trials",
                format!(
                    "at most {MAX_TRIALS} trials per point, got {}",
                    sweep.trials
                ),
            ));
        }
        for (key, values) in &sweep.grid {
            let at = format!("sweep.grid.{key}");
            if values.is_empty() {
                return Err(self.error(&at, "lists no values"));
            }
            if key.starts_with("sweep") || key == "seed" || key == "output" {
                return Err(self.error(&at, "this key cannot be swept"));
            }
            if get_path(&self.raw, key).is_none() && !key.contains(".parameters.") {
                return Err(self.error(&at, format!("'{key}' is not a key of this scenario")));
            }
        }
        Ok(())
    }

    /// Range checks that serde cannot express. `overrides` are the grid
    /// values in force; errors in them point at the sweep entry.
    fn validate(
        &self,
        spec: &ScenarioSpec,
        overrides: &[(String, toml::Value)],
    ) -> Result<(), ScenarioError> {
        let at = |key: &str| {
            if overrides.iter().any(|(k, _)| k == key) {
                format!("sweep.grid.{key}")
            } else {
                key.to_string()
            }
        };
        let err = |key: &str, reason: String| Err(self.error(&at(key), reason));
        if !(spec.timing.tau.is_finite() && spec.timing.tau > 0.0) {
            return err(
                "timing.tau",
                format!("the hold time must be > 0 s, got {}", spec.timing.tau),
            );
        }
        if spec.timing.samples_per_step == 0 {
            return err("timing.samples_per_step", "must be at least 1".into());
        }
        if !(spec.drive.amplitude.is_finite() && spec.drive.amplitude >= 0.0) {
            return err(
                "drive.amplitude",
                format!("must be >= 0, got {}", spec.drive.amplitude),
            );
        }
        if !spec.drive.offset.is_finite() {
            return err("drive.offset", "must be finite".into());
        }
        if !(spec.drive.unit.is_finite() && spec.drive.unit != 0.0) {
            return err(
                "drive.unit",
                format!("must be finite and nonzero, got {}", spec.drive.unit),
            );
        }
        if spec.drive.inputs.is_empty() {
            return err(
                "drive.inputs",
                "name at least one model input to drive".into(),
            );
        }
        if spec.readout.nodes.is_empty() {
            return err(
                "readout.nodes",
                "name at least one model output to read".into(),
            );
        }
        match &spec.readout.lambda {
            toml::Value::String(s) if s == "auto" => {}
            toml::Value::Float(x) if x.is_finite() && *x >= 0.0 => {}
            toml::Value::Integer(x) if *x >= 0 => {}
            other => {
                return err(
                    "readout.lambda",
                    format!("must be a number >= 0 or \"auto\", got {other}"),
                )
            }
        }
        let p = &spec.phases;
        if p.train == 0 || p.eval == 0 {
            return err(
                "phases",
                format!(
                    "train and eval must be at least 1 step (train = {}, eval = {})",
                    p.train, p.eval
                ),
            );
        }
        if spec.readout.folds < 2 || spec.readout.folds > p.train {
            return err(
                "readout.folds",
                format!(
                    "must be between 2 and the training length {}, got {}",
                    p.train, spec.readout.folds
                ),
            );
        }
        if p.total() > MAX_STEPS {
            return err(
                "phases",
                format!(
                    "washout + train + eval = {} exceeds {MAX_STEPS} steps",
                    p.total()
                ),
            );
        }
        if spec.tasks.is_empty() {
            return err("task", "define at least one [[task]]".into());
        }
        for (i, task) in spec.tasks.iter().enumerate() {
            if let Some(grid) = task.capacity {
                if grid.degrees == 0 || grid.delays == 0 {
                    return err(
                        &format!("task.{i}.capacity"),
                        "degrees and delays must be at least 1".into(),
                    );
                }
            }
        }
        if let Some(which) = &spec.dump.which {
            if which != "first" && which != "all" {
                return err(
                    "dump.which",
                    format!("must be \"first\" or \"all\", got \"{which}\""),
                );
            }
        }
        Ok(())
    }

    /// The seed of trial `trial` at `point`: a function of the scenario
    /// seed, the point's values and the trial index only, so it does not
    /// depend on thread count, order, sharding or resumption.
    pub fn trial_seed(&self, point: &Point, trial: u32) -> u64 {
        let mut h = fnv1a(point.label().as_bytes()) ^ self.base.seed.rotate_left(17);
        h ^= (trial as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        physrc_prng::splitmix64(&mut h)
    }
}

/// Largest trial count per point.
pub const MAX_TRIALS: u32 = 100_000;
/// Largest run length in steps (memory for nodes grows with it).
pub const MAX_STEPS: usize = 1_000_000;

/// FNV-1a, 64 bit: a stable content hash (not for security).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn get_path<'a>(table: &'a toml::Table, key: &str) -> Option<&'a toml::Value> {
    let mut parts = key.split('.');
    let mut value = table.get(parts.next()?)?;
    for part in parts {
        value = match value {
            toml::Value::Table(t) => t.get(part)?,
            toml::Value::Array(a) => a.get(part.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(value)
}

/// Set the value at a dotted path, creating missing tables below existing
/// ones (so a sweep may set a plugin parameter left at its default).
fn set_path(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    let (last, parents) = parts.split_last().ok_or("empty key")?;
    let mut current = table;
    for (depth, part) in parents.iter().enumerate() {
        let next = current
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        current = match next {
            toml::Value::Table(t) => t,
            toml::Value::Array(a) => {
                let i: usize = parts[depth + 1].parse().map_err(|_| {
                    format!(
                        "'{}' indexes an array; use a number",
                        parts[..=depth + 1].join(".")
                    )
                })?;
                // Arrays of tables: descend into element i, then continue after it.
                let element = a.get_mut(i).ok_or(format!(
                    "'{}' has no element {i}",
                    parts[..=depth].join(".")
                ))?;
                let rest = parts[depth + 2..].join(".");
                return match element {
                    toml::Value::Table(t) if !rest.is_empty() => set_path(t, &rest, value),
                    _ => Err(format!("'{key}' does not name a table value")),
                };
            }
            _ => return Err(format!("'{}' is not a table", parts[..=depth].join("."))),
        };
    }
    current.insert(last.to_string(), value);
    Ok(())
}
