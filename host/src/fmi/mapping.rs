//! The physrc variable table of an imported FMU: which FMI variables physrc
//! shows, under which names, value references, types and start values.

use super::model::{FmiVersion, FmuVar, Kind, ModelDescription};
use super::shim::ShimVar;
use crate::plugin::{ComponentDesc, Start, VarDesc};
use physrc_abi::{ffi, Causality, Role, VarType};
use std::collections::HashMap;

/// The physrc variable table of an FMU: FMI 3.0 variables one to one (value
/// references kept); FMI 2.0 `name[0]`…`name[n-1]` runs regrouped into one
/// array (value references numbered in table order).
pub fn map_variables(md: &ModelDescription) -> Result<(Vec<ShimVar>, ComponentDesc), String> {
    let mut vars: Vec<ShimVar> = Vec::new();
    let mut used = std::collections::HashSet::new();
    let (variables, lo_of) = int64_pairs(md)?;
    // The FMI value references one element of `v` contributes.
    let refs = |v: &FmuVar| match lo_of.get(&v.value_ref) {
        Some(lo) => vec![v.value_ref, *lo],
        None => vec![v.value_ref],
    };
    for v in &variables {
        if !used.insert((v.value_ref, v.kind.v2_space())) {
            continue; // an FMI 2.0 alias of a variable already mapped
        }
        let start = start_values(v)?;
        if md.version == FmiVersion::V2 {
            if let Some((base, index)) = element_of(&v.name) {
                if let Some(last) = vars.last_mut() {
                    if index > 0
                        && last.desc.name == base
                        && last.desc.length == index
                        && last.kind == v.kind
                        && last.desc.causality == v.causality
                    {
                        last.desc.length += 1;
                        last.fmi_vrs.extend(refs(v));
                        last.declared_start &= !v.start.is_empty();
                        match (&mut last.desc.start, start) {
                            (Start::F64(a), Start::F64(b)) => a.extend(b),
                            (Start::I64(a), Start::I64(b)) => a.extend(b),
                            _ => unreachable!("same kind"),
                        }
                        continue;
                    }
                }
                if index == 0 {
                    vars.push(shim_var(v, base, start, vars.len() as u32, refs(v)));
                    continue;
                }
            }
            let vr = vars.len() as u32;
            vars.push(shim_var(v, &v.name, start, vr, refs(v)));
        } else {
            vars.push(shim_var(v, &v.name, start, v.value_ref, refs(v)));
        }
    }
    let note = md.physrc.clone();
    let id = note.as_ref().map(|n| n.id.clone()).unwrap_or_else(|| {
        md.model_identifier
            .to_ascii_lowercase()
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
            .collect()
    });
    // A foreign FMU is a body, unless it looks like an input generator
    // (no inputs, an output `u`).
    let role = note.as_ref().map(|n| n.role).unwrap_or_else(|| {
        let inputs = vars.iter().any(|v| v.desc.causality == Causality::Input);
        let u = vars
            .iter()
            .any(|v| v.desc.causality == Causality::Output && v.desc.name == "u");
        if !inputs && u {
            Role::Input
        } else {
            Role::Model
        }
    });
    let mut capabilities = note
        .map(|n| n.capabilities & ffi::PHYSRC_CAP_DETERMINISTIC)
        .unwrap_or(0);
    if md.can_get_set_state && md.can_serialize_state {
        capabilities |= ffi::PHYSRC_CAP_STATE;
    }
    let desc = ComponentDesc {
        id,
        name: if md.model_name.is_empty() {
            md.model_identifier.clone()
        } else {
            md.model_name.clone()
        },
        version: md.component_version.clone(),
        description: md.description.clone(),
        role,
        capabilities,
        variables: vars.iter().map(|v| v.desc.clone()).collect(),
        dimensions: Vec::new(),
    };
    Ok((vars, desc))
}

/// FMI 2.0 FMUs physrc exported show each Int64 element as the Integers
/// `NAME.hi` then `NAME.lo` (`physrc_abi::int64_pair`): here each such pair
/// becomes one Int64 variable `NAME`, keyed by the `hi` reference, with the
/// `lo` reference returned beside it. Other FMUs, whose `.hi`/`.lo` names
/// may mean anything, are left as they are.
fn int64_pairs(md: &ModelDescription) -> Result<(Vec<FmuVar>, HashMap<u32, u32>), String> {
    let mut lo_of = HashMap::new();
    if md.version != FmiVersion::V2 || md.physrc.is_none() {
        return Ok((md.variables.clone(), lo_of));
    }
    let mut out = Vec::with_capacity(md.variables.len());
    let mut i = 0;
    while i < md.variables.len() {
        let v = &md.variables[i];
        let next = md.variables.get(i + 1);
        let pair = match (v.name.strip_suffix(".hi"), next) {
            (Some(base), Some(lo))
                if v.kind == Kind::Int32
                    && lo.kind == Kind::Int32
                    && lo.causality == v.causality
                    && lo.name.strip_suffix(".lo") == Some(base) =>
            {
                Some((base, lo))
            }
            _ => None,
        };
        let Some((base, lo)) = pair else {
            out.push(v.clone());
            i += 1;
            continue;
        };
        let word = |w: &FmuVar| -> Result<Option<i32>, String> {
            match w.start.first() {
                None => Ok(None),
                Some(s) => s.parse().map(Some).map_err(|_| {
                    format!(
                        "variable '{}': start value '{s}' is not a 32-bit Integer",
                        w.name
                    )
                }),
            }
        };
        let start = match (word(v)?, word(lo)?) {
            (Some(h), Some(l)) => vec![physrc_abi::int64_pair::join(h, l).to_string()],
            (None, None) => Vec::new(),
            _ => {
                return Err(format!(
                    "variables '{}' and '{}': one half of the Int64 '{base}' has a start value, the other not",
                    v.name, lo.name
                ))
            }
        };
        lo_of.insert(v.value_ref, lo.value_ref);
        // The export's description of a half ends with the variable's own.
        let description = v
            .description
            .split_once("unsigned 32 bits)")
            .map_or(v.description.as_str(), |(_, own)| {
                own.trim_start_matches(": ")
            })
            .to_string();
        out.push(FmuVar {
            name: base.to_string(),
            start,
            description,
            // One 64-bit value; `ShimVar::int64_pair` says it travels as two
            // Integers.
            kind: Kind::Int64,
            ..v.clone()
        });
        i += 2;
    }
    Ok((out, lo_of))
}

fn shim_var(v: &FmuVar, name: &str, start: Start, value_ref: u32, fmi_vrs: Vec<u32>) -> ShimVar {
    let int64_pair = fmi_vrs.len() == 2;
    ShimVar {
        desc: VarDesc {
            name: name.to_string(),
            value_ref,
            var_type: if v.kind == Kind::Float64 {
                VarType::F64
            } else {
                VarType::I64
            },
            causality: v.causality,
            length: match &start {
                Start::F64(s) => s.len(),
                Start::I64(s) => s.len(),
            },
            start,
            unit: v.unit.clone(),
            description: v.description.clone(),
            length_from: None,
            range: None,
        },
        fmi_vrs,
        kind: v.kind,
        declared_start: !v.start.is_empty(),
        int64_pair,
    }
}

/// `name[i]` → (`name`, i).
fn element_of(name: &str) -> Option<(&str, usize)> {
    let open = name.rfind('[')?;
    let index = name[open + 1..].strip_suffix(']')?.parse().ok()?;
    Some((&name[..open], index))
}

/// Start values of a variable: one per element (one value is repeated),
/// zero where the model description gives none (outputs, locals).
fn start_values(v: &FmuVar) -> Result<Start, String> {
    let n = v.length;
    let words = if v.start.len() == 1 && n > 1 {
        vec![v.start[0].clone(); n]
    } else {
        v.start.clone()
    };
    if !words.is_empty() && words.len() != n {
        return Err(format!(
            "variable '{}': {} start values for {n} elements",
            v.name,
            words.len()
        ));
    }
    let bad = |w: &str| format!("variable '{}': start value '{w}' is not a number", v.name);
    Ok(match v.kind {
        Kind::Float64 if words.is_empty() => Start::F64(vec![0.0; n]),
        Kind::Float64 => Start::F64(
            words
                .iter()
                .map(|w| w.parse().map_err(|_| bad(w)))
                .collect::<Result<_, _>>()?,
        ),
        _ if words.is_empty() => Start::I64(vec![0; n]),
        kind => Start::I64(
            words
                .iter()
                .map(|w| integer_start(v, kind, w))
                .collect::<Result<_, _>>()?,
        ),
    })
}

/// One start value of an integer, Boolean or enumeration variable, as the
/// i64 physrc holds it (a Boolean is 0 or 1).
fn integer_start(v: &FmuVar, kind: Kind, word: &str) -> Result<i64, String> {
    let value: i128 = match (kind, word) {
        (Kind::Boolean, "true") => 1,
        (Kind::Boolean, "false") => 0,
        _ => word.parse().map_err(|_| {
            format!(
                "variable '{}': start value '{word}' is not {}",
                v.name,
                if kind == Kind::Boolean {
                    "true, false, 1 or 0"
                } else {
                    "an integer"
                }
            )
        })?,
    };
    let (min, max) = kind.range();
    if value < min || value > max {
        return Err(format!(
            "variable '{}': start value {word} is outside the range of {}",
            v.name,
            kind.name()
        ));
    }
    i64::try_from(value).map_err(|_| {
        format!(
            "variable '{}': start value {word} does not fit physrc's i64 (a UInt64 above 2^63 - 1)",
            v.name
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn var(kind: Kind, start: &[&str]) -> FmuVar {
        FmuVar {
            name: "v".into(),
            value_ref: 1,
            kind,
            causality: physrc_abi::Causality::Parameter,
            length: start.len().max(1),
            start: start.iter().map(|s| s.to_string()).collect(),
            unit: String::new(),
            description: String::new(),
        }
    }

    #[test]
    fn integer_starts_are_read_within_their_type_and_named_when_not() {
        let ok = |kind, words: &[&str]| match start_values(&var(kind, words)).unwrap() {
            Start::I64(v) => v,
            Start::F64(_) => panic!("not an i64"),
        };
        assert_eq!(
            ok(Kind::Boolean, &["true", "false", "1", "0"]),
            [1, 0, 1, 0]
        );
        assert_eq!(ok(Kind::Int8, &["-128", "127"]), [-128, 127]);
        assert_eq!(ok(Kind::UInt64, &["9223372036854775807"]), [i64::MAX]);
        for (kind, word, expected) in [
            (
                Kind::Int8,
                "128",
                "start value 128 is outside the range of Int8",
            ),
            (
                Kind::UInt16,
                "-1",
                "start value -1 is outside the range of UInt16",
            ),
            (
                Kind::Boolean,
                "yes",
                "start value 'yes' is not true, false, 1 or 0",
            ),
            (Kind::Int32, "1.5", "start value '1.5' is not an integer"),
            (
                Kind::UInt64,
                "18446744073709551615",
                "does not fit physrc's i64",
            ),
        ] {
            let e = start_values(&var(kind, &[word])).unwrap_err();
            assert!(
                e.contains("variable 'v'") && e.contains(expected),
                "{word}: {e}"
            );
        }
    }
}
