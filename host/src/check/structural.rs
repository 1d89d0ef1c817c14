//! The ABI 1.1 check of structural parameters: the dimension table is well
//! formed, lengths follow the parameter once it is set, out-of-range values
//! are refused without effect, a count made for another length is refused,
//! and reset brings the start lengths back (see `physrc.h`, "Structural
//! parameters and array lengths").

use super::calls::{at_start, read, rejected, Problems};
use super::CheckResult;
use crate::plugin::{Component, ComponentDesc, Instance, Start, VarDesc};
use physrc_abi::{Causality, VarType};

pub fn structural(component: &Component) -> CheckResult {
    let d = component.desc();
    if d.dimensions.is_empty() {
        return Ok("no structural parameters: every length is fixed".into());
    }
    let mut problems = Problems::default();
    table(d, &mut problems);
    for param in d.structural() {
        let Some((min, max)) = param.range else {
            continue;
        };
        let start = match &param.start {
            Start::I64(s) => s[0],
            Start::F64(_) => continue,
        };
        // Two legal values other than the start where the range allows,
        // the ends included, and the values just outside it.
        let mut legal = vec![min, max, start.saturating_add(1).min(max)];
        legal.retain(|&v| v != start);
        legal.dedup();
        for value in legal {
            problems.note(follows(component, param, value));
        }
        for value in [min.saturating_sub(1), max.saturating_add(1), i64::MIN, 0] {
            if !(min..=max).contains(&value) {
                problems.note(refused(component, param, value));
            }
        }
    }
    problems.finish(|n| format!("{n} structural assertions held"))
}

/// The static rules of the dimension table.
fn table(d: &ComponentDesc, problems: &mut Problems) {
    let mut seen = Vec::new();
    for dim in &d.dimensions {
        let array = d.variables.iter().find(|v| v.value_ref == dim.value_ref);
        let param = d.variables.iter().find(|v| v.value_ref == dim.length_ref);
        let Some(array) = array else {
            problems.push(format!(
                "a dimension names value reference {}, which is not in the table",
                dim.value_ref
            ));
            continue;
        };
        if seen.contains(&dim.value_ref) {
            problems.push(format!(
                "'{}' has more than one dimension entry",
                array.name
            ));
        }
        seen.push(dim.value_ref);
        let Some(param) = param else { continue };
        if param.causality != Causality::Parameter
            || param.var_type != VarType::I64
            || param.length != 1
            || param.length_from.is_some()
        {
            problems.push(format!(
                "'{}' sizes '{}' but is not a scalar i64 parameter",
                param.name, array.name
            ));
            continue;
        }
        if dim.factor == 0 || dim.min < 1 || dim.max < dim.min {
            problems.push(format!(
                "the dimension of '{}' has factor {} and range {}..={} (needs factor >= 1, 1 <= min <= max)",
                array.name, dim.factor, dim.min, dim.max
            ));
            continue;
        }
        if param.range != Some((dim.min, dim.max)) {
            problems.push(format!(
                "the dimensions sized by '{}' state different ranges",
                param.name
            ));
        }
        let Start::I64(n) = &param.start else {
            continue;
        };
        let expected = dim.factor as i64 * n[0];
        if array.length as i64 != expected {
            problems.push(format!(
                "'{}' has length {} in the table, but factor {} × '{}' start {} = {expected}",
                array.name, array.length, dim.factor, param.name, n[0]
            ));
            continue;
        }
        if !periodic(&array.start, dim.factor as usize) {
            problems.push(format!(
                "the start values of '{}' do not repeat with period {} (element i must start at start[i % factor])",
                array.name, dim.factor
            ));
        }
    }
}

fn periodic(start: &Start, period: usize) -> bool {
    match start {
        Start::F64(v) => (period..v.len()).all(|i| v[i].to_bits() == v[i % period].to_bits()),
        Start::I64(v) => (period..v.len()).all(|i| v[i] == v[i % period]),
    }
}

/// Setting `param` to `value` resizes every array it sizes: the resolved
/// length reads the periodic start values, the old length is refused, and
/// after reset the start length is back.
fn follows(component: &Component, param: &VarDesc, value: i64) -> Result<(), String> {
    let base = component.desc();
    let resized = component
        .with_structure(&[(param.value_ref, value)])
        .map_err(|e| format!("the host refuses {}={value}: {e}", param.name))?;
    let mut inst =
        Instance::new(component, "structural").map_err(|e| format!("instantiate failed: {e}"))?;
    inst.set_i64(&[param.value_ref], &[value])
        .map_err(|e| format!("setting {}={value} (in range) failed: {e}", param.name))?;
    let sized = sized_by(resized.desc(), param);
    at_start(&mut inst, &sized, &format!("with {}={value}", param.name))?;
    for var in &sized {
        let old = base.variable(&var.name).expect("same table");
        if old.length != var.length {
            rejected(
                &mut inst,
                &format!(
                    "reading '{}' at its start length {} with {}={value} (length {})",
                    var.name, old.length, param.name, var.length
                ),
                |i| read(i, old),
            )?;
        }
    }
    let mut i = inst;
    i.enter_initialization(0.0)
        .and_then(|_| i.exit_initialization())
        .map_err(|e| format!("initialization with {}={value} failed: {e}", param.name))?;
    for var in &sized {
        read(&mut i, var).map_err(|e| {
            format!(
                "reading '{}' ({} values) after initialization with {}={value}: {e}",
                var.name, var.length, param.name
            )
        })?;
    }
    rejected(&mut i, &format!("setting {} in STEP", param.name), |i| {
        i.set_i64(&[param.value_ref], &[value])
    })?;
    i.reset().map_err(|e| format!("reset failed: {e}"))?;
    at_start(&mut i, &sized_by(base, param), "after reset")
}

/// The arrays `param` sizes, at the lengths `desc` resolves.
fn sized_by<'a>(desc: &'a ComponentDesc, param: &VarDesc) -> Vec<&'a VarDesc> {
    desc.variables
        .iter()
        .filter(|v| {
            v.length_from
                .as_ref()
                .is_some_and(|r| r.value_ref == param.value_ref)
        })
        .collect()
}

/// An out-of-range value returns ERROR and the lengths stay as they were.
fn refused(component: &Component, param: &VarDesc, value: i64) -> Result<(), String> {
    let mut inst =
        Instance::new(component, "structural").map_err(|e| format!("instantiate failed: {e}"))?;
    rejected(
        &mut inst,
        &format!("setting {}={value} (out of range)", param.name),
        |i| i.set_i64(&[param.value_ref], &[value]),
    )?;
    let vars: Vec<&VarDesc> = component.desc().variables.iter().collect();
    at_start(
        &mut inst,
        &vars,
        &format!("after the refused {}={value}", param.name),
    )
}
