//! Sweep expansion: the grid of `[sweep]` into points, each the base
//! scenario with that point's overrides applied and validated, and the
//! limits on trials and points.

use super::error::{one_line, plain_serde};
use super::{Scenario, ScenarioError, ScenarioSpec, MAX_POINTS, MAX_TOTAL_TRIALS, MAX_TRIALS};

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
    /// (or `base` without a grid).
    pub fn label(&self) -> String {
        label_of(self.values.iter())
    }

    /// The label over the axes that decide what is simulated: with the
    /// point's seed, the input of its trial seeds. A `seed` axis is left
    /// out, so the slice `seed = S` of a grid over `seed` draws the trial
    /// seeds of the same scenario with `seed = S` and no seed axis (a seed
    /// set swept in one run reproduces separate runs). Axes that only
    /// decide how a simulation is read ([`reads_only`]) are left out too,
    /// so the points of a readout or task variant are paired: trial t sees
    /// the same inputs at every value of such an axis (and the run
    /// simulates it once, docs/architecture.md "Paired variants").
    pub fn seed_label(&self) -> String {
        label_of(
            self.values
                .iter()
                .filter(|(k, _)| k != SEED_AXIS && !reads_only(k)),
        )
    }
}

impl Point {
    /// What decides this point's simulation, as text: two points of one
    /// grid with the same key simulate the same thing in every trial (the
    /// same trial seeds, body, input, drive, timing, phases and nodes), so
    /// a run simulates each trial of them once and reads it per point.
    pub fn simulation_key(&self) -> String {
        let mut spec = serde_json::to_value(&self.spec).unwrap_or_default();
        if let Some(table) = spec.as_object_mut() {
            let nodes = table
                .get("readout")
                .and_then(|r| r.get("nodes"))
                .cloned()
                .unwrap_or_default();
            for reader in [
                "readout",
                "task",
                "capacity",
                "sweep",
                "dump",
                "run",
                "report",
                "name",
                "description",
                "output",
            ] {
                table.remove(reader);
            }
            table.insert("nodes".into(), nodes);
        }
        format!("{}|{spec}", self.seed_label())
    }
}

/// Whether a grid key only decides how a trial's simulation is read
/// (the readout, the tasks' targets, the capacity analysis), not what is
/// simulated: model, input, drive, timing and phases are all outside.
pub fn reads_only(key: &str) -> bool {
    ["readout", "task", "capacity"]
        .iter()
        .any(|table| key == *table || key.starts_with(&format!("{table}.")))
}

/// The grid axis that replaces the scenario's seed.
pub const SEED_AXIS: &str = "seed";

fn label_of<'a>(values: impl Iterator<Item = &'a (String, toml::Value)>) -> String {
    let parts: Vec<String> = values.map(|(k, v)| format!("{k}={v}")).collect();
    if parts.is_empty() {
        "base".into()
    } else {
        parts.join(",")
    }
}

impl Scenario {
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
            // The grid is the scenario's (`base.sweep`), not the point's:
            // a copy in every point made a grid's memory grow with its
            // square (tens of kB per point at the point limit).
            let mut spec = spec;
            spec.sweep.grid.clear();
            points.push(Point {
                index,
                values,
                spec,
            });
        }
        Ok(points)
    }

    /// A grid value of the wrong type: find which one, for the message.
    pub(super) fn grid_type_error(&self, error: &toml::de::Error) -> ScenarioError {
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

    pub(super) fn validate_sweep(&self) -> Result<(), ScenarioError> {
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
            // `seed` is sweepable: each value is a seed set (see Point::seed_label).
            if key.starts_with("sweep") || key == "output" {
                return Err(self.error(&at, "this key cannot be swept"));
            }
            if get_path(&self.raw, key).is_none() && !key.contains(".parameters.") {
                return Err(self.error(&at, format!("'{key}' is not a key of this scenario")));
            }
        }
        Ok(())
    }
}

pub(super) fn get_path<'a>(table: &'a toml::Table, key: &str) -> Option<&'a toml::Value> {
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
pub(super) fn set_path(
    table: &mut toml::Table,
    key: &str,
    value: toml::Value,
) -> Result<(), String> {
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
