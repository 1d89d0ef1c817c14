//! Short time series of one trial per grid point (input, nodes, targets and
//! readout outputs at the start of the eval phase), kept for the
//! time-series figure so a report can be rebuilt from the log alone.

use crate::experiment::{Plan, TrialOutcome};
use serde_json::json;

/// Steps of the eval phase kept.
pub const SERIES_STEPS: usize = 200;

pub fn extract(plan: &Plan, outcome: &TrialOutcome) -> Option<serde_json::Value> {
    let (data, scores) = (outcome.data.as_ref()?, outcome.scores.as_ref()?);
    let p = &plan.spec.phases;
    let eval0 = p.washout + p.train;
    let n = SERIES_STEPS.min(p.eval);
    let per_sample = plan.nodes_per_sample();
    let samples = plan.spec.timing.samples_per_step as usize;
    // Every sample of every node over the kept steps, in time order: the
    // figure draws the motion, not just one point per step.
    let nodes: Vec<Vec<f64>> = (0..per_sample)
        .map(|node| {
            (eval0..eval0 + n)
                .flat_map(|k| (0..samples).map(move |j| (k, j * per_sample + node)))
                .map(|(k, c)| data.nodes[(k, c)])
                .collect()
        })
        .collect();
    let mut targets = serde_json::Map::new();
    let mut col = 0;
    for task in &plan.tasks {
        if task.capacity.is_none() {
            for name in &task.names {
                let target: Vec<f64> = (eval0..eval0 + n).map(|k| data.targets[(k, col)]).collect();
                let output: Vec<f64> = (0..n).map(|k| scores.eval_outputs[(k, col)]).collect();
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
        "u": data.u[eval0..eval0 + n].to_vec(),
        "node_names": plan.node_names,
        "nodes": nodes,
        "targets": targets,
    }))
}
