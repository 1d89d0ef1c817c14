//! A scenario's parameter table as typed assignments, checked against the
//! component's variable table (name, causality, type, length).

use super::Assignment;
use crate::plugin::ComponentDesc;
use crate::scenario::ScenarioError;
use physrc_abi::{Causality, VarType};
use std::collections::BTreeMap;

/// Convert the scenario's parameter table to typed assignments, checking
/// each name, causality, type and length.
pub(super) fn assignments(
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
    // Structural parameters first: setting one resets the arrays it sizes.
    out.sort_by_key(
        |a| !matches!(a, Assignment::I64(vr, _) if desc.structural().any(|s| s.value_ref == *vr)),
    );
    Ok(out)
}

/// The structural parameter values among `assignments` (ABI 1.1): what
/// [`crate::plugin::Component::with_structure`] takes.
pub(super) fn structure(desc: &ComponentDesc, assignments: &[Assignment]) -> Vec<(u32, i64)> {
    assignments
        .iter()
        .filter_map(|a| match a {
            Assignment::I64(vr, v) if desc.structural().any(|s| s.value_ref == *vr) => {
                v.first().map(|&n| (*vr, n))
            }
            _ => None,
        })
        .collect()
}
