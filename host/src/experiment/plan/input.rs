//! The input stage: the generator of u_k, its parameters, and the seed
//! parameter the host sets per trial.

use super::model::with_parameters;
use super::{lookup, Assignment, Context};
use crate::plugin::Component;
use crate::scenario::ScenarioError;
use physrc_abi::{Causality, Role, VarType};

pub(super) struct Input {
    /// None when `replay` holds the input.
    pub component: Option<Component>,
    pub replay: Option<std::sync::Arc<Vec<f64>>>,
    pub parameters: Vec<Assignment>,
    pub seed_vr: Option<u32>,
    pub u_vr: u32,
}

pub(super) fn resolve(cx: &Context) -> Result<Input, ScenarioError> {
    let spec = &cx.point.spec;
    if let (Some(file), Some(column)) = (&spec.input.file, &spec.input.column) {
        return Ok(Input {
            component: None,
            replay: Some(std::sync::Arc::new(replay(cx, file, column)?)),
            parameters: Vec::new(),
            seed_vr: None,
            u_vr: 0,
        });
    }
    let component = lookup::component(cx, "input.plugin", &spec.input.plugin, Role::Input)?;
    let (component, parameters) =
        with_parameters(cx, component, &spec.input.parameters, "input.parameters")?;
    let desc = component.desc();
    let u = desc.variable("u").filter(|v| {
        v.causality == Causality::Output && v.var_type == VarType::F64 && v.length == 1
    });
    let u_vr = u
        .ok_or_else(|| {
            cx.err(
                "input.plugin",
                format!("input generator '{}' has no scalar f64 output 'u'", desc.id),
            )
        })?
        .value_ref;
    let seed_vr = desc
        .variable("seed")
        .filter(|v| {
            v.causality == Causality::Parameter && v.var_type == VarType::I64 && v.length == 1
        })
        .map(|v| v.value_ref);
    if seed_vr.is_some() && spec.input.parameters.contains_key("seed") {
        return Err(cx.err(
            "input.parameters.seed",
            "the input seed is derived per trial from the scenario seed; set the top-level 'seed' instead".into(),
        ));
    }
    Ok(Input {
        component: Some(component),
        replay: None,
        parameters,
        seed_vr,
        u_vr,
    })
}

/// The first washout + train + eval values of `column` in `file`, checked
/// finite; errors name the scenario key and the file, column and row.
fn replay(cx: &Context, file: &str, column: &str) -> Result<Vec<f64>, ScenarioError> {
    use crate::recorded::Table;
    let path = cx.scenario.dir().join(file);
    let located = |e: crate::recorded::DataError| cx.err("input.file", e.to_string());
    let table = Table::load(&path).map_err(located)?;
    let values = &table
        .numbers(column, "input.column")
        .map_err(located)?
        .values;
    let total = cx.point.spec.phases.total();
    if values.len() < total {
        let p = &cx.point.spec.phases;
        return Err(located(table.error(
            Some(column),
            None,
            format!(
                "has {} rows, fewer than the washout + train + eval = {} + {} + {} = {total} \
                 steps it must drive",
                values.len(),
                p.washout,
                p.train,
                p.eval
            ),
        )));
    }
    Ok(values[..total].to_vec())
}
