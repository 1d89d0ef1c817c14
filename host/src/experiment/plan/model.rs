//! The model stage: the body component, its parameters, and its variable
//! table at the structural parameter values the scenario sets (so every
//! later stage sees the resolved array lengths).

use super::assign::{assignments, structure};
use super::{lookup, Assignment, Context};
use crate::plugin::{Component, Start};
use crate::scenario::ScenarioError;
use physrc_abi::{Causality, Role, VarType};

pub(super) struct Model {
    pub component: Component,
    pub parameters: Vec<Assignment>,
    /// Every f64 input with its start values, at the resolved lengths.
    pub inputs: Vec<(u32, Vec<f64>)>,
}

pub(super) fn resolve(cx: &Context) -> Result<Model, ScenarioError> {
    let spec = &cx.point.spec;
    let component = lookup::component(cx, "model.plugin", &spec.model.plugin, Role::Model)?;
    let (component, parameters) =
        with_parameters(cx, component, &spec.model.parameters, "model.parameters")?;
    let inputs = component
        .desc()
        .with_causality(Causality::Input)
        .filter(|v| v.var_type == VarType::F64)
        .map(|v| {
            let start = match &v.start {
                Start::F64(x) => x.clone(),
                Start::I64(x) => x.iter().map(|&i| i as f64).collect(),
            };
            (v.value_ref, start)
        })
        .collect();
    Ok(Model {
        component,
        parameters,
        inputs,
    })
}

/// Typed assignments for a component's parameter table, and the component
/// at the structural values among them (a value out of range is an error
/// at that parameter's key).
pub(super) fn with_parameters(
    cx: &Context,
    component: Component,
    values: &std::collections::BTreeMap<String, toml::Value>,
    base: &str,
) -> Result<(Component, Vec<Assignment>), ScenarioError> {
    let parameters = assignments(component.desc(), values, base, &|k, r| cx.err(k, r))?;
    let structure = structure(component.desc(), &parameters);
    let resolved = component.with_structure(&structure).map_err(|e| {
        // The refusal names no key, so find it by the values: the first
        // structural parameter whose value, added to those before it, is
        // refused is the one the error is about (a structure refused only
        // as a whole is reported at `base`).
        let failing = (1..=structure.len())
            .find(|&n| component.with_structure(&structure[..n]).is_err())
            .and_then(|n| {
                let vr = structure[n - 1].0;
                component
                    .desc()
                    .variables
                    .iter()
                    .find(|v| v.value_ref == vr)
            });
        match failing {
            Some(v) => cx.err(&format!("{base}.{}", v.name), e),
            None => cx.err(base, e),
        }
    })?;
    Ok((resolved, parameters))
}
