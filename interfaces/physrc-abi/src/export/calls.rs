//! The lifecycle functions of the function table (instantiate, free,
//! initialization, do_step, terminate, reset, last_error), each a thin
//! wrapper over [`Component`](crate::Component) inside the call guard.

use super::instance::{fail, guard, Instance};
use super::Exported;
use crate::ffi::{self, physrc_instance_t};
use crate::lifecycle::Call;
use crate::types::{Causality, Status, VarType};
use crate::values::Values;
use std::ffi::{c_char, CStr};
use std::panic::catch_unwind;
use std::ptr;

pub(super) unsafe extern "C" fn instantiate<C: Exported>(
    _component: *const ffi::physrc_component_t,
    host: *const ffi::physrc_host_t,
    _instance_name: *const c_char,
) -> *mut physrc_instance_t {
    let result = catch_unwind(|| {
        // A host struct older than ours lacks fields we would read: ignore it
        // rather than read past its end.
        let host =
            if host.is_null() || ((*host).struct_size as usize) < size_of::<ffi::physrc_host_t>() {
                None
            } else {
                Some(*host)
            };
        Box::into_raw(Box::new(Instance::<C>::new(host))) as *mut physrc_instance_t
    });
    result.unwrap_or(ptr::null_mut())
}

pub(super) unsafe extern "C" fn free_instance<C: Exported>(raw: *mut physrc_instance_t) {
    if !raw.is_null() {
        // Dropping plugin state may panic; it must not unwind into C.
        let _ = catch_unwind(|| drop(Box::from_raw(raw as *mut Instance<C>)));
    }
}

pub(super) unsafe extern "C" fn enter_initialization<C: Exported>(
    raw: *mut physrc_instance_t,
    start_time: f64,
) -> i32 {
    guard::<C>(raw, |inst| {
        inst.require(Call::EnterInitialization)?;
        if !start_time.is_finite() {
            return fail(
                Status::Error,
                format!("start_time must be finite, got {start_time}"),
            );
        }
        inst.start_time = start_time;
        inst.advance(Call::EnterInitialization)?;
        Ok(Status::Ok)
    })
}

pub(super) unsafe extern "C" fn exit_initialization<C: Exported>(
    raw: *mut physrc_instance_t,
) -> i32 {
    guard::<C>(raw, |inst| {
        inst.require(Call::ExitInitialization)?;
        let component =
            C::build(&inst.vars, inst.start_time).or_else(|m| fail(Status::Error, m))?;
        component.write_outputs(&mut inst.vars);
        inst.component = Some(component);
        inst.advance(Call::ExitInitialization)?;
        Ok(Status::Ok)
    })
}

/// Name the first non-finite output, if any.
fn non_finite_output(vars: &Values) -> Option<String> {
    for slot in vars.layout().slots() {
        if slot.causality == Causality::Output && slot.var_type == VarType::F64 {
            let values = vars.f64s(slot.value_ref);
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                let index = if slot.len > 1 {
                    format!("[{i}]")
                } else {
                    String::new()
                };
                return Some(format!("output '{}{index}' is {}", slot.name, values[i]));
            }
        }
    }
    None
}

pub(super) unsafe extern "C" fn do_step<C: Exported>(
    raw: *mut physrc_instance_t,
    t: f64,
    h: f64,
) -> i32 {
    guard::<C>(raw, |inst| {
        inst.require(Call::DoStep)?;
        if !(h.is_finite() && h > 0.0) {
            return fail(
                Status::Error,
                format!("step size h must be finite and > 0, got {h}"),
            );
        }
        if !t.is_finite() {
            return fail(Status::Error, format!("time t must be finite, got {t}"));
        }
        let component = inst.component.as_mut().expect("a component exists in STEP");
        component
            .step(&inst.vars, t, h)
            .or_else(|m| fail(Status::Discard, format!("step at t = {t} failed: {m}")))?;
        component.write_outputs(&mut inst.vars);
        if let Some(bad) = non_finite_output(&inst.vars) {
            return fail(Status::Discard, format!("step at t = {t} diverged: {bad}"));
        }
        Ok(Status::Ok)
    })
}

pub(super) unsafe extern "C" fn terminate<C: Exported>(raw: *mut physrc_instance_t) -> i32 {
    guard::<C>(raw, |inst| {
        inst.advance(Call::Terminate)?;
        Ok(Status::Ok)
    })
}

pub(super) unsafe extern "C" fn reset<C: Exported>(raw: *mut physrc_instance_t) -> i32 {
    guard::<C>(raw, |inst| {
        inst.vars = inst.built.layout.start_values();
        inst.component = None;
        inst.advance(Call::Reset)?;
        Ok(Status::Ok)
    })
}

pub(super) unsafe extern "C" fn last_error<C: Exported>(
    raw: *mut physrc_instance_t,
) -> *const c_char {
    static EMPTY: &CStr = c"";
    if raw.is_null() {
        return EMPTY.as_ptr();
    }
    (*(raw as *mut Instance<C>)).last_error.as_ptr()
}
