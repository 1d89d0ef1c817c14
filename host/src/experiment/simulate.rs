//! One trial's co-simulation: the host as master steps the input generator,
//! the model (S sub-steps per hold time τ, sampling readout nodes at the end
//! of each) and the tasks, through washout, train and eval in one continuous
//! run, and collects inputs, nodes and targets.

use super::plan::{Assignment, Plan, TaskPlan};
use crate::plugin::{CallError, Instance};
use nalgebra::DMatrix;
use physrc_prng::Xoshiro256StarStar;

/// Everything one trial produced before the readout is fitted.
#[derive(Debug, Clone)]
pub struct TrialData {
    /// u_k, one per step.
    pub u: Vec<f64>,
    /// Row k: the S samples of every node during step k, sample-major.
    pub nodes: DMatrix<f64>,
    /// Row k: every task target y_k (for input u_k).
    pub targets: DMatrix<f64>,
    /// Input-layer weights w_j, one per driven input.
    pub weights: Vec<f64>,
    /// The seed handed to the input generator.
    pub input_seed: i64,
}

/// Why a trial's simulation stopped.
#[derive(Debug, Clone)]
pub struct SimError {
    /// The timestep at which it failed (None: during set-up).
    pub step: Option<usize>,
    pub error: CallError,
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.step {
            Some(k) => write!(f, "at step {k}: {}", self.error),
            None => write!(f, "during set-up: {}", self.error),
        }
    }
}

fn apply(inst: &mut Instance, assignments: &[Assignment]) -> Result<(), CallError> {
    for a in assignments {
        match a {
            Assignment::F64(vr, v) => inst.set_f64(&[*vr], v)?,
            Assignment::I64(vr, v) => inst.set_i64(&[*vr], v)?,
        };
    }
    Ok(())
}

fn start(inst: &mut Instance, assignments: &[Assignment]) -> Result<(), CallError> {
    apply(inst, assignments)?;
    inst.enter_initialization(0.0)?;
    inst.exit_initialization()?;
    Ok(())
}

/// One `do_step` from `t`. A component that asks to end the simulation
/// (ABI 1.2) ends the trial normally when this is its `last` step and it
/// reached `t + h`; earlier, the trial lacks samples and fails with that reason.
fn step(inst: &mut Instance, t: f64, h: f64, last: bool, needed: f64) -> Result<(), CallError> {
    let Err(error) = inst.do_step(t, h) else {
        return Ok(());
    };
    match inst.terminate_requested() {
        Some(reached) if last && reached >= t + h - 1e-9 * h => Ok(()),
        Some(reached) => Err(CallError {
            message: format!(
                "it asked to end the simulation at t={reached}, but the scenario needs samples until t={needed}"
            ),
            ..error
        }),
        None => Err(error),
    }
}

/// Run the whole trial. `seed` decides the input weights and the input
/// generator's stream; nothing else is random on the host side. The nodes
/// are as the model gives them: sensor noise is the reader's, added by
/// [`super::run_shared_trial`].
pub fn simulate(plan: &Plan, seed: u64) -> Result<TrialData, SimError> {
    let setup = |error| SimError { step: None, error };
    let spec = &plan.spec;
    let mut rng = Xoshiro256StarStar::seed_from_u64(seed);
    // Draw the weights even when fixed ones are given, so the input seed
    // below does not depend on that choice.
    let mut weights: Vec<f64> = plan
        .driven
        .iter()
        .map(|_| rng.uniform(0.0, 1.0) * spec.drive.amplitude)
        .collect();
    if let Some(fixed) = &spec.drive.weights {
        weights.clone_from(fixed);
    }
    let input_seed = (rng.next_u64() >> 1) as i64;

    let mut model = Instance::new(&plan.model, "model").map_err(setup)?;
    start(&mut model, &plan.model_parameters).map_err(setup)?;
    let mut input = match &plan.input {
        Some(component) => {
            let mut input = Instance::new(component, "input").map_err(setup)?;
            let mut input_params = plan.input_parameters.clone();
            if let Some(vr) = plan.input_seed_vr {
                input_params.push(Assignment::I64(vr, vec![input_seed]));
            }
            start(&mut input, &input_params).map_err(setup)?;
            Some(input)
        }
        None => None,
    };
    let mut tasks = Vec::with_capacity(plan.tasks.len());
    for (i, task) in plan.tasks.iter().enumerate() {
        let mut inst = Instance::new(&task.component, &format!("task{i}")).map_err(setup)?;
        start(&mut inst, &task.parameters).map_err(setup)?;
        tasks.push(inst);
    }

    let steps = spec.phases.total();
    let samples = spec.timing.samples_per_step as usize;
    let per_sample = plan.nodes_per_sample();
    let tau = spec.timing.tau;
    let h = tau / samples as f64;
    let mut u = Vec::with_capacity(steps);
    let mut nodes = DMatrix::zeros(steps, samples * per_sample);
    let mut targets = DMatrix::zeros(steps, plan.target_count());

    let mut model_inputs = plan.model_inputs.clone();
    let mut readings: Vec<Vec<f64>> = plan.nodes.iter().map(|r| vec![0.0; r.length]).collect();
    let mut task_buffers: Vec<Vec<Vec<f64>>> = plan
        .tasks
        .iter()
        .map(|t| t.outputs.iter().map(|r| vec![0.0; r.length]).collect())
        .collect();
    let mut uk = [0.0];

    for k in 0..steps {
        let at = |error| SimError {
            step: Some(k),
            error,
        };
        match (&mut input, &plan.replay) {
            (Some(input), _) => {
                input.get_f64(&[plan.input_u_vr], &mut uk).map_err(at)?;
            }
            (None, Some(replay)) => uk[0] = replay[k],
            (None, None) => unreachable!("a plan has an input generator or a replay"),
        }
        u.push(uk[0]);
        for (&(slot, element), w) in plan.driven.iter().zip(&weights) {
            model_inputs[slot].1[element] = spec.drive.offset + w * uk[0] * spec.drive.unit;
        }
        for (vr, values) in &model_inputs {
            model.set_f64(&[*vr], values).map_err(at)?;
        }
        for j in 0..samples {
            // Time from integers, so a long run does not accumulate rounding.
            let t = (k * samples + j) as f64 * h;
            let last = k + 1 == steps && j + 1 == samples;
            step(&mut model, t, h, last, steps as f64 * tau).map_err(at)?;
            let mut col = j * per_sample;
            for (reading, buffer) in plan.nodes.iter().zip(readings.iter_mut()) {
                model.get_f64(&[reading.value_ref], buffer).map_err(at)?;
                for &e in &reading.elements {
                    nodes[(k, col)] = buffer[e];
                    col += 1;
                }
            }
        }
        let mut col = 0;
        for ((task, inst), buffers) in plan
            .tasks
            .iter()
            .zip(tasks.iter_mut())
            .zip(task_buffers.iter_mut())
        {
            inst.set_f64(&[task.input_vr], &uk).map_err(at)?;
            let (t, last) = (k as f64 * tau, k + 1 == steps);
            step(inst, t, tau, last, steps as f64 * tau).map_err(at)?;
            for (reading, buffer) in task.outputs.iter().zip(buffers.iter_mut()) {
                inst.get_f64(&[reading.value_ref], buffer).map_err(at)?;
                for &e in &reading.elements {
                    targets[(k, col)] = buffer[e];
                    col += 1;
                }
            }
        }
        if let Some(input) = &mut input {
            let (t, last) = (k as f64 * tau, k + 1 == steps);
            step(input, t, tau, last, steps as f64 * tau).map_err(at)?;
        }
    }
    Ok(TrialData {
        u,
        nodes,
        targets,
        weights,
        input_seed,
    })
}

/// The targets of `tasks` for the input stream `u` (rows = steps), each
/// task stepped with u_k as in [`simulate`]: how a recording, which has
/// its input but no task outputs, gets the same targets a simulation would.
pub fn task_targets(tasks: &[TaskPlan], u: &[f64], tau: f64) -> Result<DMatrix<f64>, SimError> {
    let setup = |error| SimError { step: None, error };
    let width: usize = tasks.iter().map(|t| t.names.len()).sum();
    let mut targets = DMatrix::zeros(u.len(), width);
    let mut col0 = 0;
    for (i, task) in tasks.iter().enumerate() {
        let mut inst = Instance::new(&task.component, &format!("task{i}")).map_err(setup)?;
        start(&mut inst, &task.parameters).map_err(setup)?;
        let mut buffers: Vec<Vec<f64>> = task.outputs.iter().map(|r| vec![0.0; r.length]).collect();
        for (k, &uk) in u.iter().enumerate() {
            let at = |error| SimError {
                step: Some(k),
                error,
            };
            inst.set_f64(&[task.input_vr], &[uk]).map_err(at)?;
            inst.do_step(k as f64 * tau, tau).map_err(at)?;
            let mut col = col0;
            for (reading, buffer) in task.outputs.iter().zip(buffers.iter_mut()) {
                inst.get_f64(&[reading.value_ref], buffer).map_err(at)?;
                for &e in &reading.elements {
                    targets[(k, col)] = buffer[e];
                    col += 1;
                }
            }
        }
        col0 += task.names.len();
    }
    Ok(targets)
}
