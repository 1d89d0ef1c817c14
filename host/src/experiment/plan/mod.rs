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
mod tasks;

use crate::plugin::{Component, SearchPath};
use crate::readout::LambdaChoice;
use crate::scenario::{CapacityGrid, Point, Scenario, ScenarioError, ScenarioSpec};

/// A parameter value ready to set.
#[derive(Debug, Clone)]
pub enum Assignment {
    F64(u32, Vec<f64>),
    I64(u32, Vec<i64>),
}

/// Elements read from one output each step: (value ref, resolved length,
/// elements), for readout nodes and task targets alike.
pub type Reading = (u32, usize, Vec<usize>);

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
    pub input: Component,
    pub input_parameters: Vec<Assignment>,
    pub input_seed_vr: Option<u32>,
    pub input_u_vr: u32,
    pub tasks: Vec<TaskPlan>,
    pub lambda: LambdaChoice,
}

impl Plan {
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

    let lambda = match spec.readout.lambda {
        crate::scenario::Lambda::Auto => LambdaChoice::Auto {
            grid: crate::readout::default_grid(),
            folds: spec.readout.folds,
        },
        crate::scenario::Lambda::Fixed(x) => LambdaChoice::Fixed(x),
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
        input_parameters: input.parameters,
        input_seed_vr: input.seed_vr,
        input_u_vr: input.u_vr,
        tasks,
        lambda,
    })
}
