//! The budget stage: every node sample and target of a trial is kept in
//! memory until the readout is fitted, so refuse sizes that cannot fit
//! rather than abort mid-run.

use super::{Context, TaskPlan};
use crate::scenario::ScenarioError;

/// Most node samples (or targets) one trial may hold: 4 GB of f64.
pub const MAX_TRIAL_VALUES: usize = 500_000_000;

/// Most readout features (samples per step × nodes).
pub const MAX_FEATURES: usize = 5_000;

pub(super) fn check(cx: &Context, nodes: usize, tasks: &[TaskPlan]) -> Result<(), ScenarioError> {
    let spec = &cx.point.spec;
    let steps = spec.phases.total();
    let samples = spec.timing.samples_per_step as usize;
    let node_values = steps.saturating_mul(samples).saturating_mul(nodes);
    if node_values > MAX_TRIAL_VALUES {
        return Err(cx.err(
            "readout.nodes",
            format!(
                "a trial would keep {steps} steps × {samples} samples × {nodes} nodes = {node_values} \
                 values ({:.1} GB); at most {MAX_TRIAL_VALUES}: shorten the phases, sample less \
                 often or read fewer nodes",
                node_values as f64 * 8e-9
            ),
        ));
    }
    let features = samples.saturating_mul(nodes);
    if features > MAX_FEATURES {
        return Err(cx.err(
            "readout.nodes",
            format!(
                "{samples} samples × {nodes} nodes = {features} readout features; at most \
                 {MAX_FEATURES} (the ridge readout works on a features × features matrix)"
            ),
        ));
    }
    let targets: usize = tasks.iter().map(|t| t.names.len()).sum();
    let target_values = steps.saturating_mul(targets);
    if target_values > MAX_TRIAL_VALUES {
        return Err(cx.err(
            "task",
            format!(
                "a trial would keep {steps} steps × {targets} targets = {target_values} values \
                 ({:.1} GB); at most {MAX_TRIAL_VALUES}",
                target_values as f64 * 8e-9
            ),
        ));
    }
    Ok(())
}
