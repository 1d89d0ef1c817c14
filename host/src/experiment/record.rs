//! The trial record: one JSON object per trial, appended to the output
//! folder's `trials.jsonl`. Its fields are documented in docs/user-guide.md
//! ("Trial records"); keep the two in step.
//!
//! JSON has no NaN or infinity: serde_json writes a non-finite score (e.g.
//! NMSE_var of a constant target) as `null`, and every float here reads
//! `null` back as NaN, so such a record never makes the log unreadable.

use crate::metrics::{lenient, TargetScore};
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
    /// The information processing capacity analysis (absent when it is
    /// off); the record keeps the key `capacity_s` it always had.
    #[serde(
        default,
        rename = "capacity_s",
        skip_serializing_if = "Option::is_none"
    )]
    pub ipc_s: Option<f64>,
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
    pub ipc: Option<crate::ipc::Ipc>,
    #[serde(default)]
    pub timings: Timings,
    /// The label of the point whose simulation this trial read, when that
    /// was another point of the grid (a paired readout or task variant,
    /// simulated once: docs/architecture.md "Paired variants"); its own
    /// `simulate_s` is then 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simulated_at: Option<String>,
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

    /// A log line whose `ipc` numbers were written as `null` (non-finite
    /// values) reads back, with NaN in their place.
    #[test]
    fn a_record_with_null_ipc_numbers_reads_back() {
        let line = r#"{"scenario":"s","scenario_hash":"h","point_index":0,"point":{},
            "point_label":"p","trial":0,"seed":1,"status":"ok","amplitude":1.0,"tau":0.5,
            "ipc":{"threshold":"robust","p_value":null,"rows":100,"nodes":4,"rank":4,
                "total":null,"ratio":null,"noise":0.1,"total_raw":null,
                "by_degree":[1.0,null],"by_degree_raw":[null],"by_depth":[null,2.0],
                "single_delay":null,"single":[[0.5,null]],"functions_evaluated":3,
                "significant":1,"depth_reached":[1,0],"surrogate_thresholds":[null],
                "strongest":[{"label":"P1(k-0)","factors":[{"delay":0,"degree":1}],
                    "degree":1,"capacity":null,"raw":null}]},
            "timings":{"simulate_s":0.1,"fit_s":0.2},"physrc_version":"0.1.0"}"#;
        let record: TrialRecord = serde_json::from_str(line).unwrap();
        let ipc = record.ipc.expect("the ipc field is read");
        for x in [
            ipc.p_value,
            ipc.total,
            ipc.ratio,
            ipc.total_raw,
            ipc.single_delay,
        ] {
            assert!(x.is_nan(), "{x}");
        }
        assert_eq!(ipc.noise, 0.1);
        assert_eq!(ipc.by_degree[0], 1.0);
        assert!(ipc.by_degree[1].is_nan() && ipc.by_degree_raw[0].is_nan());
        assert!(ipc.by_depth[0].is_nan() && ipc.by_depth[1] == 2.0);
        assert!(ipc.single[0][0] == 0.5 && ipc.single[0][1].is_nan());
        assert!(ipc.surrogate_thresholds[0].is_nan());
        assert!(ipc.strongest[0].capacity.is_nan() && ipc.strongest[0].raw.is_nan());
    }
}
