//! The one generic get/set behind `get_f64`, `set_f64`, `get_i64` and
//! `set_i64`: value references, types, causality, state, counts at the
//! resolved lengths, finite inputs and structural ranges are checked
//! before anything is written, so an ERROR changes nothing.

use super::instance::{fail, guard, slice, slice_mut, Instance};
use super::Exported;
use crate::ffi::physrc_instance_t;
use crate::types::{Causality, Status, VarType};
use crate::values::{Layout, Scalar};
use std::sync::Arc;

/// A checked get/set target.
struct Target {
    value_ref: u32,
    offset: usize,
    len: usize,
    causality: Causality,
    name: String,
    range: Option<(i64, i64)>,
    length_from: Option<u32>,
}

impl<C: Exported> Instance<C> {
    /// Check a get/set request against the current layout.
    fn resolve(
        &self,
        vrs: &[u32],
        nvalues: usize,
        var_type: VarType,
        setting: bool,
    ) -> Result<Vec<Target>, (Status, String)> {
        let layout = self.vars.layout();
        let mut targets = Vec::with_capacity(vrs.len());
        for &vr in vrs {
            let Some(slot) = layout.slot(vr) else {
                return fail(Status::Error, format!("unknown value reference {vr}"));
            };
            if slot.var_type != var_type {
                return fail(
                    Status::Error,
                    format!(
                        "variable '{}' (value reference {vr}) is {}, not {var_type}",
                        slot.name, slot.var_type
                    ),
                );
            }
            if setting {
                if matches!(slot.causality, Causality::Output | Causality::Local) {
                    return fail(
                        Status::Error,
                        format!(
                            "variable '{}' is {} and cannot be set",
                            slot.name, slot.causality
                        ),
                    );
                }
                let structural = slot.range.is_some();
                if !self.phase.may_set(slot.causality, structural) {
                    let kind = if structural {
                        "structural parameter".to_string()
                    } else {
                        slot.causality.to_string()
                    };
                    return fail(
                        Status::Error,
                        format!(
                            "{kind} '{}' cannot be set in state {:?}",
                            slot.name, self.phase
                        ),
                    );
                }
            }
            targets.push(Target {
                value_ref: vr,
                offset: slot.offset,
                len: slot.len,
                causality: slot.causality,
                name: slot.name.clone(),
                range: slot.range,
                length_from: slot.length_from,
            });
        }
        let total: usize = targets.iter().map(|t| t.len).sum();
        if total != nvalues {
            let lengths: Vec<String> = targets
                .iter()
                .map(|t| format!("'{}' has {}", t.name, t.len))
                .collect();
            return fail(
                Status::Error,
                format!(
                    "the {} value reference(s) need {total} values in all ({}), got {nvalues}",
                    vrs.len(),
                    lengths.join(", ")
                ),
            );
        }
        Ok(targets)
    }

    /// Apply new structural parameter values: arrays they size change length
    /// and restart from their start values.
    fn restructure(&mut self, changes: &[(u32, i64)]) {
        let mut structure = self.vars.layout().structure().clone();
        for &(vr, value) in changes {
            if let Some(entry) = structure.iter_mut().find(|(r, _)| *r == vr) {
                entry.1 = value;
            }
        }
        if &structure != self.vars.layout().structure() {
            let layout = Arc::new(Layout::with_structure(&self.built.variables, structure));
            self.vars = self.vars.relaid(layout);
        }
    }
}

/// Validate every value of a set before writing any.
fn check_values<T: Scalar>(targets: &[Target], values: &[T]) -> Result<(), (Status, String)> {
    let mut at = 0;
    for t in targets {
        let chunk = &values[at..at + t.len];
        if let Some(i) = chunk.iter().position(|v| !v.acceptable()) {
            let index = if t.len > 1 {
                format!("[{i}]")
            } else {
                String::new()
            };
            return fail(
                Status::Error,
                format!(
                    "{} '{}{index}' must be finite, got {}",
                    t.causality, t.name, chunk[i]
                ),
            );
        }
        if let (Some((min, max)), Some(v)) = (t.range, chunk.first().map(|v| v.to_i64())) {
            if !(min..=max).contains(&v) {
                return fail(
                    Status::Error,
                    format!(
                        "structural parameter '{}' must be in {min}..={max}, got {v}",
                        t.name
                    ),
                );
            }
        }
        at += t.len;
    }
    Ok(())
}

pub(super) unsafe extern "C" fn set<C: Exported, T: Scalar>(
    raw: *mut physrc_instance_t,
    vrs: *const u32,
    nvr: usize,
    values: *const T,
    nvalues: usize,
) -> i32 {
    guard::<C>(raw, |inst| {
        let vrs = slice(vrs, nvr, "vrs")?;
        let values = slice(values, nvalues, "values")?;
        let targets = inst.resolve(vrs, nvalues, T::TYPE, true)?;
        check_values(&targets, values)?;
        let mut changes = Vec::new();
        let mut at = 0;
        for t in &targets {
            if t.range.is_some() {
                changes.push((t.value_ref, values[at].to_i64()));
            }
            at += t.len;
        }
        if let Some(t) = targets.iter().find(|t| {
            t.length_from
                .is_some_and(|p| changes.iter().any(|&(r, _)| r == p))
        }) {
            return fail(
                Status::Error,
                format!(
                    "'{}' cannot be set in the same call as the structural parameter that sizes it",
                    t.name
                ),
            );
        }
        inst.restructure(&changes);
        // Offsets may have moved with a new layout: look them up again.
        let offsets: Vec<usize> = targets
            .iter()
            .map(|t| {
                inst.vars
                    .layout()
                    .slot(t.value_ref)
                    .map_or(t.offset, |s| s.offset)
            })
            .collect();
        let buffer = T::buffer_mut(&mut inst.vars);
        let mut at = 0;
        for (t, offset) in targets.iter().zip(offsets) {
            buffer[offset..offset + t.len].copy_from_slice(&values[at..at + t.len]);
            at += t.len;
        }
        Ok(Status::Ok)
    })
}

pub(super) unsafe extern "C" fn get<C: Exported, T: Scalar>(
    raw: *mut physrc_instance_t,
    vrs: *const u32,
    nvr: usize,
    values: *mut T,
    nvalues: usize,
) -> i32 {
    guard::<C>(raw, |inst| {
        let vrs = slice(vrs, nvr, "vrs")?;
        let values = slice_mut(values, nvalues, "values")?;
        let targets = inst.resolve(vrs, nvalues, T::TYPE, false)?;
        let buffer = T::buffer(&inst.vars);
        let mut at = 0;
        for t in targets {
            values[at..at + t.len].copy_from_slice(&buffer[t.offset..t.offset + t.len]);
            at += t.len;
        }
        Ok(Status::Ok)
    })
}
