//! Resolve one grid point of a scenario against the plugins: find each
//! component, check its role, map parameter values, driven inputs, readout
//! nodes and task targets to value references. Every mismatch is reported
//! at the scenario key that caused it. A plan is built once per point and
//! shared by its trials.

use crate::plugin::{
    parse_address, Component, ComponentDesc, Library, PluginError, SearchPath, VarDesc,
};
use crate::readout::LambdaChoice;
use crate::scenario::{CapacityGrid, Point, Scenario, ScenarioError, ScenarioSpec};
use physrc_abi::{Causality, Role, VarType};
use std::collections::BTreeMap;
use std::path::Path;

/// A parameter value ready to set.
#[derive(Debug, Clone)]
pub enum Assignment {
    F64(u32, Vec<f64>),
    I64(u32, Vec<i64>),
}

/// A task component and how its outputs become named targets.
#[derive(Debug, Clone)]
pub struct TaskPlan {
    pub component: Component,
    pub parameters: Vec<Assignment>,
    pub input_vr: u32,
    /// (value ref, length) of every f64 output, in table order.
    pub outputs: Vec<(u32, usize)>,
    /// One name per target column.
    pub names: Vec<String>,
    pub capacity: Option<CapacityGrid>,
    /// The task's label in records: the plugin id, made unique.
    pub label: String,
}

/// Most node samples (or targets) one trial may hold: 4 GB of f64.
pub const MAX_TRIAL_VALUES: usize = 500_000_000;

/// Most readout features (samples per step × nodes).
pub const MAX_FEATURES: usize = 5_000;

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
    /// (value ref, length, elements read) per readout output.
    pub nodes: Vec<(u32, usize, Vec<usize>)>,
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

/// Resolve a point. Plugins are looked up with the scenario's folder first
/// on the search path; a path is relative to the scenario file.
pub fn plan(
    scenario: &Scenario,
    point: &Point,
    search: &SearchPath,
) -> Result<Plan, ScenarioError> {
    let spec = &point.spec;
    let key_of = |key: &str| scenario.override_key(key, &point.values);
    let err = |key: &str, reason: String| scenario.error(&key_of(key), reason);

    let resolve = |key: &str, name: &str, role: Role| -> Result<Component, ScenarioError> {
        let name = if crate::plugin::looks_like_path(name) && Path::new(name).is_relative() {
            scenario.dir().join(name).to_string_lossy().into_owned()
        } else {
            name.to_string()
        };
        let component = search
            .resolve(&name)
            .map_err(|e| err(key, explain_not_found(search, &name, e)))?;
        if component.desc().role != role {
            let article = if role == Role::Input { "an" } else { "a" };
            return Err(err(
                key,
                format!(
                    "'{}' is a {} plugin, this slot needs {article} {role} plugin",
                    component.id(),
                    component.desc().role
                ),
            ));
        }
        Ok(component)
    };

    let model = resolve("model.plugin", &spec.model.plugin, Role::Model)?;
    let model_parameters = assignments(
        model.desc(),
        &spec.model.parameters,
        "model.parameters",
        &err,
    )?;

    let model_inputs: Vec<(u32, Vec<f64>)> = model
        .desc()
        .with_causality(Causality::Input)
        .filter(|v| v.var_type == VarType::F64)
        .map(|v| (v.value_ref, start_f64(v)))
        .collect();
    let mut driven = Vec::new();
    for (i, name) in spec.drive.inputs.iter().enumerate() {
        let key = format!("drive.inputs.{i}");
        let (var, element) = model.desc().address(name).map_err(|e| err(&key, e))?;
        if var.causality != Causality::Input || var.var_type != VarType::F64 {
            return Err(err(
                &key,
                format!("'{}' is not an f64 input of '{}'", var.name, model.id()),
            ));
        }
        let slot = model_inputs
            .iter()
            .position(|(vr, _)| *vr == var.value_ref)
            .expect("inputs listed");
        match element {
            Some(e) => driven.push((slot, e)),
            None => driven.extend((0..var.length).map(|e| (slot, e))),
        }
    }

    if let Some(weights) = &spec.drive.weights {
        if weights.len() != driven.len() {
            return Err(err(
                "drive.weights",
                format!(
                    "{} weights given for {} driven inputs",
                    weights.len(),
                    driven.len()
                ),
            ));
        }
        if let Some(w) = weights.iter().find(|w| !w.is_finite()) {
            return Err(err(
                "drive.weights",
                format!("weights must be finite, got {w}"),
            ));
        }
    }

    let mut nodes = Vec::new();
    let mut node_names = Vec::new();
    for (i, text) in spec.readout.nodes.iter().enumerate() {
        let key = format!("readout.nodes.{i}");
        let (var, elements) = node_selection(model.desc(), text).map_err(|e| err(&key, e))?;
        if var.causality != Causality::Output || var.var_type != VarType::F64 {
            return Err(err(
                &key,
                format!("'{}' is not an f64 output of '{}'", var.name, model.id()),
            ));
        }
        node_names.extend(elements.iter().map(|e| {
            if var.length == 1 {
                var.name.clone()
            } else {
                format!("{}[{e}]", var.name)
            }
        }));
        nodes.push((var.value_ref, var.length, elements));
    }

    let input = resolve("input.plugin", &spec.input.plugin, Role::Input)?;
    let input_parameters = assignments(
        input.desc(),
        &spec.input.parameters,
        "input.parameters",
        &err,
    )?;
    let u = input.desc().variable("u").filter(|v| {
        v.causality == Causality::Output && v.var_type == VarType::F64 && v.length == 1
    });
    let input_u_vr = u
        .ok_or_else(|| {
            err(
                "input.plugin",
                format!(
                    "input generator '{}' has no scalar f64 output 'u'",
                    input.id()
                ),
            )
        })?
        .value_ref;
    let input_seed_vr = input
        .desc()
        .variable("seed")
        .filter(|v| {
            v.causality == Causality::Parameter && v.var_type == VarType::I64 && v.length == 1
        })
        .map(|v| v.value_ref);
    if input_seed_vr.is_some() && spec.input.parameters.contains_key("seed") {
        return Err(err(
            "input.parameters.seed",
            "the input seed is derived per trial from the scenario seed; set the top-level 'seed' instead".into(),
        ));
    }

    let mut tasks = Vec::new();
    let mut labels: BTreeMap<String, usize> = BTreeMap::new();
    for (i, task) in spec.tasks.iter().enumerate() {
        let base = format!("task.{i}");
        let component = resolve(&format!("{base}.plugin"), &task.plugin, Role::Task)?;
        let parameters = assignments(
            component.desc(),
            &task.parameters,
            &format!("{base}.parameters"),
            &err,
        )?;
        let desc = component.desc();
        let input_vr = desc
            .variable("u")
            .filter(|v| {
                v.causality == Causality::Input && v.var_type == VarType::F64 && v.length == 1
            })
            .ok_or_else(|| {
                err(
                    &format!("{base}.plugin"),
                    format!("task '{}' has no scalar f64 input 'u'", desc.id),
                )
            })?
            .value_ref;
        let outputs: Vec<(u32, usize)> = desc
            .with_causality(Causality::Output)
            .filter(|v| v.var_type == VarType::F64)
            .map(|v| (v.value_ref, v.length))
            .collect();
        let width: usize = outputs.iter().map(|(_, l)| l).sum();
        if width == 0 {
            return Err(err(
                &format!("{base}.plugin"),
                format!("task '{}' has no f64 outputs", desc.id),
            ));
        }
        let n = labels.entry(desc.id.clone()).or_insert(0);
        *n += 1;
        let label = if *n == 1 {
            desc.id.clone()
        } else {
            format!("{}#{n}", desc.id)
        };
        let names = if task.names.is_empty() {
            desc.with_causality(Causality::Output)
                .filter(|v| v.var_type == VarType::F64)
                .flat_map(|v| {
                    ComponentDesc::element_names(v)
                        .into_iter()
                        .map(|e| format!("{label}.{e}"))
                })
                .collect()
        } else if task.names.len() == width {
            task.names.clone()
        } else {
            return Err(err(
                &format!("{base}.names"),
                format!(
                    "{} names given, task '{}' has {width} output values",
                    task.names.len(),
                    desc.id
                ),
            ));
        };
        if let Some(grid) = task.capacity {
            let cells = grid.degrees.checked_mul(grid.delays);
            if cells != Some(width) {
                return Err(err(
                    &format!("{base}.capacity"),
                    format!(
                        "degrees × delays = {} × {} but task '{}' has {width} output values",
                        grid.degrees, grid.delays, desc.id
                    ),
                ));
            }
        }
        tasks.push(TaskPlan {
            component,
            parameters,
            input_vr,
            outputs,
            names,
            capacity: task.capacity,
            label,
        });
    }

    // Every node sample and target of a trial is kept in memory until the
    // readout is fitted: refuse sizes that cannot fit rather than abort.
    let steps = spec.phases.total();
    let samples = spec.timing.samples_per_step as usize;
    let node_values = steps
        .saturating_mul(samples)
        .saturating_mul(node_names.len());
    if node_values > MAX_TRIAL_VALUES {
        return Err(err(
            "readout.nodes",
            format!(
                "a trial would keep {steps} steps × {samples} samples × {} nodes = {node_values} \
                 values ({:.1} GB); at most {MAX_TRIAL_VALUES}: shorten the phases, sample less \
                 often or read fewer nodes",
                node_names.len(),
                node_values as f64 * 8e-9
            ),
        ));
    }
    let features = samples.saturating_mul(node_names.len());
    if features > MAX_FEATURES {
        return Err(err(
            "readout.nodes",
            format!(
                "{samples} samples × {} nodes = {features} readout features; at most \
                 {MAX_FEATURES} (the ridge readout works on a features × features matrix)",
                node_names.len()
            ),
        ));
    }
    let targets: usize = tasks.iter().map(|t| t.names.len()).sum();
    let target_values = steps.saturating_mul(targets);
    if target_values > MAX_TRIAL_VALUES {
        return Err(err(
            "task",
            format!(
                "a trial would keep {steps} steps × {targets} targets = {target_values} values \
                 ({:.1} GB); at most {MAX_TRIAL_VALUES}",
                target_values as f64 * 8e-9
            ),
        ));
    }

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
        input,
        input_parameters,
        input_seed_vr,
        input_u_vr,
        tasks,
        lambda,
    })
}

/// The message for a plugin that cannot be resolved. A library named like
/// the id that fails to load (e.g. built for another ABI major) is the
/// likely culprit, so say why it failed instead of only "not found"; for a
/// mistyped id, suggest the closest one found.
fn explain_not_found(search: &SearchPath, name: &str, error: PluginError) -> String {
    let PluginError::NotFound { found, .. } = &error else {
        return error.to_string();
    };
    let conventional = format!(
        "{}{}{}",
        std::env::consts::DLL_PREFIX,
        name.replace('-', "_"),
        crate::plugin::LIBRARY_SUFFIX
    );
    for dir in &search.dirs {
        let path = dir.join(&conventional);
        if path.is_file() {
            if let Err(e) = Library::open(&path) {
                return e.to_string();
            }
        }
    }
    let closest = found
        .split(", ")
        .filter(|c| *c != "none")
        .map(|c| (edit_distance(c, name), c))
        .min()
        .filter(|(d, c)| *d <= 2.max(c.len() / 3));
    match closest {
        Some((_, c)) => format!("{error}; did you mean '{c}'?"),
        None => error.to_string(),
    }
}

/// Levenshtein distance, for "did you mean".
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (diagonal + usize::from(ca != *cb))
                .min(row[j] + 1)
                .min(above + 1);
            diagonal = above;
        }
    }
    row[b.len()]
}

fn start_f64(v: &VarDesc) -> Vec<f64> {
    match &v.start {
        crate::plugin::Start::F64(x) => x.clone(),
        crate::plugin::Start::I64(x) => x.iter().map(|&i| i as f64).collect(),
    }
}

/// `name`, `name[i]` or `name[a..b]` (half-open) → variable and elements.
fn node_selection<'a>(
    desc: &'a ComponentDesc,
    text: &str,
) -> Result<(&'a VarDesc, Vec<usize>), String> {
    if let Some((name, range)) = text.split_once('[').filter(|(_, r)| r.contains("..")) {
        let inner = range
            .strip_suffix(']')
            .ok_or_else(|| format!("'{text}': expected name[a..b]"))?;
        let (a, b) = inner.split_once("..").expect("checked");
        let parse = |s: &str| {
            s.trim()
                .parse::<usize>()
                .map_err(|_| format!("'{text}': '{s}' is not an index"))
        };
        let (a, b) = (parse(a)?, parse(b)?);
        let (var, _) = desc.address(name)?;
        if a >= b || b > var.length {
            return Err(format!(
                "'{text}': range must satisfy a < b <= {} (the length of '{name}')",
                var.length
            ));
        }
        return Ok((var, (a..b).collect()));
    }
    parse_address(text)?;
    let (var, element) = desc.address(text)?;
    Ok((
        var,
        element.map_or_else(|| (0..var.length).collect(), |e| vec![e]),
    ))
}

/// Convert the scenario's parameter table to typed assignments, checking
/// each name, causality, type and length.
fn assignments(
    desc: &ComponentDesc,
    values: &BTreeMap<String, toml::Value>,
    base: &str,
    err: &dyn Fn(&str, String) -> ScenarioError,
) -> Result<Vec<Assignment>, ScenarioError> {
    let mut out = Vec::new();
    for (name, value) in values {
        let key = format!("{base}.{name}");
        let var = desc.variable(name).ok_or_else(|| {
            let known: Vec<&str> = desc
                .with_causality(Causality::Parameter)
                .map(|v| v.name.as_str())
                .collect();
            err(
                &key,
                format!(
                    "'{}' has no parameter '{name}' (its parameters: {})",
                    desc.id,
                    known.join(", ")
                ),
            )
        })?;
        if var.causality != Causality::Parameter {
            return Err(err(
                &key,
                format!(
                    "'{name}' is an {} of '{}', not a parameter",
                    var.causality, desc.id
                ),
            ));
        }
        let items: Vec<&toml::Value> = match value {
            toml::Value::Array(a) => a.iter().collect(),
            v => vec![v],
        };
        if items.len() != 1 && items.len() != var.length {
            return Err(err(
                &key,
                format!(
                    "'{name}' has {} element(s), {} given",
                    var.length,
                    items.len()
                ),
            ));
        }
        let broadcast = |n: usize| {
            if items.len() == 1 {
                vec![items[0]; n]
            } else {
                items.clone()
            }
        };
        match var.var_type {
            VarType::F64 => {
                let mut v = Vec::with_capacity(var.length);
                for item in broadcast(var.length) {
                    v.push(match item {
                        toml::Value::Float(x) if x.is_finite() => *x,
                        toml::Value::Integer(i) => *i as f64,
                        other => {
                            return Err(err(
                                &key,
                                format!("'{name}' takes finite numbers, got {other}"),
                            ))
                        }
                    });
                }
                out.push(Assignment::F64(var.value_ref, v));
            }
            VarType::I64 => {
                let mut v = Vec::with_capacity(var.length);
                for item in broadcast(var.length) {
                    v.push(match item {
                        toml::Value::Integer(i) => *i,
                        other => {
                            return Err(err(&key, format!("'{name}' takes integers, got {other}")))
                        }
                    });
                }
                out.push(Assignment::I64(var.value_ref, v));
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::edit_distance;

    #[test]
    fn edit_distance_counts_single_character_edits() {
        assert_eq!(edit_distance("dealy-line", "delay-line"), 2);
        assert_eq!(edit_distance("esn", "esn"), 0);
        assert_eq!(edit_distance("", "narma"), 5);
        assert_eq!(edit_distance("cc-arm", "cog-arm"), 2);
    }
}
