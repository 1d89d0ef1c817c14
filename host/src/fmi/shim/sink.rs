//! Where an imported FMU's log messages go, and the FMI 2.0 memory callbacks.

use super::super::binary::{self, Status};
use physrc_abi::ffi;
use std::cell::RefCell;
use std::ffi::{c_char, c_void, CStr};

/// Where the FMU's log messages go: the physrc host callback, and the last
/// error-level message for `last_error`. Boxed and passed to the FMU as its
/// environment pointer; only shared references are taken.
pub(super) struct Sink {
    pub(super) host: ffi::physrc_host_t,
    pub(super) fmu_error: RefCell<String>,
}

impl Sink {
    fn forward(&self, code: Status, category: *const c_char, message: *const c_char) {
        // An unknown code is logged as the worst case, as `fmi()` treats it.
        let status = binary::status(code).unwrap_or(physrc_abi::Status::Fatal);
        if status >= physrc_abi::Status::Error && !message.is_null() {
            // SAFETY: the FMU passes a NUL-terminated message valid during the call.
            let text = unsafe { CStr::from_ptr(message) }.to_string_lossy();
            *self.fmu_error.borrow_mut() = text.into_owned();
        }
        if let Some(log) = self.host.log {
            let fallback = c"fmu";
            let category = if category.is_null() {
                fallback.as_ptr()
            } else {
                category
            };
            if !message.is_null() {
                // SAFETY: the host's callback, with strings valid for the call.
                unsafe { log(self.host.host_data, status.code(), category, message) };
            }
        }
    }
}

pub(super) unsafe extern "C" fn log3(
    env: *mut c_void,
    status: Status,
    cat: *const c_char,
    msg: *const c_char,
) {
    if let Some(sink) = (env as *const Sink).as_ref() {
        sink.forward(status, cat, msg);
    }
}

pub(super) unsafe extern "C" fn log2(
    env: *mut c_void,
    _name: *const c_char,
    status: Status,
    cat: *const c_char,
    msg: *const c_char,
) {
    log3(env, status, cat, msg);
}

#[cfg(unix)]
pub(super) unsafe extern "C" fn allocate(n: usize, size: usize) -> *mut c_void {
    libc::calloc(n, size)
}

#[cfg(unix)]
pub(super) unsafe extern "C" fn release(p: *mut c_void) {
    libc::free(p)
}
