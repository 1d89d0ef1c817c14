//! The typed calls on one live instance, each returning the plugin's raw
//! status code: what the host's `Instance` and the FMU adapter both call,
//! so the unsafe FFI call is written once. Turning a code into an error
//! (and its message) is the caller's business.

use physrc_abi::ffi;
use std::ffi::{c_char, CStr};

/// One instance and the function table [`crate::load`] checked for it.
#[derive(Clone, Copy)]
pub struct Calls<'a> {
    table: &'a ffi::physrc_component_t,
    instance: *mut ffi::physrc_instance_t,
}

/// A get/set: the value references and a buffer holding the sum of their
/// lengths, passed straight on (the plugin checks the counts).
macro_rules! value_call {
    ($name:ident, $values:ty, $ptr:ident) => {
        pub fn $name(&self, vrs: &[u32], values: $values) -> i32 {
            let f = self.table.$name.expect("checked at load");
            // SAFETY: both slices are valid for the call.
            unsafe {
                f(
                    self.instance,
                    vrs.as_ptr(),
                    vrs.len(),
                    values.$ptr(),
                    values.len(),
                )
            }
        }
    };
}

/// A call with no arguments but the instance.
macro_rules! plain_call {
    ($name:ident) => {
        pub fn $name(&self) -> i32 {
            let f = self.table.$name.expect("checked at load");
            // SAFETY: a live instance of this table.
            unsafe { f(self.instance) }
        }
    };
}

/// Create an instance of the component at `ptr` (whose checked copy is
/// `table`); NULL if the plugin refused.
///
/// # Safety
/// `ptr` and `table` come from one [`crate::Table`] of a library still loaded.
pub unsafe fn instantiate(
    ptr: *const ffi::physrc_component_t,
    table: &ffi::physrc_component_t,
    host: &ffi::physrc_host_t,
    name: &CStr,
) -> *mut ffi::physrc_instance_t {
    let instantiate = table.instantiate.expect("checked at load");
    instantiate(ptr, host, name.as_ptr())
}

impl<'a> Calls<'a> {
    /// # Safety
    /// `instance` came from `table`'s `instantiate`, is not freed, and no
    /// other call on it runs at the same time.
    pub unsafe fn new(
        table: &'a ffi::physrc_component_t,
        instance: *mut ffi::physrc_instance_t,
    ) -> Calls<'a> {
        Calls { table, instance }
    }

    value_call!(set_f64, &[f64], as_ptr);
    value_call!(get_f64, &mut [f64], as_mut_ptr);
    value_call!(set_i64, &[i64], as_ptr);
    value_call!(get_i64, &mut [i64], as_mut_ptr);
    plain_call!(exit_initialization);
    plain_call!(terminate);
    plain_call!(reset);

    pub fn enter_initialization(&self, start_time: f64) -> i32 {
        let f = self.table.enter_initialization.expect("checked at load");
        // SAFETY: a live instance of this table.
        unsafe { f(self.instance, start_time) }
    }

    pub fn do_step(&self, t: f64, h: f64) -> i32 {
        let f = self.table.do_step.expect("checked at load");
        // SAFETY: a live instance of this table.
        unsafe { f(self.instance, t, h) }
    }

    /// A state snapshot: the status of `state_size` or `get_state` (with
    /// the function's name) when one fails, `None` if the component has no
    /// snapshots.
    pub fn get_state(&self) -> Option<Result<Vec<u8>, (&'static str, i32)>> {
        let (Some(size_fn), Some(get_fn)) = (self.table.state_size, self.table.get_state) else {
            return None;
        };
        let mut size = 0usize;
        // SAFETY: a live instance and one out-value.
        let code = unsafe { size_fn(self.instance, &mut size) };
        if physrc_abi::Status::from_code(code).failed() {
            return Some(Err(("state_size", code)));
        }
        let mut buffer = vec![0u8; size];
        // SAFETY: a buffer of the size the plugin asked for.
        let code = unsafe { get_fn(self.instance, buffer.as_mut_ptr(), size) };
        if physrc_abi::Status::from_code(code).failed() {
            return Some(Err(("get_state", code)));
        }
        Some(Ok(buffer))
    }

    /// Restore a snapshot; `None` if the component has no snapshots.
    pub fn set_state(&self, state: &[u8]) -> Option<i32> {
        let f = self.table.set_state?;
        // SAFETY: a live instance and a buffer valid for the call.
        Some(unsafe { f(self.instance, state.as_ptr(), state.len()) })
    }

    /// After `do_step` returned DISCARD: `Some(time)` if the component
    /// ended the step because its model asks to end the simulation, its
    /// outputs holding the values at `time`; `None` if the step failed (or
    /// the table predates ABI 1.2, where every DISCARD is a failure).
    pub fn terminate_requested(&self) -> Option<f64> {
        let f = self.table.terminate_requested?;
        let (mut requested, mut time) = (0i32, f64::NAN);
        // SAFETY: two valid out-pointers; the instance is live.
        let code = unsafe { f(self.instance, &mut requested, &mut time) };
        (code == ffi::PHYSRC_OK && requested != 0 && time.is_finite()).then_some(time)
    }

    /// The instance's last-error string.
    pub fn last_error(&self) -> String {
        let f = self.table.last_error.expect("checked at load");
        // SAFETY: returns a string valid until the next call on the instance.
        let p: *const c_char = unsafe { f(self.instance) };
        if p.is_null() {
            return String::new();
        }
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }

    /// Free the instance; no call may follow.
    pub fn free(self) {
        let f = self.table.free_instance.expect("checked at load");
        // SAFETY: the caller frees each instance once.
        unsafe { f(self.instance) }
    }
}
