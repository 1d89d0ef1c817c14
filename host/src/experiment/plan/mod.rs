//! Resolve one grid point of a scenario against the plugins, one stage per
//! module: [`model`] (component, parameters, structural lengths), [`drive`]
//! (driven inputs and weights), [`nodes`] (readout outputs), [`input`] (the
//! generator), [`tasks`] (selected targets) and [`budget`] (memory and
//! feature limits). Every mismatch is reported at the scenario key that
//! caused it. `physrc run` plans every point before any trial runs but
//! keeps no plan: each trial plans its point again (cheap, libraries are
//! opened once per process), so memory does not grow with the grid.

mod assign;
mod budget;
mod drive;
mod input;
mod lookup;
mod model;
mod nodes;
mod select;
pub(crate) use select::selection;
mod tasks;

use super::noise::NodeNoise;
use crate::plugin::{Component, SearchPath};
use crate::readout::{CvRule, LambdaChoice, RidgeOptions, Solver, DEFAULT_NOISE_FLOOR};
use crate::scenario::{CapacityGrid, Point, Scenario, ScenarioError, ScenarioSpec};

/// A parameter value ready to set.
#[derive(Debug, Clone)]
pub enum Assignment {
    F64(u32, Vec<f64>),
    I64(u32, Vec<i64>),
}

/// Elements read from one output each step, for readout nodes and task
/// targets alike.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Reading {
    pub value_ref: u32,
    /// The output's length at the resolved structure (the buffer read into).
    pub length: usize,
    /// The elements taken from it, in selection order.
    pub elements: Vec<usize>,
}

/// A task component and how its selected outputs become named targets.
#[derive(Debug, Clone)]
pub struct TaskPlan {
    pub component: Component,
    pub parameters: Vec<Assignment>,
    pub input_vr: u32,
    /// The outputs read, in selection order; one target column per element.
    pub outputs: Vec<Reading>,
    /// One name per target column, the plugin's element names.
    pub names: Vec<String>,
    pub capacity: Option<CapacityGrid>,
    /// The task's label in records: the plugin id, made unique.
    pub label: String,
}

/// One grid point, resolved.
#[derive(Debug, Clone)]
pub struct Plan {
    pub spec: ScenarioSpec,
    pub model: Component,
    pub model_parameters: Vec<Assignment>,
    /// Every f64 model input, with the buffer the host sets each step
    /// (start values, driven elements overwritten).
    pub model_inputs: Vec<(u32, Vec<f64>)>,
    /// (index into `model_inputs`, element) per driven input.
    pub driven: Vec<(usize, usize)>,
    /// Per readout output, the elements read.
    pub nodes: Vec<Reading>,
    pub node_names: Vec<String>,
    /// The input generator; None when `replay` holds u_k.
    pub input: Option<Component>,
    /// u_k replayed from `[input] file` (one value per step), shared by
    /// the point's trials.
    pub replay: Option<std::sync::Arc<Vec<f64>>>,
    pub input_parameters: Vec<Assignment>,
    pub input_seed_vr: Option<u32>,
    pub input_u_vr: u32,
    pub tasks: Vec<TaskPlan>,
    /// λ choice, noise floor and solver of the readout (and of the
    /// input-only baseline).
    pub readout: RidgeOptions,
    /// Sensor noise on the nodes, if the scenario declares it.
    pub noise: Option<NodeNoise>,
}

/// What a trial's outputs (dumps, series, saved readouts) read of its
/// plan; a recording has one too, without a body.
#[derive(Clone, Copy)]
pub struct Layout<'a> {
    pub spec: &'a ScenarioSpec,
    pub node_names: &'a [String],
    pub tasks: &'a [TaskPlan],
}

impl Layout<'_> {
    /// Names of the target columns, in order.
    pub fn target_names(&self) -> Vec<String> {
        self.tasks
            .iter()
            .flat_map(|t| t.names.iter().cloned())
            .collect()
    }
}

impl Plan {
    pub fn layout(&self) -> Layout<'_> {
        Layout {
            spec: &self.spec,
            node_names: &self.node_names,
            tasks: &self.tasks,
        }
    }

    pub fn nodes_per_sample(&self) -> usize {
        self.node_names.len()
    }

    pub fn target_count(&self) -> usize {
        self.tasks.iter().map(|t| t.names.len()).sum()
    }
}

/// What every stage needs: the scenario, the point and the search path,
/// and errors located at the scenario key (or its sweep override).
pub(super) struct Context<'a> {
    pub scenario: &'a Scenario,
    pub point: &'a Point,
    pub search: &'a SearchPath,
}

impl Context<'_> {
    pub fn err(&self, key: &str, reason: String) -> ScenarioError {
        let key = self.scenario.override_key(key, &self.point.values);
        self.scenario.error(&key, reason)
    }
}

/// Resolve a point. Plugins are looked up with the scenario's folder first
/// on the search path; a path is relative to the scenario file.
pub fn plan(
    scenario: &Scenario,
    point: &Point,
    search: &SearchPath,
) -> Result<Plan, ScenarioError> {
    let cx = Context {
        scenario,
        point,
        search,
    };
    let spec = &point.spec;
    let model::Model {
        component: model,
        parameters: model_parameters,
        inputs: model_inputs,
    } = model::resolve(&cx)?;
    let driven = drive::resolve(&cx, &model, &model_inputs)?;
    let (nodes, node_names) = nodes::resolve(&cx, &model)?;
    let input = input::resolve(&cx)?;
    let tasks = tasks::resolve(&cx)?;
    budget::check(&cx, node_names.len(), &tasks)?;

    let readout = readout_options(spec);
    let noise = match &spec.readout.noise {
        None => None,
        Some(n) => Some(match (&n.std, n.relative) {
            (Some(crate::scenario::NoiseStd::One(v)), _) => NodeNoise::Absolute {
                std: vec![*v; node_names.len()],
                seed: n.seed,
            },
            (Some(crate::scenario::NoiseStd::PerNode(v)), _) => {
                if v.len() != node_names.len() {
                    return Err(cx.err(
                        "readout.noise.std",
                        format!(
                            "gives {} standard deviations for {} node variables ({})",
                            v.len(),
                            node_names.len(),
                            node_names.join(", ")
                        ),
                    ));
                }
                NodeNoise::Absolute {
                    std: v.clone(),
                    seed: n.seed,
                }
            }
            (None, Some(fraction)) => NodeNoise::Relative {
                fraction,
                seed: n.seed,
            },
            (None, None) => unreachable!("validated: one of std and relative"),
        }),
    };

    Ok(Plan {
        spec: spec.clone(),
        model,
        model_parameters,
        model_inputs,
        driven,
        nodes,
        node_names,
        input: input.component,
        replay: input.replay,
        input_parameters: input.parameters,
        input_seed_vr: input.seed_vr,
        input_u_vr: input.u_vr,
        tasks,
        readout,
        noise,
    })
}

/// The readout's λ choice, noise floor and solver as the scenario sets them.
fn readout_options(spec: &ScenarioSpec) -> RidgeOptions {
    let lambda = match spec.readout.lambda {
        crate::scenario::Lambda::Auto => LambdaChoice::Auto {
            grid: crate::readout::default_grid(),
            folds: spec.readout.folds,
            rule: match spec.readout.cv {
                crate::scenario::CvRuleSpec::Min => CvRule::Minimum,
                crate::scenario::CvRuleSpec::OneSe => CvRule::OneStandardError,
            },
        },
        crate::scenario::Lambda::Fixed(x) => LambdaChoice::Fixed(x),
    };
    RidgeOptions {
        lambda,
        noise_floor: spec.readout.noise_floor.unwrap_or(DEFAULT_NOISE_FLOOR),
        solver: match spec.readout.solver {
            crate::scenario::SolverSpec::Gram => Solver::Gram,
            crate::scenario::SolverSpec::Svd => Solver::Svd,
        },
    }
}

/// The stages a recording needs (it has no body, input generator or
/// drive): its tasks and the readout's options, with the same located
/// errors. Sensor noise is not among them: a recording has its own.
pub fn plan_tasks(
    scenario: &Scenario,
    point: &Point,
    search: &SearchPath,
) -> Result<(Vec<TaskPlan>, RidgeOptions), ScenarioError> {
    let cx = Context {
        scenario,
        point,
        search,
    };
    Ok((tasks::resolve(&cx)?, readout_options(&point.spec)))
}
