//! The selector syntax shared by readout nodes and task outputs: `name`
//! (every element), `name[i]` or `name[a..b]` (half-open), checked against
//! the resolved lengths and restricted to f64 outputs.

use super::Reading;
use crate::plugin::{parse_address, ComponentDesc, VarDesc};
use physrc_abi::{Causality, VarType};

/// `name`, `name[i]` or `name[a..b]` → variable and elements (also what
/// `physrc simulate --outputs` takes, so both read the same syntax).
pub(crate) fn selection<'a>(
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

/// One selector over `desc`'s f64 outputs: the reading and its element
/// names (`name` for a scalar, `name[i]` for an array element).
pub(super) fn output(desc: &ComponentDesc, text: &str) -> Result<(Reading, Vec<String>), String> {
    let (var, elements) = selection(desc, text)?;
    if var.causality != Causality::Output || var.var_type != VarType::F64 {
        return Err(format!(
            "'{}' is not an f64 output of '{}'",
            var.name, desc.id
        ));
    }
    let names = elements
        .iter()
        .map(|e| {
            if var.length == 1 && var.length_from.is_none() {
                var.name.clone()
            } else {
                format!("{}[{e}]", var.name)
            }
        })
        .collect();
    let reading = Reading {
        value_ref: var.value_ref,
        length: var.length,
        elements,
    };
    Ok((reading, names))
}
