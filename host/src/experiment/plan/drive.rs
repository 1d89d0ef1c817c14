//! The drive stage: which model input elements the input stream drives,
//! and the fixed weights if the scenario gives them.

use super::Context;
use crate::plugin::Component;
use crate::scenario::ScenarioError;
use physrc_abi::{Causality, VarType};

/// (index into the model's inputs, element) per driven input.
pub(super) fn resolve(
    cx: &Context,
    model: &Component,
    inputs: &[(u32, Vec<f64>)],
) -> Result<Vec<(usize, usize)>, ScenarioError> {
    let spec = &cx.point.spec;
    let mut driven = Vec::new();
    for (i, name) in spec.drive.inputs.iter().enumerate() {
        let key = format!("drive.inputs.{i}");
        let (var, element) = model.desc().address(name).map_err(|e| cx.err(&key, e))?;
        if var.causality != Causality::Input || var.var_type != VarType::F64 {
            return Err(cx.err(
                &key,
                format!("'{}' is not an f64 input of '{}'", var.name, model.id()),
            ));
        }
        let slot = inputs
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
            return Err(cx.err(
                "drive.weights",
                format!(
                    "{} weights given for {} driven inputs",
                    weights.len(),
                    driven.len()
                ),
            ));
        }
        if let Some(w) = weights.iter().find(|w| !w.is_finite()) {
            return Err(cx.err("drive.weights", format!("weights must be finite, got {w}")));
        }
    }
    Ok(driven)
}
