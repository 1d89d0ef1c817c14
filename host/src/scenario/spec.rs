//! The typed contents of a scenario file (one grid point of it). Field docs
//! here are the reference for the file format; docs/scenarios.md
//! mirrors them.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A whole scenario after any sweep overrides are applied.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Short name; defaults to the file stem.
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub description: Option<String>,
    /// Root of every trial's seed.
    pub seed: u64,
    /// Output folder, relative to the working directory; default `runs/<name>`.
    #[serde(default)]
    pub output: Option<String>,
    /// The body: a plugin of role `model` (absent with `[data]`).
    #[serde(default)]
    pub model: PluginSpec,
    /// The input generator: a plugin of role `input` with output `u`. If it
    /// has an i64 parameter `seed`, the host sets it per trial. Or a column
    /// of a file replayed as u_k. Absent with `[data]`.
    #[serde(default)]
    pub input: InputSpec,
    /// Absent with `[data]`.
    #[serde(default)]
    pub drive: Drive,
    /// Optional with `[data]` (τ then only labels the time axis).
    #[serde(default)]
    pub timing: Timing,
    /// Optional with `[data]`, whose `nodes` take the place of `readout.nodes`.
    #[serde(default)]
    pub readout: Readout,
    /// A recording analysed in place of a simulated body: takes the place
    /// of `[model]`, `[input]` and `[drive]` (docs/recordings.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub data: Option<DataSpec>,
    #[serde(default)]
    pub phases: Phases,
    /// Tasks whose outputs are the readout's targets.
    #[serde(rename = "task", default)]
    pub tasks: Vec<TaskSpec>,
    /// Information processing capacity of every trial, from the input stream
    /// (the file's `[capacity]`: "Glossary" in docs/architecture.md).
    #[serde(default, rename = "capacity")]
    pub ipc: Option<crate::ipc::IpcSpec>,
    #[serde(default)]
    pub sweep: Sweep,
    #[serde(default)]
    pub dump: Dump,
    #[serde(default)]
    pub run: RunOptions,
    #[serde(default)]
    pub report: ReportOptions,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PluginSpec {
    /// Component id (`cc-arm`) or path to a plugin library (relative to the scenario file).
    pub plugin: String,
    /// Parameter values by variable name; arrays set every element.
    #[serde(default)]
    pub parameters: BTreeMap<String, toml::Value>,
}

/// Where u_k comes from: a generator plugin, or a recorded or designed
/// sequence replayed from a file (`file` and `column` instead of `plugin`).
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct InputSpec {
    /// Component id or path of a plugin of role `input`.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub plugin: String,
    #[serde(default)]
    pub parameters: BTreeMap<String, toml::Value>,
    /// A CSV (header row), `.npy` or `.npz` file whose `column` is replayed
    /// as u_k, row k at step k (relative to the scenario file); it needs at
    /// least washout + train + eval rows, later rows are not used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// The column (or 1-D array) of `file` to replay.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<String>,
}

/// The input layer: how u_k becomes model inputs.
/// Driven input j receives `offset + w_j · u_k · unit`, with w_j drawn
/// uniform in (0, amplitude) once per trial.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Drive {
    /// Model inputs to drive, as `name` or `name[i]`.
    pub inputs: Vec<String>,
    /// A: upper bound of the input weights.
    pub amplitude: f64,
    #[serde(default)]
    pub offset: f64,
    #[serde(default = "one")]
    pub unit: f64,
    /// Fixed weights, one per driven input, instead of drawing them; for
    /// replaying one trial's input layer or for test reservoirs.
    #[serde(default)]
    pub weights: Option<Vec<f64>>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Timing {
    /// Hold time τ of one input step (s).
    pub tau: f64,
    /// Readout samples per step, at kτ + jτ/S, j = 1..S.
    #[serde(default = "ten")]
    pub samples_per_step: u32,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Readout {
    /// Model outputs read as nodes: `name`, `name[i]` or `name[a..b]` (half-open).
    #[serde(default)]
    pub nodes: Vec<String>,
    /// Ridge λ: a number >= 0, or "auto" for per-target cross-validation.
    #[serde(default)]
    pub lambda: Lambda,
    /// Folds of the contiguous-block cross-validation when λ is "auto".
    #[serde(default = "five")]
    pub folds: usize,
    /// How cross-validation picks λ: "min" (least validation error) or
    /// "one-se" (the largest λ within one standard error of it).
    #[serde(default)]
    pub cv: CvRuleSpec,
    /// λ never goes below this (relative to unit node variance; the
    /// squared node noise in units of a node's spread). Default 1e-8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_floor: Option<f64>,
    /// "gram" (default) or "svd": the second solver, for checks.
    #[serde(default)]
    pub solver: SolverSpec,
    /// Sensor noise added to every node sample before the fit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<NoiseSpec>,
}

/// `cv = "min" | "one-se"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
pub enum CvRuleSpec {
    #[default]
    #[serde(rename = "min")]
    Min,
    #[serde(rename = "one-se")]
    OneSe,
}

/// `solver = "gram" | "svd"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
pub enum SolverSpec {
    #[default]
    #[serde(rename = "gram")]
    Gram,
    #[serde(rename = "svd")]
    Svd,
}

/// `noise = { std = …, seed = … }` or `noise = { relative = …, seed = … }`:
/// Gaussian noise on every node sample, of a standard deviation in the
/// node's own units (one value, or one per node variable), or relative to
/// each node column's standard deviation over the trial. Drawn from the
/// trial seed mixed with `seed`, so it is the same for every thread count.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub std: Option<NoiseStd>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relative: Option<f64>,
    #[serde(default)]
    pub seed: u64,
}

/// One standard deviation for all nodes, or one per node variable.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum NoiseStd {
    One(f64),
    PerNode(Vec<f64>),
}

/// Only a `[data]` scenario may leave `[timing]` out: one step per second.
impl Default for Timing {
    fn default() -> Timing {
        Timing {
            tau: 1.0,
            samples_per_step: 1,
        }
    }
}

/// Only a `[data]` scenario may leave `[readout]` out: λ by cross-validation.
impl Default for Readout {
    fn default() -> Readout {
        Readout {
            nodes: Vec::new(),
            lambda: Lambda::Auto,
            folds: five(),
            cv: CvRuleSpec::default(),
            noise_floor: None,
            solver: SolverSpec::default(),
            noise: None,
        }
    }
}

/// A recording in place of a simulated body: the input column and the
/// node columns of one file per trial.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DataSpec {
    /// CSV (header row), `.npy` or `.npz`; one path or several, each trial
    /// one file in this order; `*` and `?` in a file name match (sorted).
    /// Relative to the scenario file.
    pub file: Files,
    /// The column (or 1-D array) holding the input u_k.
    pub input: String,
    /// Node columns: names, 2-D array names (all their columns), or
    /// patterns with `*` and `?`.
    pub nodes: Vec<String>,
    /// A time column, checked to increase strictly; not used otherwise.
    #[serde(default)]
    pub time: Option<String>,
    /// Node rows per input sample (the input held over them), as the
    /// simulated path samples S times per step.
    #[serde(default = "one_u32")]
    pub samples_per_step: u32,
}

/// One file or a list of them.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum Files {
    One(String),
    Many(Vec<String>),
}

impl Files {
    pub fn patterns(&self) -> Vec<String> {
        match self {
            Files::One(f) => vec![f.clone()],
            Files::Many(v) => v.clone(),
        }
    }
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Phases {
    pub washout: usize,
    pub train: usize,
    pub eval: usize,
}

impl Default for Phases {
    fn default() -> Phases {
        Phases {
            washout: 500,
            train: 2000,
            eval: 2500,
        }
    }
}

impl Phases {
    /// Steps of the whole run (saturating: validation rejects huge sums).
    pub fn total(&self) -> usize {
        self.washout
            .saturating_add(self.train)
            .saturating_add(self.eval)
    }
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    pub plugin: String,
    #[serde(default)]
    pub parameters: BTreeMap<String, toml::Value>,
    /// The targets to score, by the plugin's output names with the readout's
    /// selector syntax (`"NARMA2"`, `"p[0..51]"`); left out, every f64 output.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Vec<String>>,
    /// No longer accepted (it relabelled outputs by position); kept only so
    /// the planner can point to `outputs` at the right line.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub names: Option<toml::Value>,
    /// Treat the output as a memory-capacity grid: element (n−1)·delays + d
    /// is degree n at delay d; C_n = Σ_d MF.
    #[serde(default)]
    pub capacity: Option<CapacityGrid>,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CapacityGrid {
    pub degrees: usize,
    pub delays: usize,
}

/// A grid over any scenario value, and trials per point.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    #[serde(default = "one_u32")]
    pub trials: u32,
    /// Dotted key path → values, e.g. `"timing.tau" = [0.125, 1]`.
    #[serde(default)]
    pub grid: BTreeMap<String, Vec<toml::Value>>,
}

impl Default for Sweep {
    fn default() -> Sweep {
        Sweep {
            trials: 1,
            grid: BTreeMap::new(),
        }
    }
}

/// Optional dumps of a trial's raw data for re-fitting elsewhere.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Dump {
    /// Write inputs, nodes and targets of each trial as CSV.
    #[serde(default)]
    pub csv: bool,
    /// Which trials to dump: "first" (default: the first trial of each point) or "all".
    #[serde(default)]
    pub which: Option<String>,
    /// "csv" or "npz" (arrays `u`, `nodes`, `targets`, `phase`, `node_names`,
    /// `target_names`); setting it turns the dump on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub format: Option<String>,
    /// Save every trial's trained readout to `readouts/` (format in
    /// docs/recordings.md, "Saved readouts"), for `physrc predict`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub readouts: bool,
}

/// How trials are executed.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RunOptions {
    /// Run each trial in a worker subprocess so a crashing plugin loses only its trial.
    #[serde(default)]
    pub isolate: Option<bool>,
    /// Seconds a trial may take before its worker is killed and the trial
    /// recorded as failed (a plugin that hangs); implies `isolate`.
    #[serde(default)]
    pub trial_timeout: Option<f64>,
}

/// The profiles `[report] findings` may name. The list lives with the
/// scenario so validation needs nothing of the report; the report's
/// findings module implements each one (a test there holds it to that).
pub const FINDINGS_PROFILES: &[&str] = &["torres2018"];

/// What the report adds to the generic tables and figures.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ReportOptions {
    /// A findings profile: a paper's claims checked on this run (e.g.
    /// "torres2018"); none by default.
    #[serde(default)]
    pub findings: Option<String>,
}

fn one() -> f64 {
    1.0
}
fn one_u32() -> u32 {
    1
}
fn ten() -> u32 {
    10
}
fn five() -> usize {
    5
}
/// The ridge penalty as written: `"auto"` or a number (range-checked by
/// the scenario's validation).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Lambda {
    #[default]
    Auto,
    Fixed(f64),
}

impl Serialize for Lambda {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Lambda::Auto => s.serialize_str("auto"),
            Lambda::Fixed(x) => s.serialize_f64(*x),
        }
    }
}

impl<'de> Deserialize<'de> for Lambda {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Lambda, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = Lambda;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number >= 0 or \"auto\"")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Lambda, E> {
                if v == "auto" {
                    Ok(Lambda::Auto)
                } else {
                    Err(E::custom(format!(
                        "must be a number >= 0 or \"auto\", got \"{v}\""
                    )))
                }
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Lambda, E> {
                Ok(Lambda::Fixed(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Lambda, E> {
                Ok(Lambda::Fixed(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Lambda, E> {
                Ok(Lambda::Fixed(v as f64))
            }
        }
        d.deserialize_any(Visitor)
    }
}
