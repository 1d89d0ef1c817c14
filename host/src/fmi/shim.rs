//! The import shim: a physrc component function table implemented in the
//! host over an FMU's co-simulation functions. The rest of the host loads an
//! FMU as an ordinary physrc library and drives it through the same C ABI
//! calls as any plugin, so no experiment code knows about FMI.
//!
//! The shim keeps the physrc lifecycle rules (legal states, value
//! references, lengths, finite inputs, `h > 0`) itself, so a foreign FMU
//! sees only legal FMI call sequences.

use super::binary::{Api, Binary, Callbacks2, FmuState, Instance as FmuInstance, Status};
use super::model::{Kind, ModelDescription};
use crate::plugin::{Start, VarDesc};
use physrc_abi::{ffi, Causality, VarType};
use std::cell::RefCell;
use std::collections::HashMap;
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Arc;

/// One physrc variable over one FMI variable (FMI 3.0, arrays included) or
/// over `name[0]`…`name[n-1]` scalars (FMI 2.0).
pub struct ShimVar {
    pub desc: VarDesc,
    pub fmi_vrs: Vec<u32>,
    pub kind: Kind,
}

/// Everything instances of one imported FMU share.
pub struct Shared {
    pub file: String,
    pub md: ModelDescription,
    pub binary: Binary,
    /// `resourcePath` (FMI 3.0) or `fmuResourceLocation` URI (FMI 2.0).
    pub resources: CString,
    pub token: CString,
    pub vars: Vec<ShimVar>,
    by_vr: HashMap<u32, usize>,
}

impl Shared {
    pub fn new(
        file: String,
        md: ModelDescription,
        binary: Binary,
        resources: CString,
        vars: Vec<ShimVar>,
    ) -> Shared {
        let by_vr = vars
            .iter()
            .enumerate()
            .map(|(i, v)| (v.desc.value_ref, i))
            .collect();
        Shared {
            token: CString::new(md.token.replace('\0', "")).expect("NULs removed"),
            file,
            md,
            binary,
            resources,
            vars,
            by_vr,
        }
    }
}

/// The function table handed to the host, with the FMU it reaches.
/// `table` comes first so the host's component pointer leads back here.
#[repr(C)]
pub struct ShimComponent {
    table: ffi::physrc_component_t,
    shared: Arc<Shared>,
    _descriptor: Box<super::table::RawDescriptor>,
}

// SAFETY: the table is immutable after construction and its functions may
// be called from any thread (instances are serialized by the host); the FMU
// binary's functions are shared the same way.
unsafe impl Send for ShimComponent {}
unsafe impl Sync for ShimComponent {}

impl ShimComponent {
    pub fn new(shared: Arc<Shared>, desc: &crate::plugin::ComponentDesc) -> Box<ShimComponent> {
        let raw = super::table::RawDescriptor::new(desc);
        Box::new(ShimComponent {
            table: ffi::physrc_component_t {
                struct_size: size_of::<ffi::physrc_component_t>() as u32,
                descriptor: &raw.descriptor,
                instantiate: Some(instantiate),
                free_instance: Some(free_instance),
                set_f64: Some(set_f64),
                get_f64: Some(get_f64),
                set_i64: Some(set_i64),
                get_i64: Some(get_i64),
                enter_initialization: Some(enter_initialization),
                exit_initialization: Some(exit_initialization),
                do_step: Some(do_step),
                terminate: Some(terminate),
                reset: Some(reset),
                state_size: Some(state_size),
                get_state: Some(get_state),
                set_state: Some(set_state),
                last_error: Some(last_error),
            },
            shared,
            _descriptor: raw,
        })
    }

    pub fn table(&self) -> *const ffi::physrc_component_t {
        &self.table
    }
}

/// The physrc lifecycle states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Initialization,
    Step,
    Terminated,
    Fatal,
}

/// Where the FMU's log messages go: the physrc host callback, and the last
/// error-level message for `last_error`. Boxed and passed to the FMU as its
/// environment pointer; only shared references are taken.
struct Sink {
    host: ffi::physrc_host_t,
    fmu_error: RefCell<String>,
}

impl Sink {
    fn forward(&self, status: Status, category: *const c_char, message: *const c_char) {
        if status >= ffi::PHYSRC_ERROR && !message.is_null() {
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
                unsafe { log(self.host.host_data, status.min(4), category, message) };
            }
        }
    }
}

unsafe extern "C" fn log3(
    env: *mut c_void,
    status: Status,
    cat: *const c_char,
    msg: *const c_char,
) {
    if let Some(sink) = (env as *const Sink).as_ref() {
        sink.forward(status, cat, msg);
    }
}

unsafe extern "C" fn log2(
    env: *mut c_void,
    _name: *const c_char,
    status: Status,
    cat: *const c_char,
    msg: *const c_char,
) {
    log3(env, status, cat, msg);
}

#[cfg(unix)]
unsafe extern "C" fn allocate(n: usize, size: usize) -> *mut c_void {
    libc::calloc(n, size)
}

#[cfg(unix)]
unsafe extern "C" fn release(p: *mut c_void) {
    libc::free(p)
}

/// One instance: the FMU instance, the physrc state and the values set
/// before initialization (FMI forbids reading them back then).
struct ShimInstance {
    shared: Arc<Shared>,
    fmu: FmuInstance,
    phase: Phase,
    sink: Box<Sink>,
    _callbacks: Box<Callbacks2>,
    last_error: CString,
    values: Vec<Start>,
    first_h: Option<f64>,
    scratch_vrs: Vec<u32>,
    scratch_i32: Vec<i32>,
}

type Outcome<T = ()> = Result<T, (Status, String)>;

fn error<T>(message: impl Into<String>) -> Outcome<T> {
    Err((ffi::PHYSRC_ERROR, message.into()))
}

fn starts(shared: &Shared) -> Vec<Start> {
    shared.vars.iter().map(|v| v.desc.start.clone()).collect()
}

impl ShimInstance {
    /// Map an FMI status onto physrc's, taking the reason from the FMU's log.
    fn fmi(&mut self, function: &str, code: Status) -> Outcome {
        let code = if code == 5 { ffi::PHYSRC_ERROR } else { code };
        match code {
            ffi::PHYSRC_OK | ffi::PHYSRC_WARNING => Ok(()),
            _ => {
                if code >= ffi::PHYSRC_FATAL || !(0..=4).contains(&code) {
                    self.phase = Phase::Fatal;
                }
                let logged = std::mem::take(&mut *self.sink.fmu_error.borrow_mut());
                let status = ["OK", "Warning", "Discard", "Error", "Fatal"]
                    .get(code as usize)
                    .copied()
                    .unwrap_or("an unknown status");
                let mut message = format!("{}: {function} returned {status}", self.shared.file);
                if !logged.is_empty() {
                    message = format!("{message}: {logged}");
                }
                Err((code.clamp(ffi::PHYSRC_DISCARD, ffi::PHYSRC_FATAL), message))
            }
        }
    }

    fn require(&self, allowed: &[Phase], what: &str) -> Outcome {
        if self.phase == Phase::Fatal {
            return Err((
                ffi::PHYSRC_ERROR,
                format!("{what}: the instance failed fatally; only free_instance is legal"),
            ));
        }
        if allowed.contains(&self.phase) {
            Ok(())
        } else {
            error(format!("{what} is illegal in state {:?}", self.phase))
        }
    }

    /// Check a get/set request and return the variable indices.
    fn lookup(&self, vrs: &[u32], nvalues: usize, ty: VarType, set: bool) -> Outcome<Vec<usize>> {
        let mut total = 0usize;
        let mut out = Vec::with_capacity(vrs.len());
        for vr in vrs {
            let Some(&i) = self.shared.by_vr.get(vr) else {
                return error(format!("unknown value reference {vr}"));
            };
            let var = &self.shared.vars[i].desc;
            if var.var_type != ty {
                return error(format!(
                    "'{}' is of type {}, not {ty}",
                    var.name, var.var_type
                ));
            }
            if set {
                let legal = match var.causality {
                    Causality::Parameter => {
                        matches!(self.phase, Phase::Instantiated | Phase::Initialization)
                    }
                    Causality::Input => matches!(
                        self.phase,
                        Phase::Instantiated | Phase::Initialization | Phase::Step
                    ),
                    _ => {
                        return error(format!(
                            "'{}' is an {} and cannot be set",
                            var.name, var.causality
                        ))
                    }
                };
                if !legal {
                    return error(format!(
                        "setting {} '{}' is illegal in state {:?}",
                        var.causality, var.name, self.phase
                    ));
                }
            }
            total += var.length;
            out.push(i);
        }
        if total != nvalues {
            return error(format!(
                "{nvalues} values given, the variables hold {total}"
            ));
        }
        Ok(out)
    }

    /// The FMI value references of the variables, element by element.
    fn expand(&mut self, indices: &[usize]) {
        self.scratch_vrs.clear();
        for &i in indices {
            self.scratch_vrs
                .extend_from_slice(&self.shared.vars[i].fmi_vrs);
        }
    }

    fn remember<T: Copy>(
        &mut self,
        indices: &[usize],
        values: &[T],
        pick: fn(&mut Start) -> Option<&mut Vec<T>>,
    ) {
        let mut at = 0;
        for &i in indices {
            if let Some(store) = pick(&mut self.values[i]) {
                let n = store.len();
                store.copy_from_slice(&values[at..at + n]);
                at += n;
            }
        }
    }

    fn recall<T: Copy>(
        &self,
        indices: &[usize],
        out: &mut [T],
        pick: fn(&Start) -> Option<&Vec<T>>,
    ) {
        let mut at = 0;
        for &i in indices {
            if let Some(store) = pick(&self.values[i]) {
                out[at..at + store.len()].copy_from_slice(store);
                at += store.len();
            }
        }
    }

    fn set_f64(&mut self, vrs: &[u32], values: &[f64]) -> Outcome {
        self.require(
            &[Phase::Instantiated, Phase::Initialization, Phase::Step],
            "set_f64",
        )?;
        let indices = self.lookup(vrs, values.len(), VarType::F64, true)?;
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return error(format!("non-finite value {v}"));
        }
        self.expand(&indices);
        let (fmu, n) = (self.fmu, self.scratch_vrs.len());
        let code = match &self.shared.binary.api {
            // SAFETY: n references; one value per scalar (FMI 2.0) or per element (FMI 3.0).
            Api::V3(a) => unsafe {
                (a.set_f64)(
                    fmu,
                    self.scratch_vrs.as_ptr(),
                    n,
                    values.as_ptr(),
                    values.len(),
                )
            },
            Api::V2(a) => unsafe {
                (a.set_real)(fmu, self.scratch_vrs.as_ptr(), n, values.as_ptr())
            },
        };
        self.fmi("set Float64", code)?;
        self.remember(&indices, values, f64s_mut);
        Ok(())
    }

    fn get_f64(&mut self, vrs: &[u32], values: &mut [f64]) -> Outcome {
        self.require(
            &[
                Phase::Instantiated,
                Phase::Initialization,
                Phase::Step,
                Phase::Terminated,
            ],
            "get_f64",
        )?;
        let indices = self.lookup(vrs, values.len(), VarType::F64, false)?;
        if self.phase == Phase::Instantiated {
            self.recall(&indices, values, f64s);
            return Ok(());
        }
        self.expand(&indices);
        let (fmu, n) = (self.fmu, self.scratch_vrs.len());
        let code = match &self.shared.binary.api {
            // SAFETY: n references; one value per scalar (FMI 2.0) or per element (FMI 3.0).
            Api::V3(a) => unsafe {
                (a.get_f64)(
                    fmu,
                    self.scratch_vrs.as_ptr(),
                    n,
                    values.as_mut_ptr(),
                    values.len(),
                )
            },
            Api::V2(a) => unsafe {
                (a.get_real)(fmu, self.scratch_vrs.as_ptr(), n, values.as_mut_ptr())
            },
        };
        self.fmi("get Float64", code)
    }

    fn set_i64(&mut self, vrs: &[u32], values: &[i64]) -> Outcome {
        self.require(
            &[Phase::Instantiated, Phase::Initialization, Phase::Step],
            "set_i64",
        )?;
        let indices = self.lookup(vrs, values.len(), VarType::I64, true)?;
        self.expand(&indices);
        let (fmu, n) = (self.fmu, self.scratch_vrs.len());
        let code = match &self.shared.binary.api {
            // SAFETY: n references; one value per scalar (FMI 2.0) or per element (FMI 3.0).
            Api::V3(a) => unsafe {
                (a.set_i64)(
                    fmu,
                    self.scratch_vrs.as_ptr(),
                    n,
                    values.as_ptr(),
                    values.len(),
                )
            },
            Api::V2(a) => {
                self.scratch_i32.clear();
                for v in values {
                    let Ok(x) = i32::try_from(*v) else {
                        return error(format!("{v} does not fit an FMI 2.0 Integer (32 bits)"));
                    };
                    self.scratch_i32.push(x);
                }
                unsafe {
                    (a.set_integer)(fmu, self.scratch_vrs.as_ptr(), n, self.scratch_i32.as_ptr())
                }
            }
        };
        self.fmi("set Int64", code)?;
        self.remember(&indices, values, i64s_mut);
        Ok(())
    }

    fn get_i64(&mut self, vrs: &[u32], values: &mut [i64]) -> Outcome {
        self.require(
            &[
                Phase::Instantiated,
                Phase::Initialization,
                Phase::Step,
                Phase::Terminated,
            ],
            "get_i64",
        )?;
        let indices = self.lookup(vrs, values.len(), VarType::I64, false)?;
        if self.phase == Phase::Instantiated {
            self.recall(&indices, values, i64s);
            return Ok(());
        }
        self.expand(&indices);
        let (fmu, n) = (self.fmu, self.scratch_vrs.len());
        let code = match &self.shared.binary.api {
            // SAFETY: n references; one value per scalar (FMI 2.0) or per element (FMI 3.0).
            Api::V3(a) => unsafe {
                (a.get_i64)(
                    fmu,
                    self.scratch_vrs.as_ptr(),
                    n,
                    values.as_mut_ptr(),
                    values.len(),
                )
            },
            Api::V2(a) => {
                self.scratch_i32.resize(n, 0);
                let code = unsafe {
                    (a.get_integer)(
                        fmu,
                        self.scratch_vrs.as_ptr(),
                        n,
                        self.scratch_i32.as_mut_ptr(),
                    )
                };
                for (out, v) in values.iter_mut().zip(&self.scratch_i32) {
                    *out = i64::from(*v);
                }
                code
            }
        };
        self.fmi("get Int64", code)
    }

    fn enter_initialization(&mut self, start_time: f64) -> Outcome {
        self.require(&[Phase::Instantiated], "enter_initialization")?;
        if !start_time.is_finite() {
            return error(format!("start time {start_time} is not finite"));
        }
        let fmu = self.fmu;
        match &self.shared.binary.api {
            Api::V3(a) => {
                let code =
                    unsafe { (a.enter_initialization)(fmu, false, 0.0, start_time, false, 0.0) };
                self.fmi("fmi3EnterInitializationMode", code)?;
            }
            Api::V2(a) => {
                let (setup, enter) = (a.setup_experiment, a.enter_initialization);
                let code = unsafe { setup(fmu, 0, 0.0, start_time, 0, 0.0) };
                self.fmi("fmi2SetupExperiment", code)?;
                let code = unsafe { enter(fmu) };
                self.fmi("fmi2EnterInitializationMode", code)?;
            }
        }
        self.phase = Phase::Initialization;
        Ok(())
    }

    fn plain(
        &mut self,
        allowed: &[Phase],
        next: Phase,
        which: fn(&Api) -> (&'static str, unsafe extern "C" fn(FmuInstance) -> Status),
    ) -> Outcome {
        let (name, f) = which(&self.shared.binary.api);
        self.require(allowed, name)?;
        let code = unsafe { f(self.fmu) };
        self.fmi(name, code)?;
        self.phase = next;
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Outcome {
        self.require(&[Phase::Step], "do_step")?;
        if !(h.is_finite() && h > 0.0) || !t.is_finite() {
            return error(format!(
                "do_step(t={t}, h={h}): t must be finite and h finite and > 0"
            ));
        }
        if !self.shared.md.variable_step {
            match self.first_h {
                Some(first) if first != h => {
                    return error(format!(
                        "{} cannot handle a variable communication step size (canHandleVariableCommunicationStepSize is false): first step {first}, now {h}",
                        self.shared.file
                    ))
                }
                _ => self.first_h = Some(h),
            }
        }
        let fmu = self.fmu;
        match &self.shared.binary.api {
            Api::V3(a) => {
                let (mut event, mut stop, mut early, mut reached) = (false, false, false, t);
                let code = unsafe {
                    (a.do_step)(
                        fmu,
                        t,
                        h,
                        false,
                        &mut event,
                        &mut stop,
                        &mut early,
                        &mut reached,
                    )
                };
                self.fmi("fmi3DoStep", code)?;
                if stop {
                    return Err((
                        ffi::PHYSRC_DISCARD,
                        format!(
                            "{}: the FMU asked to terminate the simulation at t={reached}",
                            self.shared.file
                        ),
                    ));
                }
            }
            Api::V2(a) => {
                let code = unsafe { (a.do_step)(fmu, t, h, 1) };
                self.fmi("fmi2DoStep", code)?;
            }
        }
        Ok(())
    }

    fn reset(&mut self) -> Outcome {
        self.plain(
            &[
                Phase::Instantiated,
                Phase::Initialization,
                Phase::Step,
                Phase::Terminated,
            ],
            Phase::Instantiated,
            |api| match api {
                Api::V3(a) => ("fmi3Reset", a.reset),
                Api::V2(a) => ("fmi2Reset", a.reset),
            },
        )?;
        self.values = starts(&self.shared);
        self.first_h = None;
        Ok(())
    }

    /// Take the FMU's state, hand it to `use_state`, and free it.
    fn with_state<T>(
        &mut self,
        use_state: impl FnOnce(&super::binary::State3, FmuInstance, FmuState) -> (Status, T),
    ) -> Outcome<T> {
        self.require(&[Phase::Step], "get_state")?;
        let shared = Arc::clone(&self.shared);
        let state_fns = match &shared.binary.api {
            Api::V3(a) => a.state.as_ref(),
            Api::V2(a) => a.state.as_ref(),
        };
        let Some(s) = state_fns else {
            return error("the FMU cannot get, set and serialize its state");
        };
        let mut state: FmuState = std::ptr::null_mut();
        let code = unsafe { (s.get)(self.fmu, &mut state) };
        self.fmi("GetFMUState", code)?;
        let (code, value) = use_state(s, self.fmu, state);
        unsafe { (s.free)(self.fmu, &mut state) };
        self.fmi("SerializeFMUState", code)?;
        Ok(value)
    }

    fn set_state(&mut self, bytes: &[u8]) -> Outcome {
        self.require(&[Phase::Step], "set_state")?;
        let shared = Arc::clone(&self.shared);
        let state_fns = match &shared.binary.api {
            Api::V3(a) => a.state.as_ref(),
            Api::V2(a) => a.state.as_ref(),
        };
        let Some(s) = state_fns else {
            return error("the FMU cannot get, set and serialize its state");
        };
        let mut state: FmuState = std::ptr::null_mut();
        let code = unsafe { (s.deserialize)(self.fmu, bytes.as_ptr(), bytes.len(), &mut state) };
        self.fmi("DeserializeFMUState", code)?;
        let code = unsafe { (s.set)(self.fmu, state) };
        unsafe { (s.free)(self.fmu, &mut state) };
        self.fmi("SetFMUState", code)
    }
}

fn f64s(s: &Start) -> Option<&Vec<f64>> {
    match s {
        Start::F64(v) => Some(v),
        Start::I64(_) => None,
    }
}
fn f64s_mut(s: &mut Start) -> Option<&mut Vec<f64>> {
    match s {
        Start::F64(v) => Some(v),
        Start::I64(_) => None,
    }
}
fn i64s(s: &Start) -> Option<&Vec<i64>> {
    match s {
        Start::I64(v) => Some(v),
        Start::F64(_) => None,
    }
}
fn i64s_mut(s: &mut Start) -> Option<&mut Vec<i64>> {
    match s {
        Start::I64(v) => Some(v),
        Start::F64(_) => None,
    }
}

/// Run one instance call: report a failure through the host log and
/// `last_error`, and return its status.
unsafe fn call(
    instance: *mut ffi::physrc_instance_t,
    f: impl FnOnce(&mut ShimInstance) -> Outcome,
) -> Status {
    let Some(inst) = (instance as *mut ShimInstance).as_mut() else {
        return ffi::PHYSRC_ERROR;
    };
    match f(inst) {
        Ok(()) => {
            inst.last_error = CString::default();
            ffi::PHYSRC_OK
        }
        Err((status, message)) => {
            let text = CString::new(message.replace('\0', " ")).expect("NULs replaced");
            if let Some(log) = inst.sink.host.log {
                log(
                    inst.sink.host.host_data,
                    status,
                    c"fmu".as_ptr(),
                    text.as_ptr(),
                );
            }
            inst.last_error = text;
            status
        }
    }
}

unsafe extern "C" fn instantiate(
    component: *const ffi::physrc_component_t,
    host: *const ffi::physrc_host_t,
    name: *const c_char,
) -> *mut ffi::physrc_instance_t {
    let Some(component) = (component as *const ShimComponent).as_ref() else {
        return std::ptr::null_mut();
    };
    let shared = Arc::clone(&component.shared);
    let host = host.as_ref().copied().unwrap_or(ffi::physrc_host_t {
        struct_size: size_of::<ffi::physrc_host_t>() as u32,
        host_data: std::ptr::null_mut(),
        log: None,
    });
    let name: CString = if name.is_null() {
        c"physrc".into()
    } else {
        CStr::from_ptr(name).into()
    };
    let sink = Box::new(Sink {
        host,
        fmu_error: RefCell::new(String::new()),
    });
    let env = &*sink as *const Sink as *mut c_void;
    let callbacks = Box::new(Callbacks2 {
        logger: Some(log2),
        #[cfg(unix)]
        allocate: Some(allocate),
        #[cfg(unix)]
        free: Some(release),
        #[cfg(not(unix))]
        allocate: None,
        #[cfg(not(unix))]
        free: None,
        step_finished: None,
        environment: env,
    });
    let fmu = match &shared.binary.api {
        Api::V3(a) => (a.instantiate)(
            name.as_ptr(),
            shared.token.as_ptr(),
            shared.resources.as_ptr(),
            false,
            true,
            false,
            false,
            std::ptr::null(),
            0,
            env,
            Some(log3),
            std::ptr::null(),
        ),
        Api::V2(a) => (a.instantiate)(
            name.as_ptr(),
            1, // fmi2CoSimulation
            shared.token.as_ptr(),
            shared.resources.as_ptr(),
            &*callbacks,
            0,
            1,
        ),
    };
    if fmu.is_null() {
        let logged = sink.fmu_error.borrow().clone();
        let message = format!(
            "{}: the FMU's instantiate function returned NULL{}",
            shared.file,
            if logged.is_empty() {
                String::new()
            } else {
                format!(": {logged}")
            }
        );
        let text = CString::new(message.replace('\0', " ")).expect("NULs replaced");
        if let Some(log) = host.log {
            log(
                host.host_data,
                ffi::PHYSRC_FATAL,
                c"fmu".as_ptr(),
                text.as_ptr(),
            );
        }
        return std::ptr::null_mut();
    }
    let values = starts(&shared);
    Box::into_raw(Box::new(ShimInstance {
        shared,
        fmu,
        phase: Phase::Instantiated,
        sink,
        _callbacks: callbacks,
        last_error: CString::default(),
        values,
        first_h: None,
        scratch_vrs: Vec::new(),
        scratch_i32: Vec::new(),
    })) as *mut ffi::physrc_instance_t
}

unsafe extern "C" fn free_instance(instance: *mut ffi::physrc_instance_t) {
    if instance.is_null() {
        return;
    }
    let inst = Box::from_raw(instance as *mut ShimInstance);
    match &inst.shared.binary.api {
        Api::V3(a) => (a.free_instance)(inst.fmu),
        Api::V2(a) => (a.free_instance)(inst.fmu),
    }
}

/// Slices from the raw arguments; NULL with a non-zero count is an error.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    match (p.is_null(), n) {
        (_, 0) => Some(&[]),
        (true, _) => None,
        (false, _) => Some(std::slice::from_raw_parts(p, n)),
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    match (p.is_null(), n) {
        (_, 0) => Some(&mut []),
        (true, _) => None,
        (false, _) => Some(std::slice::from_raw_parts_mut(p, n)),
    }
}

macro_rules! accessor {
    ($name:ident, $method:ident, $t:ty, $ptr:ty, $slice:ident) => {
        unsafe extern "C" fn $name(
            instance: *mut ffi::physrc_instance_t,
            vrs: *const u32,
            nvr: usize,
            values: $ptr,
            nvalues: usize,
        ) -> Status {
            call(instance, |inst| {
                let (Some(vrs), Some(values)) = (slice(vrs, nvr), $slice(values, nvalues)) else {
                    return error("NULL array with a non-zero count");
                };
                inst.$method(vrs, values)
            })
        }
    };
}

accessor!(set_f64, set_f64, f64, *const f64, slice);
accessor!(get_f64, get_f64, f64, *mut f64, slice_mut);
accessor!(set_i64, set_i64, i64, *const i64, slice);
accessor!(get_i64, get_i64, i64, *mut i64, slice_mut);

unsafe extern "C" fn enter_initialization(instance: *mut ffi::physrc_instance_t, t: f64) -> Status {
    call(instance, |inst| inst.enter_initialization(t))
}

unsafe extern "C" fn exit_initialization(instance: *mut ffi::physrc_instance_t) -> Status {
    call(instance, |inst| {
        inst.plain(&[Phase::Initialization], Phase::Step, |api| match api {
            Api::V3(a) => ("fmi3ExitInitializationMode", a.exit_initialization),
            Api::V2(a) => ("fmi2ExitInitializationMode", a.exit_initialization),
        })
    })
}

unsafe extern "C" fn do_step(instance: *mut ffi::physrc_instance_t, t: f64, h: f64) -> Status {
    call(instance, |inst| inst.do_step(t, h))
}

unsafe extern "C" fn terminate(instance: *mut ffi::physrc_instance_t) -> Status {
    call(instance, |inst| {
        inst.plain(
            &[Phase::Initialization, Phase::Step],
            Phase::Terminated,
            |api| match api {
                Api::V3(a) => ("fmi3Terminate", a.terminate),
                Api::V2(a) => ("fmi2Terminate", a.terminate),
            },
        )
    })
}

unsafe extern "C" fn reset(instance: *mut ffi::physrc_instance_t) -> Status {
    call(instance, |inst| inst.reset())
}

unsafe extern "C" fn state_size(instance: *mut ffi::physrc_instance_t, size: *mut usize) -> Status {
    call(instance, |inst| {
        if size.is_null() {
            return error("NULL size pointer");
        }
        let n = inst.with_state(|s, fmu, state| {
            let mut n = 0usize;
            (unsafe { (s.size)(fmu, state, &mut n) }, n)
        })?;
        *size = n;
        Ok(())
    })
}

unsafe extern "C" fn get_state(
    instance: *mut ffi::physrc_instance_t,
    buffer: *mut u8,
    size: usize,
) -> Status {
    call(instance, |inst| {
        let Some(out) = slice_mut(buffer, size) else {
            return error("NULL buffer with a non-zero size");
        };
        let bytes = inst.with_state(|s, fmu, state| {
            let mut n = 0usize;
            let code = unsafe { (s.size)(fmu, state, &mut n) };
            if code > ffi::PHYSRC_WARNING {
                return (code, Vec::new());
            }
            let mut bytes = vec![0u8; n];
            (
                unsafe { (s.serialize)(fmu, state, bytes.as_mut_ptr(), n) },
                bytes,
            )
        })?;
        if bytes.len() != out.len() {
            return error(format!(
                "the state holds {} bytes, the buffer {}",
                bytes.len(),
                out.len()
            ));
        }
        out.copy_from_slice(&bytes);
        Ok(())
    })
}

unsafe extern "C" fn set_state(
    instance: *mut ffi::physrc_instance_t,
    buffer: *const u8,
    size: usize,
) -> Status {
    call(instance, |inst| {
        let Some(bytes) = slice(buffer, size) else {
            return error("NULL buffer with a non-zero size");
        };
        inst.set_state(bytes)
    })
}

unsafe extern "C" fn last_error(instance: *mut ffi::physrc_instance_t) -> *const c_char {
    match (instance as *const ShimInstance).as_ref() {
        Some(inst) => inst.last_error.as_ptr(),
        None => c"NULL instance".as_ptr(),
    }
}
