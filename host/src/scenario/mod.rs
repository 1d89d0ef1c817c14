//! Scenario files: parsing (unknown keys rejected), validation with
//! file:line:column errors, sweep expansion into grid points, and the seed
//! of every trial.

mod locate;
#[doc(hidden)]
pub mod mutate;
mod spec;
#[cfg(test)]
mod tests;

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

    /// Every grid point, in a fixed order (axes sorted by key, values as listed).
    pub fn points(&self) -> Result<Vec<Point>, ScenarioError> {
        let axes: Vec<(&String, &Vec<toml::Value>)> = self.base.sweep.grid.iter().collect();
        let count = self.point_count()?;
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
            let spec: ScenarioSpec = match toml::Value::Table(table).try_into() {
                Ok(spec) => spec,
                Err(e) => return Err(self.grid_type_error(&e)),
            };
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

    /// A grid value of the wrong type: find which one, for the message.
    fn grid_type_error(&self, error: &toml::de::Error) -> ScenarioError {
        for (axis, options) in &self.base.sweep.grid {
            for (i, value) in options.iter().enumerate() {
                let mut table = self.raw.clone();
                let fits = set_path(&mut table, axis, value.clone()).is_ok()
                    && toml::Value::Table(table).try_into::<ScenarioSpec>().is_ok();
                if !fits {
                    return self.error(
                        &format!("sweep.grid.{axis}.{i}"),
                        format!(
                            "{value} does not fit '{axis}': {}",
                            plain_serde(&one_line(error.message()))
                        ),
                    );
                }
            }
        }
        self.error(
            "sweep.grid",
            format!(
                "the grid values do not fit together: {}",
                plain_serde(&one_line(error.message()))
            ),
        )
    }

    /// Points of the grid, within [`MAX_POINTS`] and [`MAX_TOTAL_TRIALS`].
    pub fn point_count(&self) -> Result<usize, ScenarioError> {
        let sweep = &self.base.sweep;
        let count = sweep
            .grid
            .values()
            .try_fold(1usize, |n, v| n.checked_mul(v.len()))
            .filter(|&n| n <= MAX_POINTS)
            .ok_or_else(|| {
                let sizes: Vec<String> = sweep.grid.values().map(|v| v.len().to_string()).collect();
                self.error(
                    "sweep.grid",
                    format!(
                        "the grid has {} points; at most {MAX_POINTS}",
                        sizes.join(" × ")
                    ),
                )
            })?;
        if count.saturating_mul(sweep.trials as usize) > MAX_TOTAL_TRIALS {
            return Err(self.error(
                "sweep.trials",
                format!(
                    "{count} points × {} trials = {} trials; at most {MAX_TOTAL_TRIALS} in one scenario",
                    sweep.trials,
                    count.saturating_mul(sweep.trials as usize)
                ),
            ));
        }
        Ok(count)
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
        self.point_count()?;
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
        let at = |key: &str| self.override_key(key, overrides);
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
        let peak = spec.drive.offset + spec.drive.amplitude * spec.drive.unit;
        if !peak.is_finite() {
            return err(
                "drive.amplitude",
                format!(
                    "offset + amplitude × unit = {} + {} × {} overflows",
                    spec.drive.offset, spec.drive.amplitude, spec.drive.unit
                ),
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
                if p.train == 0 {
                    "phases.train"
                } else {
                    "phases.eval"
                },
                format!(
                    "train and eval must be at least 1 step (train = {}, eval = {})",
                    p.train, p.eval
                ),
            );
        }
        let auto = matches!(&spec.readout.lambda, toml::Value::String(_));
        if auto && (spec.readout.folds < 2 || spec.readout.folds > p.train) {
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
        if let Some(capacity) = &spec.capacity {
            if let Err((key, reason)) = capacity.validate(p.washout) {
                return err(&format!("capacity.{key}"), reason);
            }
        }
        if let Some(limit) = spec.run.trial_timeout {
            if !(limit.is_finite() && limit > 0.0) {
                return err(
                    "run.trial_timeout",
                    format!("must be a number of seconds > 0, got {limit}"),
                );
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

/// A message on one line: toml puts hints on lines of their own.
fn one_line(message: &str) -> String {
    message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// serde's wording in the scenario file's terms.
fn plain_serde(message: &str) -> String {
    let mut m = message
        .replace("unknown field", "unknown key")
        .replace("missing field", "missing key")
        .replace("unknown variant", "unknown value");
    for (rust, plain) in [
        ("expected f64", "expected a number"),
        ("expected u32", "expected a whole number >= 0"),
        ("expected u64", "expected a whole number >= 0"),
        ("expected usize", "expected a whole number >= 0"),
        ("expected a boolean", "expected true or false"),
        ("expected a sequence", "expected an array"),
        ("expected a string", "expected a string (in quotes)"),
    ] {
        m = m.replace(rust, plain);
    }
    m
}

/// Largest trial count per point.
pub const MAX_TRIALS: u32 = 100_000;
/// Largest number of grid points.
pub const MAX_POINTS: usize = 100_000;
/// Largest number of trials in one scenario (points × trials).
pub const MAX_TOTAL_TRIALS: usize = 10_000_000;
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
