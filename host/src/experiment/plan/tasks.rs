//! The tasks stage: each task component, its parameters, and the targets
//! selected from its outputs. Targets carry the plugin's own element names
//! (`NARMA2`, `p[7]`), so a scenario selects them but cannot rename them.

use super::model::with_parameters;
use super::{lookup, select, Context, TaskPlan};
use crate::scenario::ScenarioError;
use physrc_abi::{Causality, Role, VarType};
use std::collections::BTreeMap;

pub(super) fn resolve(cx: &Context) -> Result<Vec<TaskPlan>, ScenarioError> {
    let mut tasks = Vec::new();
    let mut labels: BTreeMap<String, usize> = BTreeMap::new();
    for (i, task) in cx.point.spec.tasks.iter().enumerate() {
        let base = format!("task.{i}");
        if task.names.is_some() {
            return Err(cx.err(
                &format!("{base}.names"),
                "'names' relabelled outputs by position and could mislabel them; targets are \
                 now named by the plugin: select them with 'outputs' instead, e.g. \
                 outputs = [\"NARMA2\", \"NARMA10\"] (leave it out for all)"
                    .into(),
            ));
        }
        let component = lookup::component(cx, &format!("{base}.plugin"), &task.plugin, Role::Task)?;
        let (component, parameters) = with_parameters(
            cx,
            component,
            &task.parameters,
            &format!("{base}.parameters"),
        )?;
        let desc = component.desc();
        let input_vr = desc
            .variable("u")
            .filter(|v| {
                v.causality == Causality::Input && v.var_type == VarType::F64 && v.length == 1
            })
            .ok_or_else(|| {
                cx.err(
                    &format!("{base}.plugin"),
                    format!("task '{}' has no scalar f64 input 'u'", desc.id),
                )
            })?
            .value_ref;
        // Leaving `outputs` out selects every f64 output, in table order.
        let all: Vec<String>;
        let (selectors, key): (&[String], String) = match &task.outputs {
            Some(list) => (list, format!("{base}.outputs")),
            None => {
                all = desc
                    .with_causality(Causality::Output)
                    .filter(|v| v.var_type == VarType::F64)
                    .map(|v| v.name.clone())
                    .collect();
                (&all, format!("{base}.plugin"))
            }
        };
        let mut outputs = Vec::new();
        let mut names: Vec<String> = Vec::new();
        for (j, text) in selectors.iter().enumerate() {
            let at = if task.outputs.is_some() {
                format!("{key}.{j}")
            } else {
                key.clone()
            };
            let (reading, element_names) =
                select::output(desc, text).map_err(|e| cx.err(&at, e))?;
            if let Some(twice) = element_names.iter().find(|n| names.contains(n)) {
                return Err(cx.err(&at, format!("target '{twice}' is selected twice")));
            }
            outputs.push(reading);
            names.extend(element_names);
        }
        if names.is_empty() {
            return Err(cx.err(&key, format!("task '{}' has no f64 outputs", desc.id)));
        }
        let width = names.len();
        if let Some(grid) = task.capacity {
            let cells = grid.degrees.checked_mul(grid.delays);
            if cells != Some(width) {
                return Err(cx.err(
                    &format!("{base}.capacity"),
                    format!(
                        "degrees × delays = {} × {} but {width} targets of task '{}' are selected",
                        grid.degrees, grid.delays, desc.id
                    ),
                ));
            }
        }
        let n = labels.entry(desc.id.clone()).or_insert(0);
        *n += 1;
        let label = if *n == 1 {
            desc.id.clone()
        } else {
            format!("{}#{n}", desc.id)
        };
        tasks.push(TaskPlan {
            input_vr,
            outputs,
            names,
            capacity: task.capacity,
            label,
            component,
            parameters,
        });
    }
    disambiguate(&mut tasks);
    Ok(tasks)
}

/// A target name that two tasks share (the same plugin twice, say) gets its
/// task's label in front, so every target column has its own name.
fn disambiguate(tasks: &mut [TaskPlan]) {
    let mut count: BTreeMap<String, usize> = BTreeMap::new();
    for name in tasks.iter().flat_map(|t| t.names.iter()) {
        *count.entry(name.clone()).or_insert(0) += 1;
    }
    for task in tasks {
        for name in &mut task.names {
            if count[name.as_str()] > 1 {
                *name = format!("{}.{name}", task.label);
            }
        }
    }
}
