//! The FMI 3.0 co-simulation functions. Signatures follow the FMI 3.0
//! standard; every function the standard defines is exported, those
//! outside co-simulation without events answer with an error.

use crate::adapter::{
    failed, own_resources, slice, slice_mut, with, Adapter, Logger, Phase, Sink, StateBox,
    ALL_CATEGORIES, ERROR, OK,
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
    set_debug_logging(instance, "fmi3SetDebugLogging", on, _n, _categories)
}

/// fmi3SetDebugLogging / fmi2SetDebugLogging: all categories (n = 0) or
/// the ones named, which must be the model description's `LogCategories`.
pub unsafe fn set_debug_logging(
    instance: Instance,
    function: &'static str,
    on: bool,
    n: usize,
    categories: *const *const c_char,
) -> c_int {
    with(instance, |a| {
        if let Err(code) = a.require(function) {
            return code;
        }
        let Some(names) = slice(categories, n) else {
            return a.fail(
                ERROR,
                &format!("{function}: NULL categories with nCategories = {n}"),
            );
        };
        if names.is_empty() {
            a.sink.set_all(on);
            return OK;
        }
        for p in names {
            let name = if p.is_null() {
                String::new()
            } else {
                CStr::from_ptr(*p).to_string_lossy().into_owned()
            };
            if !a.sink.set_category(&name, on) {
                let known = crate::adapter::CATEGORIES.join(", ");
                return a.fail(
                    ERROR,
                    &format!("{function}: unknown log category '{name}' (this FMU's LogCategories: {known})"),
                );
            }
        }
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
        enabled: Cell::new(if logging_on { ALL_CATEGORIES } else { 0 }),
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
    stop_time_defined: bool,
    stop_time: f64,
) -> c_int {
    with(instance, |a| {
        if let Err(code) = a.require("fmi3EnterInitializationMode") {
            return code;
        }
        if !start_time.is_finite()
            || (stop_time_defined && (stop_time.is_nan() || stop_time < start_time))
        {
            return a.fail(
                ERROR,
                &format!("fmi3EnterInitializationMode in state Instantiated: startTime {start_time} must be finite and stopTime {stop_time} not before it"),
            );
        }
        a.enter_initialization(start_time, stop_time_defined.then_some(stop_time))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: Instance) -> c_int {
    lifecycle(
        instance,
        "fmi3ExitInitializationMode",
        Adapter::exit_initialization,
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(instance: Instance) -> c_int {
    lifecycle(instance, "fmi3Terminate", Adapter::terminate)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: Instance) -> c_int {
    lifecycle(instance, "fmi3Reset", Adapter::reset)
}

/// A state change without arguments, in the states `function`'s table row allows.
pub unsafe fn lifecycle(
    instance: Instance,
    function: &'static str,
    f: fn(&mut Adapter) -> c_int,
) -> c_int {
    with(instance, |a| match a.require(function) {
        Ok(()) => f(a),
        Err(code) => code,
    })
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
        if let Err(code) = a
            .require("fmi3DoStep")
            .and_then(|()| a.check_step("fmi3DoStep", t, h))
        {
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

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: Instance,
    vrs: *const u32,
    nvr: usize,
    values: *mut f64,
    nvalues: usize,
) -> c_int {
    with(instance, |a| {
        if let Err(code) = a.require("fmi3GetFloat64") {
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
                if failed(code) {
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
    ($fmi:ident, $method:ident, $t:ty, $ptr:ty, $slice:ident, $set:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $fmi(
            instance: Instance,
            vrs: *const u32,
            nvr: usize,
            values: $ptr,
            nvalues: usize,
        ) -> c_int {
            with(instance, |a| {
                if let Err(code) = a.require(stringify!($fmi)) {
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
                if $set && vrs.contains(&a.time_vr) {
                    return a.fail(
                        ERROR,
                        concat!(
                            stringify!($fmi),
                            ": the independent variable time cannot be set"
                        ),
                    );
                }
                if $set {
                    for vr in vrs {
                        if let Err(code) = a.require_settable(stringify!($fmi), *vr) {
                            return code;
                        }
                    }
                }
                a.$method(vrs, values)
            })
        }
    };
}

passthrough!(fmi3SetFloat64, set_f64, f64, *const f64, slice, true);
passthrough!(fmi3SetInt64, set_i64, i64, *const i64, slice, true);
passthrough!(fmi3GetInt64, get_i64, i64, *mut i64, slice_mut, false);

/// Get/set of types a physrc component never has: legal for zero value
/// references, an error naming the reference otherwise.
macro_rules! no_variables {
    ($($fmi:ident($($arg:ident: $t:ty),*);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $fmi(instance: Instance, vrs: *const u32, nvr: usize, $($arg: $t),*) -> c_int {
            $(let _ = $arg;)*
            with(instance, |a| {
                // The value types share the state rows of Float64; clocks,
                // intervals and shifts never have variables here.
                let name = stringify!($fmi);
                let row = match name {
                    _ if ["Clock", "Interval", "Shift"].iter().any(|w| name.contains(w)) => None,
                    _ if name.starts_with("fmi3Get") => Some("fmi3GetFloat64"),
                    _ => Some("fmi3SetFloat64"),
                };
                if let Some(row) = row {
                    if !crate::sequence::states(row).contains(&a.phase) {
                        return a.fail(ERROR, &format!(
                            "{name} is illegal in state {}",
                            crate::sequence::name(a.phase, true)
                        ));
                    }
                }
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
    get_state(instance, "fmi3GetFMUState", state)
}

/// fmi3GetFMUState / fmi2GetFMUstate: a new state, or the one `*state` points to overwritten.
pub unsafe fn get_state(
    instance: Instance,
    function: &'static str,
    state: *mut *mut c_void,
) -> c_int {
    with(instance, |a| {
        if let Err(code) = a.require(function) {
            return code;
        }
        if state.is_null() {
            return a.fail(ERROR, &format!("{function}: NULL state pointer"));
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
    set_state(instance, "fmi3SetFMUState", state)
}

pub unsafe fn set_state(instance: Instance, function: &'static str, state: *mut c_void) -> c_int {
    with(instance, |a| {
        if let Err(code) = a.require(function) {
            return code;
        }
        match (state as *const StateBox).as_ref() {
            Some(bytes) => a.restore(function, bytes),
            None => a.fail(ERROR, &format!("{function}: NULL state")),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(instance: Instance, state: *mut *mut c_void) -> c_int {
    free_state(instance, "fmi3FreeFMUState", state)
}

pub unsafe fn free_state(
    instance: Instance,
    function: &'static str,
    state: *mut *mut c_void,
) -> c_int {
    with(instance, |a| {
        if let Err(code) = a.require(function) {
            return code;
        }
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
    state_size(instance, "fmi3SerializedFMUStateSize", state, size)
}

pub unsafe fn state_size(
    instance: Instance,
    function: &'static str,
    state: *mut c_void,
    size: *mut usize,
) -> c_int {
    with(instance, |a| {
        if let Err(code) = a.require(function) {
            return code;
        }
        match ((state as *const StateBox).as_ref(), size.is_null()) {
            (Some(bytes), false) => {
                *size = bytes.len();
                OK
            }
            _ => a.fail(ERROR, &format!("{function}: NULL state or size")),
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
    serialize(instance, "fmi3SerializeFMUState", state, out, size)
}

pub unsafe fn serialize(
    instance: Instance,
    function: &'static str,
    state: *mut c_void,
    out: *mut u8,
    size: usize,
) -> c_int {
    with(instance, |a| {
        if let Err(code) = a.require(function) {
            return code;
        }
        match ((state as *const StateBox).as_ref(), slice_mut(out, size)) {
            (Some(bytes), Some(out)) if bytes.len() == out.len() => {
                out.copy_from_slice(bytes);
                OK
            }
            _ => a.fail(
                ERROR,
                &format!(
                    "{function}: NULL state or buffer, or a size other than the serialized size"
                ),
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
    deserialize(instance, "fmi3DeserializeFMUState", bytes, size, state)
}

/// fmi3DeserializeFMUState / fmi2DeSerializeFMUstate: the bytes are checked
/// (state.rs) before a state is made of them.
pub unsafe fn deserialize(
    instance: Instance,
    function: &'static str,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> c_int {
    with(instance, |a| {
        if let Err(code) = a.require(function) {
            return code;
        }
        let (Some(bytes), false) = (slice(bytes, size), state.is_null()) else {
            return a.fail(ERROR, &format!("{function}: NULL buffer or state pointer"));
        };
        if let Err(code) = a.check_state(function, bytes) {
            return code;
        }
        match ((*state) as *mut StateBox).as_mut() {
            Some(existing) => *existing = bytes.to_vec(),
            None => *state = Box::into_raw(Box::new(bytes.to_vec())) as *mut c_void,
        }
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterConfigurationMode(instance: Instance) -> c_int {
    with(instance, |a| {
        match a.require("fmi3EnterConfigurationMode") {
            Ok(()) if a.plugin.sizing.is_empty() => a.fail(
                ERROR,
                "fmi3EnterConfigurationMode in state Instantiated: this FMU has no structural parameters",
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
    with(instance, |a| match a.require("fmi3ExitConfigurationMode") {
        Ok(()) => {
            a.phase = Phase::Instantiated;
            OK
        }
        Err(code) => code,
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
        if let Err(code) = a.require("fmi3GetUInt64") {
            return code;
        }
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
        if let Err(code) = a.require("fmi3SetUInt64") {
            return code;
        }
        let (Some(vrs), Some(values)) = (slice(vrs, nvr), slice(values, nvalues)) else {
            return a.fail(ERROR, "fmi3SetUInt64: NULL array with a non-zero count");
        };
        if let Err(code) = structural_only(a, vrs, "fmi3SetUInt64") {
            return code;
        }
        for vr in vrs {
            if let Err(code) = a.require_settable("fmi3SetUInt64", *vr) {
                return code;
            }
        }
        let Ok(narrow) = values
            .iter()
            .map(|v| i64::try_from(*v))
            .collect::<Result<Vec<i64>, _>>()
        else {
            return a.fail(ERROR, "fmi3SetUInt64: value out of range");
        };
        let code = a.set_i64(vrs, &narrow);
        if failed(code) {
            return code;
        }
        a.refresh_lengths()
    })
}
