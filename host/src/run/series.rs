//! Short time series of one trial per grid point (input, nodes, targets and
//! readout outputs at the start of the eval phase), kept for the
//! time-series figure so a report can be rebuilt from the log alone.
//! [`Series`] is the file's one format: written here, read by the report
//! and by `physrc merge`.

use crate::experiment::{Layout, Plan, TrialOutcome};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One line of `series.jsonl`. The fields are in alphabetical order, the
/// order the lines have always had (they were once written as a JSON map),
/// so the file's bytes do not depend on which physrc wrote it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Series {
    pub amplitude: f64,
    /// The step of the first value: the start of the eval phase.
    pub first_step: usize,
    #[serde(default)]
    pub node_names: Vec<String>,
    /// `[node][sample]`, `samples_per_step` samples per step.
    pub nodes: Vec<Vec<f64>>,
    pub point_index: usize,
    pub point_label: String,
    pub samples_per_step: usize,
    /// The readout's targets by name (capacity tasks left out).
    pub targets: BTreeMap<String, TargetSeries>,
    pub tau: f64,
    pub trial: u32,
    pub u: Vec<f64>,
}

/// One target over the kept steps, beside the readout's output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TargetSeries {
    pub output: Vec<f64>,
    pub target: Vec<f64>,
}

/// Steps of the eval phase kept.
pub const SERIES_STEPS: usize = 200;
/// Significant digits kept per value: the figure normalizes each line to its
/// own range on ~1000 px, and 7 digits resolve 10⁻⁵ of a node's std even for
/// the tip z (mean 0.4 m, motion of mm). Halves `series.jsonl` against the
/// 17 digits of a full f64.
const DIGITS: usize = 7;

/// `v` rounded to [`DIGITS`] significant digits (what JSON then prints).
fn short(v: f64) -> f64 {
    if v.is_finite() && v != 0.0 {
        format!("{v:.prec$e}", prec = DIGITS - 1)
            .parse()
            .unwrap_or(v)
    } else {
        v
    }
}

pub fn extract(plan: &Plan, outcome: &TrialOutcome) -> Option<Series> {
    extract_layout(plan.layout(), outcome)
}

/// [`extract`] for a trial known by its layout (a recording has no plan).
pub fn extract_layout(plan: Layout, outcome: &TrialOutcome) -> Option<Series> {
    let (data, scores) = (outcome.data.as_ref()?, outcome.scores.as_ref()?);
    let p = &plan.spec.phases;
    let eval0 = p.washout + p.train;
    let n = SERIES_STEPS.min(p.eval);
    let per_sample = plan.node_names.len();
    let samples = plan.spec.timing.samples_per_step as usize;
    // Every sample of every node over the kept steps, in time order: the
    // figure draws the motion, not just one point per step.
    let nodes: Vec<Vec<f64>> = (0..per_sample)
        .map(|node| {
            (eval0..eval0 + n)
                .flat_map(|k| (0..samples).map(move |j| (k, j * per_sample + node)))
                .map(|(k, c)| short(data.nodes[(k, c)]))
                .collect()
        })
        .collect();
    let mut targets = BTreeMap::new();
    let mut col = 0;
    for task in plan.tasks {
        if task.capacity.is_none() {
            for name in &task.names {
                let target: Vec<f64> = (eval0..eval0 + n)
                    .map(|k| short(data.targets[(k, col)]))
                    .collect();
                let output: Vec<f64> = (0..n)
                    .map(|k| short(scores.eval_outputs[(k, col)]))
                    .collect();
                targets.insert(name.clone(), TargetSeries { output, target });
                col += 1;
            }
        } else {
            col += task.names.len();
        }
    }
    Some(Series {
        amplitude: plan.spec.drive.amplitude,
        first_step: eval0,
        node_names: plan.node_names.to_vec(),
        nodes,
        point_index: outcome.record.point_index,
        point_label: outcome.record.point_label.clone(),
        samples_per_step: samples,
        targets,
        tau: plan.spec.timing.tau,
        trial: outcome.record.trial,
        u: data.u[eval0..eval0 + n].iter().map(|&u| short(u)).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::{short, Series, TargetSeries};

    #[test]
    fn a_line_has_the_bytes_of_the_json_map_it_once_was() {
        let s = Series {
            amplitude: 6.0,
            first_step: 2500,
            node_names: vec!["tip[0]".into()],
            nodes: vec![vec![0.5, f64::NAN]],
            point_index: 3,
            point_label: "tau=1.0".into(),
            samples_per_step: 2,
            targets: [(
                "NARMA2".to_string(),
                TargetSeries {
                    output: vec![0.1],
                    target: vec![0.2],
                },
            )]
            .into(),
            tau: 1.0,
            trial: 0,
            u: vec![0.25],
        };
        let line = serde_json::to_string(&s).unwrap();
        // A map sorts its keys: the struct's field order must agree.
        let map = serde_json::to_value(&s).unwrap();
        assert_eq!(line, serde_json::to_string(&map).unwrap());
        assert!(
            line.starts_with(
                r#"{"amplitude":6.0,"first_step":2500,"node_names":["tip[0]"],"nodes":[[0.5,null]]"#
            ),
            "{line}"
        );
    }

    #[test]
    fn values_keep_seven_significant_digits() {
        assert_eq!(short(-0.017_050_109_309_100_87), -0.017_050_11);
        assert_eq!(short(0.412_345_678_9), 0.412_345_7);
        assert_eq!(short(123_456_789.0), 123_456_800.0);
        assert_eq!(short(0.0), 0.0);
        assert!(short(f64::NAN).is_nan());
        let v = 0.398_765_432_1_f64;
        // Half a unit of the 7th significant digit (v lies in [0.1, 1)).
        assert!((short(v) - v).abs() <= 5e-8);
        assert!(serde_json::to_string(&short(v)).unwrap().len() <= 9);
    }
}
