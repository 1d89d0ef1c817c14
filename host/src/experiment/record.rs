//! The trial record: one JSON object per trial, appended to the output
//! folder's `trials.jsonl`. Its fields are documented in the README
//! ("Trial records"); keep the two in step.

use crate::metrics::TargetScore;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrialStatus {
    Ok,
    Failed,
}

/// Scores of one named target (e.g. NARMA2).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TargetResult {
    pub name: String,
    pub task: String,
    /// The ridge λ used for this target.
    pub lambda: f64,
    pub readout: TargetScore,
    pub mean_only: TargetScore,
    pub input_only: TargetScore,
}

/// Memory-capacity grid of one task (e.g. Legendre degrees × delays).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CapacityResult {
    pub task: String,
    pub degrees: usize,
    pub delays: usize,
    /// C_n = Σ_d MF_{n,d} over the significant terms (MF >= `mf_threshold`), n = 1..degrees.
    pub capacity: Vec<f64>,
    /// C_n summed over every delay, significant or not.
    pub capacity_raw: Vec<f64>,
    /// Significance threshold on MF (see `score::MF_SIGNIFICANCE_CHI2`).
    pub mf_threshold: f64,
    pub input_only_capacity: Vec<f64>,
    pub mean_only_capacity: Vec<f64>,
    /// MF_{n,d} of the readout, `[degree][delay]`.
    pub mf: Vec<Vec<f64>>,
    /// Range of the λ chosen over this grid's targets.
    pub lambda_min: f64,
    pub lambda_max: f64,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Timings {
    pub simulate_s: f64,
    pub fit_s: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrialRecord {
    pub scenario: String,
    pub scenario_hash: String,
    pub point_index: usize,
    /// The point's grid values by dotted key.
    pub point: BTreeMap<String, toml::Value>,
    pub point_label: String,
    pub trial: u32,
    pub seed: u64,
    pub status: TrialStatus,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The point's main knobs, repeated for convenience.
    pub amplitude: f64,
    pub tau: f64,
    #[serde(default)]
    pub input_seed: Option<i64>,
    #[serde(default)]
    pub weights: Vec<f64>,
    #[serde(default)]
    pub targets: Vec<TargetResult>,
    #[serde(default)]
    pub capacities: Vec<CapacityResult>,
    #[serde(default)]
    pub timings: Timings,
    pub physrc_version: String,
}

impl TrialRecord {
    /// The identity of a trial within a scenario: resumption skips it.
    pub fn key(&self) -> (String, u32) {
        (self.point_label.clone(), self.trial)
    }
}
