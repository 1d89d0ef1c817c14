//! A safe handle on one plugin instance: every ABI call goes through here,
//! non-OK statuses become [`CallError`]s carrying the plugin's own message,
//! and the instance is freed on drop.

use super::library::Component;
use physrc_abi::{ffi, Status};
use physrc_abi_host::Calls;
use std::ffi::{c_char, c_void, CStr, CString};
use std::fmt;
use std::sync::Mutex;

/// A failed call: which function, the status, and the plugin's reason.
#[derive(Debug, Clone)]
pub struct CallError {
    pub component: String,
    pub function: &'static str,
    pub status: Status,
    pub message: String,
}

impl fmt::Display for CallError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {} returned {}",
            self.component, self.function, self.status
        )?;
        if !self.message.is_empty() {
            write!(f, ": {}", self.message)?;
        }
        Ok(())
    }
}

impl std::error::Error for CallError {}

impl CallError {
    /// The reason for a status `code` outside the ABI's five, keeping the
    /// plugin's own `message` where it gave one.
    pub fn unknown_status_reason(code: i32, message: &str) -> String {
        if message.is_empty() {
            format!("unknown status code {code} (and no reason given)")
        } else {
            format!("unknown status code {code}; {message}")
        }
    }
}

/// Messages a plugin logged through the host callback, newest last.
#[derive(Default)]
struct LogSink {
    messages: Mutex<Vec<(Status, String)>>,
}

/// How many logged messages an instance keeps; older ones are dropped.
const LOG_CAPACITY: usize = 32;

unsafe extern "C" fn log_callback(
    host_data: *mut c_void,
    status: i32,
    _category: *const c_char,
    message: *const c_char,
) {
    if host_data.is_null() || message.is_null() {
        return;
    }
    // SAFETY: host_data is the LogSink we passed at instantiate, alive
    // until the instance is freed; the message is valid during the call.
    let sink = &*(host_data as *const LogSink);
    let text = CStr::from_ptr(message).to_string_lossy().into_owned();
    if let Ok(mut messages) = sink.messages.lock() {
        if messages.len() == LOG_CAPACITY {
            messages.remove(0);
        }
        messages.push((Status::from_code(status), text));
    }
}

/// One live instance of a component.
pub struct Instance {
    component: Component,
    raw: *mut ffi::physrc_instance_t,
    // Boxed so the pointer handed to the plugin stays valid.
    log: Box<LogSink>,
    _host: Box<ffi::physrc_host_t>,
}

// SAFETY: the ABI allows an instance to be used from any thread as long as
// calls are serialized, which `&mut self` on every call guarantees.
unsafe impl Send for Instance {}

pub type CallResult<T = Status> = Result<T, CallError>;

impl Instance {
    pub fn new(component: &Component, name: &str) -> CallResult<Instance> {
        let log = Box::<LogSink>::default();
        let host = Box::new(ffi::physrc_host_t {
            struct_size: size_of::<ffi::physrc_host_t>() as u32,
            host_data: &*log as *const LogSink as *mut c_void,
            log: Some(log_callback),
        });
        // SAFETY: the component's own table pointer and its checked copy;
        // the plugin copies the arguments.
        let cname = CString::new(name.replace('\0', " ")).expect("NULs were replaced");
        let raw = unsafe {
            physrc_abi_host::instantiate(component.raw_ptr(), component.raw(), &host, &cname)
        };
        if raw.is_null() {
            let message = log
                .messages
                .lock()
                .map(|m| m.last().map(|x| x.1.clone()))
                .ok()
                .flatten();
            return Err(CallError {
                component: component.id().to_string(),
                function: "instantiate",
                status: Status::Fatal,
                message: message.unwrap_or_else(|| "returned NULL".into()),
            });
        }
        Ok(Instance {
            component: component.clone(),
            raw,
            log,
            _host: host,
        })
    }

    pub fn component(&self) -> &Component {
        &self.component
    }

    /// The typed calls on this instance.
    fn calls(&self) -> Calls<'_> {
        // SAFETY: `raw` came from this component's instantiate and is freed
        // only on drop; `&mut self` on every call serializes them.
        unsafe { Calls::new(self.component.raw(), self.raw) }
    }

    /// The instance's last-error string.
    pub fn last_error(&mut self) -> String {
        self.calls().last_error()
    }

    /// Messages the plugin has logged, oldest first, and clear them.
    pub fn take_log(&mut self) -> Vec<(Status, String)> {
        self.log
            .messages
            .lock()
            .map(|mut m| std::mem::take(&mut *m))
            .unwrap_or_default()
    }

    fn check(&mut self, function: &'static str, code: i32) -> CallResult {
        let status = Status::from_code(code);
        match status {
            Status::Ok | Status::Warning => Ok(status),
            _ => {
                let mut message = self.last_error();
                if message.is_empty() {
                    message = self
                        .log
                        .messages
                        .lock()
                        .ok()
                        .and_then(|m| m.last().map(|x| x.1.clone()))
                        .unwrap_or_default();
                }
                if code != status.code() {
                    message = CallError::unknown_status_reason(code, &message);
                }
                Err(CallError {
                    component: self.component.id().to_string(),
                    function,
                    status,
                    message,
                })
            }
        }
    }

    pub fn set_f64(&mut self, vrs: &[u32], values: &[f64]) -> CallResult {
        let code = self.calls().set_f64(vrs, values);
        self.check("set_f64", code)
    }

    pub fn get_f64(&mut self, vrs: &[u32], values: &mut [f64]) -> CallResult {
        let code = self.calls().get_f64(vrs, values);
        self.check("get_f64", code)
    }

    pub fn set_i64(&mut self, vrs: &[u32], values: &[i64]) -> CallResult {
        let code = self.calls().set_i64(vrs, values);
        self.check("set_i64", code)
    }

    pub fn get_i64(&mut self, vrs: &[u32], values: &mut [i64]) -> CallResult {
        let code = self.calls().get_i64(vrs, values);
        self.check("get_i64", code)
    }

    pub fn enter_initialization(&mut self, start_time: f64) -> CallResult {
        let code = self.calls().enter_initialization(start_time);
        self.check("enter_initialization", code)
    }

    pub fn exit_initialization(&mut self) -> CallResult {
        let code = self.calls().exit_initialization();
        self.check("exit_initialization", code)
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> CallResult {
        let code = self.calls().do_step(t, h);
        self.check("do_step", code)
    }

    /// After `do_step` returned DISCARD: `Some(time)` if the component
    /// asks to end the simulation there (see [`Calls::terminate_requested`]).
    pub fn terminate_requested(&mut self) -> Option<f64> {
        self.calls().terminate_requested()
    }

    pub fn terminate(&mut self) -> CallResult {
        let code = self.calls().terminate();
        self.check("terminate", code)
    }

    pub fn reset(&mut self) -> CallResult {
        let code = self.calls().reset();
        self.check("reset", code)
    }

    /// A state snapshot; ERROR-like failure if the component has none.
    pub fn get_state(&mut self) -> CallResult<Vec<u8>> {
        match self.calls().get_state() {
            None => Err(self.unsupported("get_state")),
            Some(Ok(state)) => Ok(state),
            Some(Err((function, code))) => Err(self
                .check(function, code)
                .expect_err("a failed status is an error")),
        }
    }

    pub fn set_state(&mut self, state: &[u8]) -> CallResult {
        match self.calls().set_state(state) {
            None => Err(self.unsupported("set_state")),
            Some(code) => self.check("set_state", code),
        }
    }

    fn unsupported(&self, function: &'static str) -> CallError {
        CallError {
            component: self.component.id().to_string(),
            function,
            status: Status::Error,
            message: "the component does not support state snapshots".into(),
        }
    }

    /// The raw handle, for the conformance checker's deliberate misuse.
    pub fn raw(&self) -> *mut ffi::physrc_instance_t {
        self.raw
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // Freed once, here.
        self.calls().free();
    }
}

#[cfg(test)]
mod tests {
    use super::CallError;

    #[test]
    fn an_unknown_status_without_a_reason_says_so_instead_of_ending_on_a_separator() {
        assert_eq!(
            CallError::unknown_status_reason(42, ""),
            "unknown status code 42 (and no reason given)"
        );
        assert_eq!(
            CallError::unknown_status_reason(42, "disk full"),
            "unknown status code 42; disk full"
        );
    }
}
