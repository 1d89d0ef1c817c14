//! The input stage: the generator of u_k, its parameters, and the seed
//! parameter the host sets per trial.

use super::model::with_parameters;
use super::{lookup, Assignment, Context};
use crate::plugin::Component;
use crate::scenario::ScenarioError;
use physrc_abi::{Causality, Role, VarType};

pub(super) struct Input {
    pub component: Component,
    pub parameters: Vec<Assignment>,
    pub seed_vr: Option<u32>,
    pub u_vr: u32,
}

pub(super) fn resolve(cx: &Context) -> Result<Input, ScenarioError> {
    let spec = &cx.point.spec;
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
        component,
        parameters,
        seed_vr,
        u_vr,
    })
}
