//! The FMI 3.0 co-simulation functions. Signatures follow the FMI 3.0
//! standard; every function the standard defines is exported, those
//! outside co-simulation without events answer with an error.

use crate::adapter::{
    own_resources, slice, slice_mut, with, Adapter, Logger, Phase, Sink, StateBox, ERROR, OK,
};
use std::cell::Cell;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::PathBuf;

type Instance = *mut c_void;
type Log = crate::adapter::Log3;

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: Instance,
    on: bool,
    _n: usize,
    _categories: *const *const c_char,
) -> c_int {
    with(instance, |a| {
        a.sink.logging_on.set(on);
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    name: *const c_char,
    token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required: *const u32,
    _n_required: usize,
    environment: *mut c_void,
    log: Option<Log>,
    _intermediate_update: *const c_void,
) -> Instance {
    let text =
        |p: *const c_char| (!p.is_null()).then(|| CStr::from_ptr(p).to_string_lossy().into_owned());
    let sink = Box::new(Sink {
        logger: Logger::V3(log, environment),
        name: CString::new(text(name).unwrap_or_default()).unwrap_or_default(),
        logging_on: Cell::new(logging_on),
    });
    let fail = |sink: &Sink, message: &str| {
        sink.log(ERROR, c"logStatusError", message);
        std::ptr::null_mut()
    };
    if event_mode_used {
        return fail(
            &sink,
            "this FMU has no event mode (eventModeUsed must be false)",
        );
    }
    let resources = match text(resource_path).filter(|p| !p.is_empty()) {
        Some(p) => PathBuf::from(p),
        None => match own_resources() {
            Some(p) => p,
            None => return fail(&sink, "no resource path given and none found"),
        },
    };
    let token = text(token).unwrap_or_default();
    match Adapter::new(&resources, &token, sink) {
        Some(adapter) => Box::into_raw(adapter) as Instance,
        None => std::ptr::null_mut(),
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    _environment: *mut c_void,
    _log: Option<Log>,
) -> Instance {
    std::ptr::null_mut()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    _environment: *mut c_void,
    _log: Option<Log>,
    _clock_update: *const c_void,
    _lock: *const c_void,
    _unlock: *const c_void,
) -> Instance {
    std::ptr::null_mut()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: Instance) {
    if !instance.is_null() {
        drop(Box::from_raw(instance as *mut Adapter));
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: Instance,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: bool,
    _stop_time: f64,
) -> c_int {
    with(instance, |a| {
        match a.require(&[Phase::Instantiated], "fmi3EnterInitializationMode") {
            Ok(()) => a.enter_initialization(start_time),
            Err(code) => code,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: Instance) -> c_int {
    with(instance, |a| {
        match a.require(&[Phase::Initialization], "fmi3ExitInitializationMode") {
            Ok(()) => a.exit_initialization(),
            Err(code) => code,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(instance: Instance) -> c_int {
    with(instance, |a| {
        match a.require(&[Phase::Initialization, Phase::Step], "fmi3Terminate") {
            Ok(()) => a.terminate(),
            Err(code) => code,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: Instance) -> c_int {
    with(instance, |a| a.reset())
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    instance: Instance,
    t: f64,
    h: f64,
    _no_set_state_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> c_int {
    with(instance, |a| {
        if let Err(code) = a.require(&[Phase::Step], "fmi3DoStep") {
            return code;
        }
        let code = a.do_step(t, h);
        for flag in [event_handling_needed, terminate_simulation, early_return] {
            if !flag.is_null() {
                *flag = false;
            }
        }
        if !last_successful_time.is_null() {
            *last_successful_time = a.time;
        }
        code
    })
}

const READABLE: &[Phase] = &[Phase::Initialization, Phase::Step, Phase::Terminated];
const WRITABLE: &[Phase] = &[Phase::Instantiated, Phase::Initialization, Phase::Step];

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: Instance,
    vrs: *const u32,
    nvr: usize,
    values: *mut f64,
    nvalues: usize,
) -> c_int {
    with(instance, |a| {
        if let Err(code) = a.require(READABLE, "fmi3GetFloat64") {
            return code;
        }
        let (Some(vrs), Some(values)) = (slice(vrs, nvr), slice_mut(values, nvalues)) else {
            return a.fail(ERROR, "fmi3GetFloat64: NULL array with a non-zero count");
        };
        if !vrs.contains(&a.time_vr) {
            return a.get_f64(vrs, values);
        }
        // `time` is the adapter's: read variable by variable.
        let mut at = 0;
        for vr in vrs {
            let n = if *vr == a.time_vr {
                1
            } else {
                a.plugin
                    .vars
                    .iter()
                    .find(|v| v.value_ref == *vr)
                    .map_or(1, |v| v.length)
            };
            if at + n > values.len() {
                return a.fail(ERROR, "fmi3GetFloat64: nValues is too small");
            }
            if *vr == a.time_vr {
                values[at] = a.time;
            } else {
                let code = a.get_f64(&[*vr], &mut values[at..at + n]);
                if code > 1 {
                    return code;
                }
            }
            at += n;
        }
        OK
    })
}

/// Set and get of the physrc types, passed through (the plugin checks
/// value references, lengths and causality).
macro_rules! passthrough {
    ($fmi:ident, $method:ident, $t:ty, $ptr:ty, $slice:ident, $states:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $fmi(
            instance: Instance,
            vrs: *const u32,
            nvr: usize,
            values: $ptr,
            nvalues: usize,
        ) -> c_int {
            with(instance, |a| {
                if let Err(code) = a.require($states, stringify!($fmi)) {
                    return code;
                }
                let (Some(vrs), Some(values)) = (slice(vrs, nvr), $slice(values, nvalues)) else {
                    return a.fail(
                        ERROR,
                        concat!(stringify!($fmi), ": NULL array with a non-zero count"),
                    );
                };
                if vrs.iter().any(|vr| a.is_structural(*vr)) {
                    return a.fail(
                        ERROR,
                        concat!(
                            stringify!($fmi),
                            ": a structural parameter is a UInt64 (fmi3SetUInt64 / fmi3GetUInt64)"
                        ),
                    );
                }
                if vrs.contains(&a.time_vr) {
                    return a.fail(
                        ERROR,
                        concat!(
                            stringify!($fmi),
                            ": the independent variable time cannot be set"
                        ),
                    );
                }
                a.$method(vrs, values)
            })
        }
    };
}

passthrough!(fmi3SetFloat64, set_f64, f64, *const f64, slice, WRITABLE);
passthrough!(fmi3SetInt64, set_i64, i64, *const i64, slice, WRITABLE);
passthrough!(fmi3GetInt64, get_i64, i64, *mut i64, slice_mut, READABLE);

/// Get/set of types a physrc component never has: legal for zero value
/// references, an error naming the reference otherwise.
macro_rules! no_variables {
    ($($fmi:ident($($arg:ident: $t:ty),*);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $fmi(instance: Instance, vrs: *const u32, nvr: usize, $($arg: $t),*) -> c_int {
            $(let _ = $arg;)*
            with(instance, |a| {
                if nvr == 0 {
                    return OK;
                }
                let vr = if vrs.is_null() { 0 } else { *vrs };
                a.fail(ERROR, &format!("{}: no variable of this type has value reference {vr}", stringify!($fmi)))
            })
        }
    )*};
}

no_variables! {
    fmi3GetFloat32(v: *mut f32, n: usize);
    fmi3GetInt8(v: *mut i8, n: usize);
    fmi3GetUInt8(v: *mut u8, n: usize);
    fmi3GetInt16(v: *mut i16, n: usize);
    fmi3GetUInt16(v: *mut u16, n: usize);
    fmi3GetInt32(v: *mut i32, n: usize);
    fmi3GetUInt32(v: *mut u32, n: usize);
    fmi3GetBoolean(v: *mut bool, n: usize);
    fmi3GetString(v: *mut *const c_char, n: usize);
    fmi3GetBinary(sizes: *mut usize, v: *mut *const u8, n: usize);
    fmi3GetClock(v: *mut bool);
    fmi3SetFloat32(v: *const f32, n: usize);
    fmi3SetInt8(v: *const i8, n: usize);
    fmi3SetUInt8(v: *const u8, n: usize);
    fmi3SetInt16(v: *const i16, n: usize);
    fmi3SetUInt16(v: *const u16, n: usize);
    fmi3SetInt32(v: *const i32, n: usize);
    fmi3SetUInt32(v: *const u32, n: usize);
    fmi3SetBoolean(v: *const bool, n: usize);
    fmi3SetString(v: *const *const c_char, n: usize);
    fmi3SetBinary(sizes: *const usize, v: *const *const u8, n: usize);
    fmi3SetClock(v: *const bool);
    fmi3GetIntervalDecimal(v: *mut f64, q: *mut c_int);
    fmi3GetIntervalFraction(c: *mut u64, r: *mut u64, q: *mut c_int);
    fmi3GetShiftDecimal(v: *mut f64);
    fmi3GetShiftFraction(c: *mut u64, r: *mut u64);
    fmi3SetIntervalDecimal(v: *const f64);
    fmi3SetIntervalFraction(c: *const u64, r: *const u64);
    fmi3SetShiftDecimal(v: *const f64);
    fmi3SetShiftFraction(c: *const u64, r: *const u64);
}

/// Functions of interfaces and modes physrc FMUs do not have.
macro_rules! unsupported {
    ($($fmi:ident($($arg:ident: $t:ty),*);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $fmi(instance: Instance, $($arg: $t),*) -> c_int {
            $(let _ = $arg;)*
            with(instance, |a| a.fail(ERROR, concat!(stringify!($fmi), " is not supported: a physrc FMU is co-simulation without events")))
        }
    )*};
}

unsupported! {
    fmi3EnterEventMode();
    fmi3EnterStepMode();
    fmi3EnterContinuousTimeMode();
    fmi3EvaluateDiscreteStates();
    fmi3UpdateDiscreteStates(a: *mut bool, b: *mut bool, c: *mut bool, d: *mut bool, e: *mut bool, f: *mut f64);
    fmi3CompletedIntegratorStep(a: bool, b: *mut bool, c: *mut bool);
    fmi3SetTime(t: f64);
    fmi3SetContinuousStates(x: *const f64, n: usize);
    fmi3GetContinuousStateDerivatives(x: *mut f64, n: usize);
    fmi3GetEventIndicators(x: *mut f64, n: usize);
    fmi3GetContinuousStates(x: *mut f64, n: usize);
    fmi3GetNominalsOfContinuousStates(x: *mut f64, n: usize);
    fmi3GetNumberOfEventIndicators(n: *mut usize);
    fmi3GetNumberOfContinuousStates(n: *mut usize);
    fmi3GetOutputDerivatives(vrs: *const u32, nvr: usize, orders: *const i32, v: *mut f64, n: usize);
    fmi3ActivateModelPartition(clock: u32, t: f64);
    fmi3GetNumberOfVariableDependencies(vr: u32, n: *mut usize);
    fmi3GetVariableDependencies(vr: u32, e: *mut usize, i: *mut u32, ei: *mut usize, k: *mut c_int, n: usize);
    fmi3GetDirectionalDerivative(u: *const u32, nu: usize, k: *const u32, nk: usize, s: *const f64, ns: usize, o: *mut f64, no: usize);
    fmi3GetAdjointDerivative(u: *const u32, nu: usize, k: *const u32, nk: usize, s: *const f64, ns: usize, o: *mut f64, no: usize);
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(instance: Instance, state: *mut *mut c_void) -> c_int {
    with(instance, |a| {
        if state.is_null() {
            return a.fail(ERROR, "fmi3GetFMUState: NULL state pointer");
        }
        match a.snapshot() {
            Ok(bytes) => {
                match ((*state) as *mut StateBox).as_mut() {
                    Some(existing) => *existing = bytes,
                    None => *state = Box::into_raw(Box::new(bytes)) as *mut c_void,
                }
                OK
            }
            Err(code) => code,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(instance: Instance, state: *mut c_void) -> c_int {
    with(instance, |a| match (state as *const StateBox).as_ref() {
        Some(bytes) => a.restore(bytes),
        None => a.fail(ERROR, "fmi3SetFMUState: NULL state"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(instance: Instance, state: *mut *mut c_void) -> c_int {
    with(instance, |_| {
        if !state.is_null() && !(*state).is_null() {
            drop(Box::from_raw(*state as *mut StateBox));
            *state = std::ptr::null_mut();
        }
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    instance: Instance,
    state: *mut c_void,
    size: *mut usize,
) -> c_int {
    with(instance, |a| {
        match ((state as *const StateBox).as_ref(), size.is_null()) {
            (Some(bytes), false) => {
                *size = bytes.len();
                OK
            }
            _ => a.fail(ERROR, "fmi3SerializedFMUStateSize: NULL state or size"),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    instance: Instance,
    state: *mut c_void,
    out: *mut u8,
    size: usize,
) -> c_int {
    with(instance, |a| {
        match ((state as *const StateBox).as_ref(), slice_mut(out, size)) {
            (Some(bytes), Some(out)) if bytes.len() == out.len() => {
                out.copy_from_slice(bytes);
                OK
            }
            _ => a.fail(
                ERROR,
                "fmi3SerializeFMUState: NULL state or buffer, or wrong size",
            ),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    instance: Instance,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> c_int {
    with(instance, |a| match (slice(bytes, size), state.is_null()) {
        (Some(bytes), false) => {
            *state = Box::into_raw(Box::new(bytes.to_vec())) as *mut c_void;
            OK
        }
        _ => a.fail(
            ERROR,
            "fmi3DeserializeFMUState: NULL buffer or state pointer",
        ),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterConfigurationMode(instance: Instance) -> c_int {
    with(instance, |a| {
        match a.require(&[Phase::Instantiated], "fmi3EnterConfigurationMode") {
            Ok(()) if a.plugin.sizing.is_empty() => a.fail(
                ERROR,
                "fmi3EnterConfigurationMode: this FMU has no structural parameters",
            ),
            Ok(()) => {
                a.phase = Phase::Configuration;
                OK
            }
            Err(code) => code,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitConfigurationMode(instance: Instance) -> c_int {
    with(instance, |a| {
        match a.require(&[Phase::Configuration], "fmi3ExitConfigurationMode") {
            Ok(()) => {
                a.phase = Phase::Instantiated;
                OK
            }
            Err(code) => code,
        }
    })
}

/// Check that every reference is a structural parameter (the only UInt64 variables).
fn structural_only(a: &Adapter, vrs: &[u32], function: &str) -> Result<(), c_int> {
    match vrs.iter().find(|vr| !a.is_structural(**vr)) {
        Some(vr) => Err(a.fail(ERROR, &format!("{function}: {vr} is not a UInt64 variable"))),
        None => Ok(()),
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetUInt64(
    instance: Instance,
    vrs: *const u32,
    nvr: usize,
    values: *mut u64,
    nvalues: usize,
) -> c_int {
    with(instance, |a| {
        let (Some(vrs), Some(values)) = (slice(vrs, nvr), slice_mut(values, nvalues)) else {
            return a.fail(ERROR, "fmi3GetUInt64: NULL array with a non-zero count");
        };
        if let Err(code) = structural_only(a, vrs, "fmi3GetUInt64") {
            return code;
        }
        let mut wide = vec![0i64; values.len()];
        let code = a.get_i64(vrs, &mut wide);
        for (out, v) in values.iter_mut().zip(&wide) {
            *out = (*v).max(0) as u64;
        }
        code
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetUInt64(
    instance: Instance,
    vrs: *const u32,
    nvr: usize,
    values: *const u64,
    nvalues: usize,
) -> c_int {
    with(instance, |a| {
        if let Err(code) = a.require(
            &[Phase::Instantiated, Phase::Configuration],
            "fmi3SetUInt64",
        ) {
            return code;
        }
        let (Some(vrs), Some(values)) = (slice(vrs, nvr), slice(values, nvalues)) else {
            return a.fail(ERROR, "fmi3SetUInt64: NULL array with a non-zero count");
        };
        if let Err(code) = structural_only(a, vrs, "fmi3SetUInt64") {
            return code;
        }
        let Ok(narrow) = values
            .iter()
            .map(|v| i64::try_from(*v))
            .collect::<Result<Vec<i64>, _>>()
        else {
            return a.fail(ERROR, "fmi3SetUInt64: value out of range");
        };
        let code = a.set_i64(vrs, &narrow);
        if code > 1 {
            return code;
        }
        a.refresh_lengths()
    })
}
