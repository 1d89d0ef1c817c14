//! One FMU instance over one physrc plugin instance: the FMI state machine,
//! logging through the importer's callback, and the value, step and state
//! calls both FMI versions share.

use crate::config::{Config, StartValues};
use crate::plugin::Plugin;
use physrc_abi::{dimension, ffi, fmi_numbering, Status};
use physrc_abi_host::Calls;
use std::cell::Cell;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::{Path, PathBuf};

pub const OK: c_int = 0;
pub const DISCARD: c_int = 2;
pub const ERROR: c_int = 3;
pub const FATAL: c_int = 4;

/// Whether a physrc (or FMI: the codes agree) status is a failure.
pub fn failed(code: c_int) -> bool {
    Status::from_code(code).failed()
}

/// FMI 3.0 `fmi3LogMessageCallback`.
pub type Log3 = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);
/// FMI 2.0 `fmi2CallbackLogger` (variadic: the message is a printf format).
pub type Log2 =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

/// The importer's logger.
pub enum Logger {
    V3(Option<Log3>, *mut c_void),
    V2(Option<Log2>, *mut c_void),
}

/// The log categories of every physrc FMU (the model description's
/// `LogCategories`), one per status, in status order.
pub const CATEGORIES: [&str; 5] = [
    "logStatusOK",
    "logStatusWarning",
    "logStatusDiscard",
    "logStatusError",
    "logStatusFatal",
];
pub const ALL_CATEGORIES: u8 = 0b1_1111;

/// Where messages go; boxed so the plugin can hold a pointer to it.
pub struct Sink {
    pub logger: Logger,
    pub name: CString,
    /// Bit k: category `CATEGORIES[k]` is enabled.
    pub enabled: Cell<u8>,
}

impl Sink {
    /// Log if the message's category is enabled; errors are always logged,
    /// as both standards require.
    pub fn log(&self, status: c_int, category: &CStr, message: &str) {
        let bit = CATEGORIES
            .iter()
            .position(|c| c.as_bytes() == category.to_bytes())
            .map_or(0, |k| 1u8 << k);
        if status < ERROR && self.enabled.get() & bit == 0 {
            return;
        }
        let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the importer's callbacks with strings valid for the call.
        unsafe {
            match self.logger {
                Logger::V3(Some(f), env) => f(env, status, category.as_ptr(), text.as_ptr()),
                // The message is the format itself, '%' escaped, with no
                // arguments: importers that cannot read C variadic
                // arguments still get the text.
                Logger::V2(Some(f), env) => {
                    let format = CString::new(text.as_bytes().iter().fold(
                        Vec::with_capacity(text.as_bytes().len()),
                        |mut v, b| {
                            v.push(*b);
                            if *b == b'%' {
                                v.push(b'%');
                            }
                            v
                        },
                    ))
                    .unwrap_or_default();
                    f(
                        env,
                        self.name.as_ptr(),
                        status,
                        category.as_ptr(),
                        format.as_ptr(),
                    )
                }
                _ => {}
            }
        }
    }

    pub fn set_all(&self, on: bool) {
        self.enabled.set(if on { ALL_CATEGORIES } else { 0 });
    }

    /// Enable or disable one category; false if there is no such category.
    pub fn set_category(&self, name: &str, on: bool) -> bool {
        let Some(k) = CATEGORIES.iter().position(|c| *c == name) else {
            return false;
        };
        let bits = self.enabled.get();
        self.enabled
            .set(if on { bits | 1 << k } else { bits & !(1 << k) });
        true
    }
}

/// The plugin's log callback: forwards to the importer.
unsafe extern "C" fn plugin_log(
    data: *mut c_void,
    status: c_int,
    _category: *const c_char,
    message: *const c_char,
) {
    if let (Some(sink), false) = ((data as *const Sink).as_ref(), message.is_null()) {
        let text = CStr::from_ptr(message).to_string_lossy();
        sink.log(status, category(status), &text);
    }
}

/// The standard log category for a status.
pub fn category(status: c_int) -> &'static CStr {
    match status {
        0 => c"logStatusOK",
        1 => c"logStatusWarning",
        2 => c"logStatusDiscard",
        3 => c"logStatusError",
        _ => c"logStatusFatal",
    }
}

/// FMI states of a co-simulation FMU without event mode (sequence.rs has
/// the standard's names and which calls each allows).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    /// FMI 3.0 configuration mode: structural parameters may be set.
    Configuration,
    Initialization,
    /// FMI 3.0 step mode; FMI 2.0 stepComplete.
    Step,
    /// FMI 2.0 stepFailed: doStep returned Discard.
    StepFailed,
    Terminated,
    /// FMI 2.0 error: a call returned fmi2Error. (FMI 3.0 goes to Terminated.)
    Error,
    /// A call returned FATAL: only freeing the instance is legal.
    Broken,
}

pub use physrc_abi::fmi_numbering::{Half, Scalar};
pub use physrc_abi::raw::{slice, slice_mut};

pub struct Adapter {
    pub plugin: Plugin,
    raw: *mut ffi::physrc_instance_t,
    pub phase: Phase,
    pub time: f64,
    pub sink: Box<Sink>,
    _host: Box<ffi::physrc_host_t>,
    config: Config,
    /// FMI 2.0 value reference → the scalar it is.
    pub scalars: Vec<Scalar>,
    /// FMI 3.0 value reference of `time`.
    pub time_vr: u32,
    pub buf_f: Vec<f64>,
    pub buf_i: Vec<i64>,
    /// FMI 3.0 (else 2.0): which call table and state names apply.
    pub v3: bool,
    /// The stop time the importer declared; no step may pass it.
    pub stop_time: Option<f64>,
}

/// How far `currentCommunicationPoint` may be from the FMU's time, and a
/// step's end from the stop time: 1e-12 relative to the time (at least 1e-12
/// s). Importers that compute each point as `start + k * h` instead of
/// adding `h` to the last one differ from the FMU's time by a few units in
/// the last place; any real gap or overlap is many orders larger.
pub fn time_tolerance(t: f64) -> f64 {
    1e-12 * t.abs().max(1.0)
}

/// The resources folder from FMI 2.0's `file:` URI.
pub fn uri_path(uri: &str) -> PathBuf {
    let rest = uri
        .strip_prefix("file://localhost")
        .or_else(|| uri.strip_prefix("file://"))
        .or_else(|| uri.strip_prefix("file:"))
        .unwrap_or(uri);
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    PathBuf::from(String::from_utf8_lossy(&out).into_owned())
}

/// `resources/` found from this library's own location
/// (`<fmu>/binaries/<platform>/<id>.so`), for importers that pass no path.
pub fn own_resources() -> Option<PathBuf> {
    #[cfg(unix)]
    {
        let mut info: libc::Dl_info = unsafe { std::mem::zeroed() };
        // SAFETY: dladdr on the address of a function of this library.
        let found = unsafe { libc::dladdr(own_resources as *const c_void, &mut info) };
        if found == 0 || info.dli_fname.is_null() {
            return None;
        }
        let so = unsafe { CStr::from_ptr(info.dli_fname) }
            .to_string_lossy()
            .into_owned();
        Some(
            Path::new(&so)
                .parent()?
                .parent()?
                .parent()?
                .join("resources"),
        )
    }
    #[cfg(not(unix))]
    None
}

impl Adapter {
    /// Load the plugin from `resources`, check the token, instantiate and
    /// apply the exported start values; a failure is logged and gives None.
    pub fn new(resources: &Path, token: &str, sink: Box<Sink>) -> Option<Box<Adapter>> {
        let refuse = |sink: &Sink, message: String| {
            sink.log(ERROR, c"logStatusError", &message);
            None
        };
        let config = match Config::read(resources) {
            Ok(c) => c,
            Err(e) => return refuse(&sink, e),
        };
        if config.token != token {
            let message = format!(
                "instantiation token '{token}' does not match this FMU's '{}'",
                config.token
            );
            return refuse(&sink, message);
        }
        let library = config
            .library
            .split('/')
            .fold(resources.to_path_buf(), |p, part| p.join(part));
        let plugin = match Plugin::open(&library, &config.component) {
            Ok(p) => p,
            Err(e) => return refuse(&sink, e),
        };
        let host = Box::new(ffi::physrc_host_t {
            struct_size: size_of::<ffi::physrc_host_t>() as u32,
            host_data: &*sink as *const Sink as *mut c_void,
            log: Some(plugin_log),
        });
        // SAFETY: the loaded table and its own pointer; the plugin copies
        // the arguments.
        let raw =
            unsafe { physrc_abi_host::instantiate(plugin.ptr, &plugin.table, &host, &sink.name) };
        if raw.is_null() {
            let message = format!(
                "the plugin component '{}' failed to instantiate",
                config.component
            );
            return refuse(&sink, message);
        }
        let time_vr = fmi_numbering::time_value_ref(plugin.vars.iter().map(|v| v.value_ref));
        let mut adapter = Box::new(Adapter {
            plugin,
            raw,
            phase: Phase::Instantiated,
            time: 0.0,
            sink,
            _host: host,
            config,
            scalars: Vec::new(),
            time_vr,
            buf_f: Vec::new(),
            buf_i: Vec::new(),
            v3: false,
            stop_time: None,
        });
        adapter.v3 = matches!(adapter.sink.logger, Logger::V3(..));
        if failed(adapter.apply_starts()) {
            adapter.fail(ERROR, "the start values set at export were refused");
            return None;
        }
        Some(adapter)
    }

    /// Array lengths from the current structural parameter values, and the
    /// FMI 2.0 scalar numbering over them.
    pub fn refresh_lengths(&mut self) -> c_int {
        for k in 0..self.plugin.sizing.len() {
            let (array, by, factor) = {
                let d = &self.plugin.sizing[k];
                (d.array, d.by, d.factor)
            };
            let mut n = [0i64];
            let code = self.get_i64(&[by], &mut n);
            if failed(code) {
                return code;
            }
            if let Some(v) = self.plugin.vars.iter_mut().find(|v| v.value_ref == array) {
                v.length = dimension::length(factor, n[0]);
            }
        }
        // The same numbering as the host's model description writer.
        self.scalars = fmi_numbering::scalars(
            self.plugin
                .vars
                .iter()
                .map(|v| (v.length, !v.f64, v.structural)),
        );
        OK
    }

    /// Whether `vr` is a structural parameter.
    pub fn is_structural(&self, vr: u32) -> bool {
        self.plugin
            .vars
            .iter()
            .any(|v| v.value_ref == vr && v.structural)
    }

    fn apply_starts(&mut self) -> c_int {
        for i in 0..self.config.starts.len() {
            let status = match &self.config.starts[i] {
                StartValues::F64(vr, v) => {
                    let v = v.clone();
                    self.set_f64(&[*vr], &v)
                }
                StartValues::I64(vr, v) => {
                    let v = v.clone();
                    self.set_i64(&[*vr], &v)
                }
            };
            if failed(status) {
                return status;
            }
        }
        self.refresh_lengths()
    }

    /// Log an error of the adapter itself and return `status`.
    pub fn fail(&self, status: c_int, message: &str) -> c_int {
        self.sink.log(status, category(status), message);
        status
    }

    /// Refuse a call the standard's table (sequence.rs) does not allow in
    /// the current state: function, state and the states that would allow it.
    pub fn require(&self, function: &str) -> Result<(), c_int> {
        let allowed = crate::sequence::states(function);
        if allowed.contains(&self.phase) {
            return Ok(());
        }
        let names: Vec<&str> = allowed
            .iter()
            .map(|p| crate::sequence::name(*p, self.v3))
            .collect();
        let version = if self.v3 { "FMI 3.0" } else { "FMI 2.0" };
        Err(self.fail(
            ERROR,
            &format!(
                "{function} is illegal in state {}: {version} allows it only in {}",
                crate::sequence::name(self.phase, self.v3),
                names.join(", ")
            ),
        ))
    }

    /// The per-variable rule for setting `vr` in this state (sequence.rs).
    pub fn require_settable(&self, function: &str, vr: u32) -> Result<(), c_int> {
        let Some(var) = self.plugin.vars.iter().find(|v| v.value_ref == vr) else {
            return Ok(()); // the plugin names the unknown reference
        };
        match crate::sequence::may_set(var, self.phase, self.v3) {
            None => Ok(()),
            Some(why) => Err(self.fail(
                ERROR,
                &format!(
                    "{function}: value reference {vr} cannot be set in state {}: {why}",
                    crate::sequence::name(self.phase, self.v3)
                ),
            )),
        }
    }

    /// The communication-point rule of doStep: the step starts at the
    /// FMU's time, has a positive finite size and ends by the stop time.
    pub fn check_step(&self, function: &str, t: f64, h: f64) -> Result<(), c_int> {
        let state = crate::sequence::name(self.phase, self.v3);
        let refuse =
            |why: String| Err(self.fail(ERROR, &format!("{function} in state {state}: {why}")));
        if !(t.is_finite() && h.is_finite() && h > 0.0) {
            return refuse(format!(
                "currentCommunicationPoint {t} and communicationStepSize {h} must be finite and the step size > 0"
            ));
        }
        if (t - self.time).abs() > time_tolerance(self.time) {
            return refuse(format!(
                "currentCommunicationPoint {t} is not the FMU's time {} (the previous step ended there; tolerance {:e})",
                self.time,
                time_tolerance(self.time)
            ));
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + time_tolerance(stop) {
                return refuse(format!(
                    "the step from {t} by {h} ends after the stop time {stop} the importer declared"
                ));
            }
        }
        Ok(())
    }

    /// The plugin's status; the reason was logged through the plugin's callback.
    fn status(&mut self, code: c_int) -> c_int {
        if code >= FATAL {
            self.phase = Phase::Broken;
        }
        code
    }

    /// The typed calls on the plugin instance.
    fn calls(&self) -> Calls<'_> {
        // SAFETY: `raw` came from this table's instantiate and is freed only
        // on drop; FMI serializes the calls on one instance.
        unsafe { Calls::new(&self.plugin.table, self.raw) }
    }

    pub fn set_f64(&mut self, vrs: &[u32], values: &[f64]) -> c_int {
        let code = self.calls().set_f64(vrs, values);
        self.status(code)
    }

    pub fn get_f64(&mut self, vrs: &[u32], values: &mut [f64]) -> c_int {
        let code = self.calls().get_f64(vrs, values);
        self.status(code)
    }

    pub fn set_i64(&mut self, vrs: &[u32], values: &[i64]) -> c_int {
        let code = self.calls().set_i64(vrs, values);
        self.status(code)
    }

    pub fn get_i64(&mut self, vrs: &[u32], values: &mut [i64]) -> c_int {
        let code = self.calls().get_i64(vrs, values);
        self.status(code)
    }

    /// The FMI 2.0 scalar `vr` of type f64 (`want_f64`) or i64.
    pub fn scalar(&mut self, vr: u32, want_f64: bool) -> Result<Scalar, c_int> {
        match self.scalars.get(vr as usize) {
            Some(s) if self.plugin.vars[s.var].f64 == want_f64 => Ok(*s),
            _ => Err(self.fail(ERROR, &format!("unknown value reference {vr} of this type"))),
        }
    }

    pub fn enter_initialization(&mut self, start: f64, stop: Option<f64>) -> c_int {
        let code = self.calls().enter_initialization(start);
        let code = self.status(code);
        if !failed(code) {
            self.time = start;
            self.stop_time = stop;
            self.phase = Phase::Initialization;
        }
        code
    }

    pub fn exit_initialization(&mut self) -> c_int {
        let code = self.calls().exit_initialization();
        let code = self.status(code);
        if !failed(code) {
            self.phase = Phase::Step;
        }
        code
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> c_int {
        let code = self.calls().do_step(t, h);
        let code = self.status(code);
        if !failed(code) {
            self.time = t + h;
        } else if code == DISCARD && !self.v3 {
            self.phase = Phase::StepFailed;
        }
        code
    }

    pub fn terminate(&mut self) -> c_int {
        let code = self.calls().terminate();
        let code = self.status(code);
        if !failed(code) {
            self.phase = Phase::Terminated;
        }
        code
    }

    pub fn reset(&mut self) -> c_int {
        let code = self.calls().reset();
        let code = self.status(code);
        if !failed(code) {
            self.phase = Phase::Instantiated;
            self.time = 0.0;
            self.stop_time = None;
            return self.apply_starts();
        }
        code
    }

    /// A snapshot in the checked format of state.rs.
    pub fn snapshot(&mut self) -> Result<Vec<u8>, c_int> {
        let bytes = match self.calls().get_state() {
            None => return Err(self.fail(ERROR, "the component does not support state snapshots")),
            Some(Err((_, code))) => return Err(self.status(code)),
            Some(Ok(bytes)) => bytes,
        };
        Ok(crate::state::encode(
            &self.config.token,
            self.phase,
            self.time,
            &bytes,
        ))
    }

    /// Check `bytes` as a state of this FMU (state.rs); the reason names `function`.
    pub fn check_state(&self, function: &str, bytes: &[u8]) -> Result<(), c_int> {
        match crate::state::decode(bytes, &self.config.token) {
            Ok(_) => Ok(()),
            Err(why) => Err(self.fail(ERROR, &format!("{function}: the FMU state {why}"))),
        }
    }

    pub fn restore(&mut self, function: &str, bytes: &[u8]) -> c_int {
        if self.plugin.table.set_state.is_none() {
            return self.fail(ERROR, "the component does not support state snapshots");
        }
        let decoded = match crate::state::decode(bytes, &self.config.token) {
            Ok(d) => d,
            Err(why) => return self.fail(ERROR, &format!("{function}: the FMU state {why}")),
        };
        let (phase, time, plugin) = (decoded.phase, decoded.time, decoded.plugin);
        let code = self.calls().set_state(plugin).unwrap_or(ERROR);
        let code = self.status(code);
        if !failed(code) {
            self.time = time;
            self.phase = phase;
        }
        code
    }
}

impl Drop for Adapter {
    fn drop(&mut self) {
        // Created by this component's instantiate, freed once, here.
        self.calls().free();
    }
}

/// Run an exported function's body with the instance, catching panics (a
/// panic must not cross into the importer): FATAL, and the instance is
/// broken. An ERROR moves the instance to the state the standard
/// prescribes: Terminated (FMI 3.0) or error (FMI 2.0), from which only
/// reading, state restore, reset and freeing are legal.
pub unsafe fn with(instance: *mut c_void, f: impl FnOnce(&mut Adapter) -> c_int) -> c_int {
    let Some(adapter) = (instance as *mut Adapter).as_mut() else {
        return ERROR;
    };
    if adapter.phase == Phase::Broken {
        return adapter.fail(
            ERROR,
            "the instance failed fatally; only freeing it is legal",
        );
    }
    let ptr = adapter as *mut Adapter;
    match physrc_abi::contain(|| f(&mut *ptr)) {
        Ok(code) => {
            let adapter = &mut *ptr;
            if code == ERROR && adapter.phase != Phase::Broken {
                adapter.phase = if adapter.v3 {
                    Phase::Terminated
                } else {
                    Phase::Error
                };
            }
            code
        }
        Err(_) => {
            let adapter = &mut *ptr;
            adapter.phase = Phase::Broken;
            adapter.fail(FATAL, "internal error (panic) in the physrc FMU adapter")
        }
    }
}

/// An FMU state: the snapshot bytes, boxed.
pub type StateBox = Vec<u8>;
