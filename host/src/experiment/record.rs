//! The trial record: one JSON object per trial, appended to the output
//! folder's `trials.jsonl`. Its fields are documented in the README
//! ("Trial records"); keep the two in step.
//!
//! JSON has no NaN or infinity: serde_json writes a non-finite score (e.g.
//! NMSE_var of a constant target) as `null`, and every float here reads
//! `null` back as NaN, so such a record never makes the log unreadable.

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
    #[serde(deserialize_with = "lenient::number")]
    pub lambda: f64,
    #[serde(deserialize_with = "lenient::score")]
    pub readout: TargetScore,
    #[serde(deserialize_with = "lenient::score")]
    pub mean_only: TargetScore,
    #[serde(deserialize_with = "lenient::score")]
    pub input_only: TargetScore,
}

/// Memory-capacity grid of one task (e.g. Legendre degrees × delays).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CapacityResult {
    pub task: String,
    pub degrees: usize,
    pub delays: usize,
    /// C_n = Σ_d MF_{n,d} over the significant terms (MF >= `mf_threshold`), n = 1..degrees.
    #[serde(deserialize_with = "lenient::numbers")]
    pub capacity: Vec<f64>,
    /// C_n summed over every delay, significant or not.
    #[serde(deserialize_with = "lenient::numbers")]
    pub capacity_raw: Vec<f64>,
    /// Significance threshold on MF (see `score::MF_SIGNIFICANCE_CHI2`).
    #[serde(deserialize_with = "lenient::number")]
    #[serde(default)]
    pub mf_threshold: f64,
    #[serde(deserialize_with = "lenient::numbers")]
    pub input_only_capacity: Vec<f64>,
    #[serde(deserialize_with = "lenient::numbers")]
    pub mean_only_capacity: Vec<f64>,
    /// MF_{n,d} of the readout, `[degree][delay]`.
    #[serde(deserialize_with = "lenient::matrix")]
    pub mf: Vec<Vec<f64>>,
    /// Range of the λ chosen over this grid's targets.
    #[serde(deserialize_with = "lenient::number")]
    pub lambda_min: f64,
    #[serde(deserialize_with = "lenient::number")]
    pub lambda_max: f64,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Timings {
    #[serde(deserialize_with = "lenient::number")]
    pub simulate_s: f64,
    #[serde(deserialize_with = "lenient::number")]
    pub fit_s: f64,
    /// The capacity analysis (absent when it is off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub capacity_s: Option<f64>,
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
    /// A failure from outside the trial (its worker timed out, was killed
    /// or lost): the next run of the scenario tries the trial again. A
    /// failure without it (the plugin refused, the model diverged) is final.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub transient: bool,
    /// How many times this trial was started, this attempt included.
    #[serde(default = "one")]
    pub attempts: u32,
    /// The point's main knobs, repeated for convenience.
    #[serde(deserialize_with = "lenient::number")]
    pub amplitude: f64,
    #[serde(deserialize_with = "lenient::number")]
    pub tau: f64,
    #[serde(default)]
    pub input_seed: Option<i64>,
    #[serde(default, deserialize_with = "lenient::numbers")]
    pub weights: Vec<f64>,
    #[serde(default)]
    pub targets: Vec<TargetResult>,
    #[serde(default)]
    pub capacities: Vec<CapacityResult>,
    /// Information processing capacity (`[capacity]`); absent when off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ipc: Option<crate::capacity::Ipc>,
    #[serde(default)]
    pub timings: Timings,
    pub physrc_version: String,
}

impl TrialRecord {
    /// The identity of a trial within a scenario: resumption skips it.
    pub fn key(&self) -> (String, u32) {
        (self.point_label.clone(), self.trial)
    }

    /// Whether the trial is done for good: ok, or failed for a reason of
    /// its own (a transient failure is retried).
    pub fn is_final(&self) -> bool {
        !self.transient
    }
}

fn one() -> u32 {
    1
}

/// Deserializers that read `null` (how JSON writers spell NaN and ±inf) as NaN.
mod lenient {
    use crate::metrics::TargetScore;
    use serde::{Deserialize, Deserializer};

    fn nan(x: Option<f64>) -> f64 {
        x.unwrap_or(f64::NAN)
    }

    pub fn number<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Option::<f64>::deserialize(d).map(nan)
    }

    pub fn numbers<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        Ok(Vec::<Option<f64>>::deserialize(d)?
            .into_iter()
            .map(nan)
            .collect())
    }

    pub fn matrix<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec<f64>>, D::Error> {
        Ok(Vec::<Vec<Option<f64>>>::deserialize(d)?
            .into_iter()
            .map(|row| row.into_iter().map(nan).collect())
            .collect())
    }

    pub fn score<'de, D: Deserializer<'de>>(d: D) -> Result<TargetScore, D::Error> {
        #[derive(Deserialize)]
        struct Score {
            nmse_paper: Option<f64>,
            nmse_var: Option<f64>,
            mf: Option<f64>,
        }
        let s = Score::deserialize(d)?;
        Ok(TargetScore {
            nmse_paper: nan(s.nmse_paper),
            nmse_var: nan(s.nmse_var),
            mf: nan(s.mf),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_scores_survive_the_log() {
        let score = TargetScore {
            nmse_paper: 0.5,
            nmse_var: f64::NAN,
            mf: f64::INFINITY,
        };
        let target = TargetResult {
            name: "y".into(),
            task: "t".into(),
            lambda: f64::NAN,
            readout: score,
            mean_only: score,
            input_only: score,
        };
        let json = serde_json::to_string(&target).unwrap();
        assert!(json.contains("null"), "{json}");
        let back: TargetResult = serde_json::from_str(&json).unwrap();
        assert_eq!(back.readout.nmse_paper, 0.5);
        assert!(back.readout.nmse_var.is_nan() && back.readout.mf.is_nan());
        assert!(back.lambda.is_nan());
    }
}
