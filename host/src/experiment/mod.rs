//! One trial of the paper's method, end to end: resolve the plan, simulate,
//! fit and score, and produce the trial record. Failures become records with
//! status `failed` and the reason; they never abort the caller.

mod noise;
mod plan;
mod record;
mod score;
mod simulate;

pub(crate) use plan::selection;
pub use plan::{plan, plan_tasks, Assignment, Layout, Plan, TaskPlan};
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
    let mut outcomes = run_shared_trial(scenario, &[(point, plan)], trial);
    outcomes.pop().expect("one outcome per member")
}

/// Run trial `trial` of points that differ only in how a simulation is
/// read (one [`Point::simulation_key`]): the first point's plan is
/// simulated once, and each point adds its own sensor noise, computes its
/// own targets where its tasks differ, and fits and scores its readout.
/// The outcomes are those that running each point alone would give: the
/// points share their trial seed and their nodes (docs/architecture.md
/// "Paired variants").
pub fn run_shared_trial(
    scenario: &Scenario,
    members: &[(&Point, &Plan)],
    trial: u32,
) -> Vec<TrialOutcome> {
    let Some(&(lead, lead_plan)) = members.first() else {
        return Vec::new();
    };
    let seed = scenario.trial_seed(lead, trial);
    let started = Instant::now();
    let simulated = simulate(lead_plan, seed);
    let simulate_s = started.elapsed().as_secs_f64();
    members
        .iter()
        .enumerate()
        .map(|(i, &(point, plan))| {
            let mut record = failed_record(scenario, point, trial, String::new());
            record.error = None;
            if i > 0 {
                record.simulated_at = Some(lead.label());
            } else {
                record.timings.simulate_s = simulate_s;
            }
            let mut data = match &simulated {
                Ok(data) => data.clone(),
                Err(e) => {
                    record.error = Some(format!("simulation failed {e}"));
                    return TrialOutcome {
                        record,
                        data: None,
                        scores: None,
                    };
                }
            };
            if i > 0 && !same_tasks(&point.spec, &lead.spec) {
                match task_targets(&plan.tasks, &data.u, point.spec.timing.tau) {
                    Ok(targets) => data.targets = targets,
                    Err(e) => {
                        record.error = Some(format!("simulation failed {e}"));
                        return TrialOutcome {
                            record,
                            data: None,
                            scores: None,
                        };
                    }
                }
            }
            if let Some(noise) = &plan.noise {
                noise::add(&mut data.nodes, noise, plan.nodes_per_sample(), seed);
            }
            record.input_seed = plan.input_seed_vr.map(|_| data.input_seed);
            record.weights = data.weights.clone();
            score_trial(&plan.spec, &plan.readout, &plan.tasks, data, record)
        })
        .collect()
}

/// Whether two points' tasks give the same targets for the same input.
fn same_tasks(a: &crate::scenario::ScenarioSpec, b: &crate::scenario::ScenarioSpec) -> bool {
    serde_json::to_value(&a.tasks).ok() == serde_json::to_value(&b.tasks).ok()
}

/// Fit and score a trial's data (and analyse its information processing
/// capacity with `[capacity]`) into `record`: the part of a trial a recording shares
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
            if let Some(ipc) = &spec.ipc {
                let started = Instant::now();
                let first = spec.phases.washout;
                // The same noise floor as the readout's: one notion of
                // which node directions are resolvable.
                record.ipc = Some(crate::ipc::analyse_with_floor(
                    ipc,
                    &data.u,
                    &data.nodes,
                    first,
                    readout.noise_floor,
                ));
                record.timings.ipc_s = Some(started.elapsed().as_secs_f64());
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
        simulated_at: None,
        physrc_version: env!("CARGO_PKG_VERSION").to_string(),
    }
}
