//! The static check of a component's descriptor: what the loader does not
//! already refuse (codes, NULL tables) but the header still requires, and
//! what the host relies on when it addresses variables by name.

use super::CheckResult;
use crate::plugin::{Component, Start};
use physrc_abi::{ffi, Causality, Role, VarType};
use std::collections::HashMap;

/// Every capability bit ABI 1.0 defines.
const KNOWN_CAPABILITIES: u64 = ffi::PHYSRC_CAP_STATE | ffi::PHYSRC_CAP_DETERMINISTIC;

pub fn descriptor(component: &Component) -> CheckResult {
    let d = component.desc();
    let mut problems = Vec::new();
    let mut notes = Vec::new();

    if d.id.is_empty() {
        problems.push("the id is empty".to_string());
    } else if !d
        .id
        .bytes()
        .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-')
    {
        problems.push(format!("id '{}' does not match [a-z0-9-]+", d.id));
    }
    if d.name.trim().is_empty() {
        problems.push("the human name is empty".into());
    }
    // FMI makes an FMU's `version` optional; the physrc header asks for one.
    let fmu = crate::fmi::is_fmu(component.library().path());
    let notes_of_fmu = if fmu {
        Some(crate::fmi::import_notes(component.library().path())?)
    } else {
        None
    };
    if d.version.trim().is_empty() {
        if fmu {
            notes.push("no version (optional in FMI)".to_string());
        } else {
            problems.push("the version is empty".into());
        }
    }
    let unknown = d.capabilities & !KNOWN_CAPABILITIES;
    if unknown != 0 {
        notes.push(format!(
            "capability bits {unknown:#x} are unknown to ABI 1.0"
        ));
    }

    let mut names: HashMap<&str, u32> = HashMap::new();
    let mut refs: HashMap<u32, &str> = HashMap::new();
    for v in &d.variables {
        if let Some(vr) = names.insert(&v.name, v.value_ref) {
            problems.push(format!(
                "duplicate variable name '{}' (value references {vr} and {})",
                v.name, v.value_ref
            ));
        }
        if let Some(first) = refs.insert(v.value_ref, &v.name) {
            problems.push(format!(
                "duplicate value reference {} (variables '{first}' and '{}')",
                v.value_ref, v.name
            ));
            // Keep the first name for a third duplicate's message.
            refs.insert(v.value_ref, first);
        }
        if let Some(bad) = bad_name(&v.name) {
            problems.push(format!("variable name '{}' {bad}", v.name));
        }
        if let Start::F64(start) = &v.start {
            if let Some(i) = start.iter().position(|x| !x.is_finite()) {
                let element = if v.length > 1 {
                    format!("{}[{i}]", v.name)
                } else {
                    v.name.clone()
                };
                problems.push(format!("start value of '{element}' is {}", start[i]));
            }
        }
    }
    problems.extend(raw_problems(component));

    let has = |causality: Causality, name: &str| {
        d.variables.iter().any(|v| {
            v.causality == causality
                && v.name == name
                && v.var_type == VarType::F64
                && v.length == 1
        })
    };
    match d.role {
        Role::Input if !has(Causality::Output, "u") => problems
            .push("an input generator must have a scalar f64 output 'u' (the input u_k)".into()),
        Role::Task if !has(Causality::Input, "u") => {
            problems.push("a task must have a scalar f64 input 'u' (the input u_k)".into())
        }
        _ => {}
    }
    if d.with_causality(Causality::Output).next().is_none() {
        let hidden: Vec<String> = notes_of_fmu
            .iter()
            .flat_map(|n| &n.skipped)
            .filter(|v| v.causality == "output")
            .map(|v| format!("{} '{}'", v.type_name, v.name))
            .collect();
        if hidden.is_empty() {
            problems.push("the component has no outputs".into());
        } else if problems.is_empty() {
            return super::not_applicable(format!(
                "the FMU's outputs are all of types physrc does not map ({}), so nothing can be read",
                hidden.join(", ")
            ));
        }
    }

    if problems.is_empty() {
        notes.insert(
            0,
            format!("{} variables, role {}", d.variables.len(), d.role),
        );
        Ok(notes.join("; "))
    } else {
        Err(problems.join("; "))
    }
}

/// Why a variable name cannot be used in host addresses (`name[i]`, CSV
/// headers, `--set NAME=VALUE`), if it cannot.
fn bad_name(name: &str) -> Option<&'static str> {
    if name.is_empty() {
        Some("is empty")
    } else if name.chars().any(char::is_whitespace) {
        Some("contains whitespace")
    } else if name.contains(['[', ']', ',', '=', '"']) {
        Some("contains one of [ ] , = \" (reserved for element addresses and tables)")
    } else {
        None
    }
}

/// Header rules only visible in the raw table: exactly one start pointer,
/// non-NULL unit and description strings.
fn raw_problems(component: &Component) -> Vec<String> {
    let mut problems = Vec::new();
    let raw = component.raw();
    // SAFETY: the loader checked the descriptor and its table are non-NULL
    // and large enough; they are static in the library `component` keeps loaded.
    let d = unsafe { &*raw.descriptor };
    if d.description.is_null() {
        problems.push("the description is NULL (use \"\")".into());
    }
    for (i, var) in component.desc().variables.iter().enumerate() {
        let v = unsafe { &*d.variables.add(i) };
        let other_start = match var.var_type {
            VarType::F64 => !v.start_i64.is_null(),
            VarType::I64 => !v.start_f64.is_null(),
        };
        if other_start {
            problems.push(format!(
                "variable '{}' is {} but also has start values of the other type",
                var.name, var.var_type
            ));
        }
        if v.unit.is_null() {
            problems.push(format!(
                "variable '{}': unit is NULL (use \"\" if dimensionless)",
                var.name
            ));
        }
        if v.description.is_null() {
            problems.push(format!("variable '{}': description is NULL", var.name));
        }
    }
    problems
}
