//! One trial of the paper's method, end to end: resolve the plan, simulate,
//! fit and score, and produce the trial record. Failures become records with
//! status `failed` and the reason; they never abort the caller.

mod noise;
mod plan;
mod record;
mod score;
mod simulate;

pub use plan::{plan, plan_tasks, Assignment, Layout, Plan, TaskPlan};
pub(crate) use record::lenient;
pub use record::{CapacityResult, TargetResult, Timings, TrialRecord, TrialStatus};
pub use score::{score, score_tasks, Scores};
pub use simulate::{simulate, task_targets, SimError, TrialData};

use crate::scenario::{Point, Scenario};
use std::time::Instant;

/// What a trial left behind besides its record (for dumps and figures).
pub struct TrialOutcome {
    pub record: TrialRecord,
    pub data: Option<TrialData>,
    pub scores: Option<Scores>,
}

/// Run trial `trial` of `point` with its derived seed.
pub fn run_trial(scenario: &Scenario, point: &Point, plan: &Plan, trial: u32) -> TrialOutcome {
    let seed = scenario.trial_seed(point, trial);
    let mut record = failed_record(scenario, point, trial, String::new());
    record.error = None;
    let started = Instant::now();
    let data = match simulate(plan, seed) {
        Ok(data) => data,
        Err(e) => {
            record.error = Some(format!("simulation failed {e}"));
            record.timings.simulate_s = started.elapsed().as_secs_f64();
            return TrialOutcome {
                record,
                data: None,
                scores: None,
            };
        }
    };
    record.timings.simulate_s = started.elapsed().as_secs_f64();
    record.input_seed = plan.input_seed_vr.map(|_| data.input_seed);
    record.weights = data.weights.clone();
    score_trial(&plan.spec, &plan.readout, &plan.tasks, data, record)
}

/// Fit and score a trial's data (and analyse its capacity with
/// `[capacity]`) into `record`: the part of a trial a recording shares
/// with a simulation.
pub fn score_trial(
    spec: &crate::scenario::ScenarioSpec,
    readout: &crate::readout::RidgeOptions,
    tasks: &[TaskPlan],
    data: TrialData,
    mut record: TrialRecord,
) -> TrialOutcome {
    let fitting = Instant::now();
    match score_tasks(&spec.phases, readout, tasks, &data) {
        Ok(scores) => {
            record.timings.fit_s = fitting.elapsed().as_secs_f64();
            record.status = TrialStatus::Ok;
            record.targets = scores.targets.clone();
            record.capacities = scores.capacities.clone();
            if let Some(capacity) = &spec.capacity {
                let started = Instant::now();
                let first = spec.phases.washout;
                // The same noise floor as the readout's: one notion of
                // which node directions are resolvable.
                record.ipc = Some(crate::capacity::analyse_with_floor(
                    capacity,
                    &data.u,
                    &data.nodes,
                    first,
                    readout.noise_floor,
                ));
                record.timings.capacity_s = Some(started.elapsed().as_secs_f64());
            }
            TrialOutcome {
                record,
                data: Some(data),
                scores: Some(scores),
            }
        }
        Err(e) => {
            record.timings.fit_s = fitting.elapsed().as_secs_f64();
            record.error = Some(format!("readout failed: {e}"));
            TrialOutcome {
                record,
                data: Some(data),
                scores: None,
            }
        }
    }
}

/// A record for a trial that produced none of its own.
pub fn failed_record(scenario: &Scenario, point: &Point, trial: u32, error: String) -> TrialRecord {
    TrialRecord {
        scenario: scenario.name(),
        scenario_hash: scenario.hash.clone(),
        point_index: point.index,
        point: point.values.iter().cloned().collect(),
        point_label: point.label(),
        trial,
        seed: scenario.trial_seed(point, trial),
        status: TrialStatus::Failed,
        error: Some(error),
        transient: false,
        attempts: 1,
        amplitude: point.spec.drive.amplitude,
        tau: point.spec.timing.tau,
        input_seed: None,
        weights: Vec::new(),
        targets: Vec::new(),
        capacities: Vec::new(),
        ipc: None,
        timings: Default::default(),
        physrc_version: env!("CARGO_PKG_VERSION").to_string(),
    }
}
