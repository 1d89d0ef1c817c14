//! Short time series of one trial per grid point (input, nodes, targets and
//! readout outputs at the start of the eval phase), kept for the
//! time-series figure so a report can be rebuilt from the log alone.

use crate::experiment::{Layout, Plan, TrialOutcome};
use serde_json::json;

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

pub fn extract(plan: &Plan, outcome: &TrialOutcome) -> Option<serde_json::Value> {
    extract_layout(plan.layout(), outcome)
}

/// [`extract`] for a trial known by its layout (a recording has no plan).
pub fn extract_layout(plan: Layout, outcome: &TrialOutcome) -> Option<serde_json::Value> {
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
    let mut targets = serde_json::Map::new();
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
                targets.insert(name.clone(), json!({"target": target, "output": output}));
                col += 1;
            }
        } else {
            col += task.names.len();
        }
    }
    Some(json!({
        "point_label": outcome.record.point_label,
        "point_index": outcome.record.point_index,
        "trial": outcome.record.trial,
        "amplitude": plan.spec.drive.amplitude,
        "tau": plan.spec.timing.tau,
        "samples_per_step": samples,
        "first_step": eval0,
        "u": data.u[eval0..eval0 + n].iter().map(|&u| short(u)).collect::<Vec<_>>(),
        "node_names": plan.node_names,
        "nodes": nodes,
        "targets": targets,
    }))
}

#[cfg(test)]
mod tests {
    use super::short;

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
