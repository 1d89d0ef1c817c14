//! One instance's state behind the opaque handle, and the guard every FFI
//! function runs its body in (NULL and poisoned checks, panic containment,
//! error reporting).

use super::tables::{c_string, Built};
use super::Exported;
use crate::ffi::{self, physrc_instance_t};
use crate::lifecycle::{Call, Phase};
use crate::panic::contain;
use crate::types::Status;
use crate::values::Values;
use std::ffi::CString;

pub(super) struct Instance<C> {
    pub(super) built: &'static Built,
    pub(super) host: Option<ffi::physrc_host_t>,
    pub(super) phase: Phase,
    /// Set by a caught panic: only `free_instance` is meaningful then.
    pub(super) poisoned: bool,
    pub(super) start_time: f64,
    /// Every variable, at the lengths the structural parameters give.
    pub(super) vars: Values,
    pub(super) component: Option<C>,
    pub(super) last_error: CString,
}

pub(super) type Outcome = Result<Status, (Status, String)>;

pub(super) fn fail<T>(status: Status, message: impl Into<String>) -> Result<T, (Status, String)> {
    Err((status, message.into()))
}

impl<C: Exported> Instance<C> {
    pub(super) fn new(host: Option<ffi::physrc_host_t>) -> Instance<C> {
        let built = C::built();
        Instance {
            built,
            host,
            phase: Phase::Instantiated,
            poisoned: false,
            start_time: 0.0,
            vars: built.layout.start_values(),
            component: None,
            last_error: CString::default(),
        }
    }

    fn report(&mut self, status: Status, message: &str) {
        self.last_error = c_string(message);
        if let Some(host) = self.host {
            if let Some(log) = host.log {
                // SAFETY: the host promised `log` accepts its own host_data and
                // strings valid for the duration of the call.
                unsafe {
                    log(
                        host.host_data,
                        status.code(),
                        self.built.id.as_ptr(),
                        self.last_error.as_ptr(),
                    )
                };
            }
        }
    }

    /// Move along the lifecycle for `call`, or refuse it in this state.
    pub(super) fn advance(&mut self, call: Call) -> Result<(), (Status, String)> {
        match self.phase.after(call) {
            Some(next) => {
                self.phase = next;
                Ok(())
            }
            None => fail(
                Status::Error,
                format!("{} is not allowed in state {:?}", call.name(), self.phase),
            ),
        }
    }

    /// Refuse `call` unless it is legal now, without changing state (for
    /// calls whose own checks follow and may still fail).
    pub(super) fn require(&self, call: Call) -> Result<(), (Status, String)> {
        match self.phase.after(call) {
            Some(_) => Ok(()),
            None => fail(
                Status::Error,
                format!("{} is not allowed in state {:?}", call.name(), self.phase),
            ),
        }
    }
}

/// Run `body` on the instance behind `raw` with every safeguard: NULL check,
/// poisoned check, panic containment, error reporting.
pub(super) unsafe fn guard<C: Exported>(
    raw: *mut physrc_instance_t,
    body: impl FnOnce(&mut Instance<C>) -> Outcome,
) -> i32 {
    if raw.is_null() {
        return Status::Error.code();
    }
    let inst = raw as *mut Instance<C>;
    // SAFETY: the host passes only pointers this component's instantiate
    // returned and serializes calls per instance.
    if (*inst).poisoned {
        (*inst).report(
            Status::Fatal,
            "the instance is unusable after an earlier fatal error",
        );
        return Status::Fatal.code();
    }
    match contain(|| body(&mut *inst)) {
        Ok(Ok(status)) => status.code(),
        Ok(Err((status, message))) => {
            (*inst).report(status, &message);
            status.code()
        }
        Err(panic) => {
            (*inst).poisoned = true;
            (*inst).component = None;
            let message = format!("plugin panicked: {panic}");
            (*inst).report(Status::Fatal, &message);
            Status::Fatal.code()
        }
    }
}

/// A slice from a pointer and count the host passed; NULL with a count is an error.
pub(super) unsafe fn slice<'a, T>(
    p: *const T,
    n: usize,
    what: &str,
) -> Result<&'a [T], (Status, String)> {
    crate::raw::slice(p, n).ok_or_else(|| null_with_count(what, n))
}

pub(super) unsafe fn slice_mut<'a, T>(
    p: *mut T,
    n: usize,
    what: &str,
) -> Result<&'a mut [T], (Status, String)> {
    crate::raw::slice_mut(p, n).ok_or_else(|| null_with_count(what, n))
}

fn null_with_count(what: &str, n: usize) -> (Status, String) {
    (
        Status::Error,
        format!("{what} is NULL but its count is {n}"),
    )
}
