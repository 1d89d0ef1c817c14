//! State snapshots: the component's own state followed by every variable,
//! so a restore brings the inputs back too.

use super::instance::{fail, guard, slice, slice_mut, Instance};
use super::Exported;
use crate::ffi::physrc_instance_t;
use crate::lifecycle::Call;
use crate::types::Status;

/// A snapshot is: component state length, component state, every f64
/// variable, every i64 variable, as little-endian 8-byte words.
fn snapshot<C: Exported>(inst: &mut Instance<C>) -> Result<Vec<u8>, (Status, String)> {
    inst.require(Call::Snapshot)?;
    let mut state = Vec::new();
    if !inst
        .component
        .as_ref()
        .expect("a component exists in STEP")
        .save_state(&mut state)
    {
        return fail(
            Status::Error,
            "this component does not support state snapshots",
        );
    }
    let (f64s, i64s) = inst.vars.raw_mut();
    let mut bytes = Vec::with_capacity(8 * (1 + state.len() + f64s.len() + i64s.len()));
    bytes.extend_from_slice(&(state.len() as u64).to_le_bytes());
    state
        .iter()
        .chain(f64s.iter())
        .for_each(|v| bytes.extend_from_slice(&v.to_le_bytes()));
    i64s.iter()
        .for_each(|v| bytes.extend_from_slice(&v.to_le_bytes()));
    Ok(bytes)
}

pub(super) unsafe extern "C" fn state_size<C: Exported>(
    raw: *mut physrc_instance_t,
    size: *mut usize,
) -> i32 {
    guard::<C>(raw, |inst| {
        if size.is_null() {
            return fail(Status::Error, "size is NULL");
        }
        *size = snapshot(inst)?.len();
        Ok(Status::Ok)
    })
}

pub(super) unsafe extern "C" fn get_state<C: Exported>(
    raw: *mut physrc_instance_t,
    buffer: *mut u8,
    size: usize,
) -> i32 {
    guard::<C>(raw, |inst| {
        let bytes = snapshot(inst)?;
        if size != bytes.len() {
            return fail(
                Status::Error,
                format!(
                    "state buffer has {size} bytes, the state needs {}",
                    bytes.len()
                ),
            );
        }
        slice_mut(buffer, size, "buffer")?.copy_from_slice(&bytes);
        Ok(Status::Ok)
    })
}

pub(super) unsafe extern "C" fn set_state<C: Exported>(
    raw: *mut physrc_instance_t,
    buffer: *const u8,
    size: usize,
) -> i32 {
    guard::<C>(raw, |inst| {
        inst.require(Call::Snapshot)?;
        let bytes = slice(buffer, size, "buffer")?;
        let (n_f64, n_i64) = {
            let (f, i) = inst.vars.raw_mut();
            (f.len(), i.len())
        };
        if size < 8 || !size.is_multiple_of(8) {
            return fail(Status::Error, format!("state of {size} bytes is malformed"));
        }
        let w: Vec<[u8; 8]> = bytes
            .chunks_exact(8)
            .map(|c| c.try_into().unwrap())
            .collect();
        let n_state = u64::from_le_bytes(w[0]) as usize;
        if w.len() != 1 + n_state + n_f64 + n_i64 {
            return fail(
                Status::Error,
                format!("state of {size} bytes does not fit this instance"),
            );
        }
        let state: Vec<f64> = w[1..1 + n_state]
            .iter()
            .map(|b| f64::from_le_bytes(*b))
            .collect();
        let mut vars = inst.vars.clone();
        {
            let (f, i) = vars.raw_mut();
            for (dst, b) in f.iter_mut().zip(&w[1 + n_state..1 + n_state + n_f64]) {
                *dst = f64::from_le_bytes(*b);
            }
            for (dst, b) in i.iter_mut().zip(&w[1 + n_state + n_f64..]) {
                *dst = i64::from_le_bytes(*b);
            }
        }
        let component = inst.component.as_mut().expect("a component exists in STEP");
        component
            .load_state(&state)
            .or_else(|m| fail(Status::Error, m))?;
        inst.vars = vars;
        component.write_outputs(&mut inst.vars);
        Ok(Status::Ok)
    })
}
