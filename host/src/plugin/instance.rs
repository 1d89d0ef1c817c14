//! A safe handle on one plugin instance: every ABI call goes through here,
//! non-OK statuses become [`CallError`]s carrying the plugin's own message,
//! and the instance is freed on drop.

use super::library::Component;
use physrc_abi::{ffi, Status};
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

/// One typed get/set: the value references and a buffer holding the sum of
/// their lengths, passed straight to the plugin's function.
macro_rules! value_access {
    ($name:ident, $field:ident, $values:ty, $ptr:ident) => {
        pub fn $name(&mut self, vrs: &[u32], values: $values) -> CallResult {
            let f = self.component.raw().$field.expect("checked at load");
            // SAFETY: both slices are valid for the call; the plugin checks
            // the counts against its variable table.
            let code = unsafe {
                f(
                    self.raw,
                    vrs.as_ptr(),
                    vrs.len(),
                    values.$ptr(),
                    values.len(),
                )
            };
            self.check(stringify!($name), code)
        }
    };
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
        let cname = CString::new(name.replace('\0', " ")).expect("NULs were replaced");
        let instantiate = component.raw().instantiate.expect("checked at load");
        // SAFETY: arguments are valid for the call; the plugin copies them.
        let raw = unsafe { instantiate(component.raw_ptr(), &*host, cname.as_ptr()) };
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

    /// The instance's last-error string.
    pub fn last_error(&mut self) -> String {
        let f = self.component.raw().last_error.expect("checked at load");
        // SAFETY: returns a string valid until the next call on the instance.
        let p = unsafe { f(self.raw) };
        if p.is_null() {
            return String::new();
        }
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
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

    value_access!(set_f64, set_f64, &[f64], as_ptr);
    value_access!(get_f64, get_f64, &mut [f64], as_mut_ptr);
    value_access!(set_i64, set_i64, &[i64], as_ptr);
    value_access!(get_i64, get_i64, &mut [i64], as_mut_ptr);

    pub fn enter_initialization(&mut self, start_time: f64) -> CallResult {
        let f = self
            .component
            .raw()
            .enter_initialization
            .expect("checked at load");
        let code = unsafe { f(self.raw, start_time) };
        self.check("enter_initialization", code)
    }

    pub fn exit_initialization(&mut self) -> CallResult {
        let f = self
            .component
            .raw()
            .exit_initialization
            .expect("checked at load");
        let code = unsafe { f(self.raw) };
        self.check("exit_initialization", code)
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> CallResult {
        let f = self.component.raw().do_step.expect("checked at load");
        let code = unsafe { f(self.raw, t, h) };
        self.check("do_step", code)
    }

    /// After `do_step` returned DISCARD: `Some(time)` if the component
    /// ended the step because its model asks to end the simulation, its
    /// outputs holding the values at `time`; `None` if the step failed (or
    /// the component predates ABI 1.2, where every DISCARD is a failure).
    pub fn terminate_requested(&mut self) -> Option<f64> {
        let f = self.component.raw().terminate_requested?;
        let (mut requested, mut time) = (0i32, f64::NAN);
        // SAFETY: two valid out-pointers; the instance is live.
        let code = unsafe { f(self.raw, &mut requested, &mut time) };
        (code == ffi::PHYSRC_OK && requested != 0 && time.is_finite()).then_some(time)
    }

    pub fn terminate(&mut self) -> CallResult {
        let f = self.component.raw().terminate.expect("checked at load");
        let code = unsafe { f(self.raw) };
        self.check("terminate", code)
    }

    pub fn reset(&mut self) -> CallResult {
        let f = self.component.raw().reset.expect("checked at load");
        let code = unsafe { f(self.raw) };
        self.check("reset", code)
    }

    /// A state snapshot; ERROR-like failure if the component has none.
    pub fn get_state(&mut self) -> CallResult<Vec<u8>> {
        let raw = self.component.raw();
        let (Some(size_fn), Some(get_fn)) = (raw.state_size, raw.get_state) else {
            return Err(self.unsupported("get_state"));
        };
        let mut size = 0usize;
        let code = unsafe { size_fn(self.raw, &mut size) };
        self.check("state_size", code)?;
        let mut buffer = vec![0u8; size];
        let code = unsafe { get_fn(self.raw, buffer.as_mut_ptr(), size) };
        self.check("get_state", code)?;
        Ok(buffer)
    }

    pub fn set_state(&mut self, state: &[u8]) -> CallResult {
        let Some(f) = self.component.raw().set_state else {
            return Err(self.unsupported("set_state"));
        };
        let code = unsafe { f(self.raw, state.as_ptr(), state.len()) };
        self.check("set_state", code)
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
        let f = self.component.raw().free_instance.expect("checked at load");
        // SAFETY: raw came from this component's instantiate and is freed once.
        unsafe { f(self.raw) };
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
