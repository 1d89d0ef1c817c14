//! The FMI 2.0 co-simulation functions. FMI 2.0 has no arrays and no
//! 64-bit integers: value reference k is the k-th scalar of the physrc
//! variable table, an Int64 element being two scalars (its `.hi` and `.lo`
//! halves), and a set rewrites the whole physrc variable with one element
//! (or half) changed.

use crate::adapter::{
    failed, own_resources, slice, slice_mut, uri_path, with, Adapter, Half, Logger, Scalar, Sink,
    ALL_CATEGORIES, DISCARD, ERROR, OK,
};
use crate::fmi3;
use std::cell::Cell;
use std::ffi::{c_char, c_int, c_void, CStr, CString};

type Component = *mut c_void;

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct Callbacks {
    logger: Option<crate::adapter::Log2>,
    allocate: *const c_void,
    free: *const c_void,
    step_finished: *const c_void,
    environment: *mut c_void,
}

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Component,
    on: c_int,
    n: usize,
    categories: *const *const c_char,
) -> c_int {
    fmi3::set_debug_logging(c, "fmi2SetDebugLogging", on != 0, n, categories)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    name: *const c_char,
    kind: c_int,
    guid: *const c_char,
    location: *const c_char,
    functions: *const Callbacks,
    _visible: c_int,
    logging_on: c_int,
) -> Component {
    let text =
        |p: *const c_char| (!p.is_null()).then(|| CStr::from_ptr(p).to_string_lossy().into_owned());
    let (logger, environment) = functions
        .as_ref()
        .map_or((None, std::ptr::null_mut()), |f| (f.logger, f.environment));
    let sink = Box::new(Sink {
        logger: Logger::V2(logger, environment),
        name: CString::new(text(name).unwrap_or_default()).unwrap_or_default(),
        enabled: Cell::new(if logging_on != 0 { ALL_CATEGORIES } else { 0 }),
    });
    if kind != 1 {
        sink.log(
            ERROR,
            c"logStatusError",
            "this FMU supports co-simulation only (fmi2CoSimulation)",
        );
        return std::ptr::null_mut();
    }
    let resources = match text(location).filter(|p| !p.is_empty()) {
        Some(uri) => uri_path(&uri),
        None => match own_resources() {
            Some(p) => p,
            None => {
                sink.log(
                    ERROR,
                    c"logStatusError",
                    "no resource location given and none found",
                );
                return std::ptr::null_mut();
            }
        },
    };
    match Adapter::new(&resources, &text(guid).unwrap_or_default(), sink) {
        Some(adapter) => Box::into_raw(adapter) as Component,
        None => std::ptr::null_mut(),
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Component) {
    fmi3::fmi3FreeInstance(c)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Component,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start: f64,
    stop_defined: c_int,
    stop: f64,
) -> c_int {
    with(c, |a| {
        if let Err(code) = a.require("fmi2SetupExperiment") {
            return code;
        }
        if !start.is_finite() || (stop_defined != 0 && (stop.is_nan() || stop < start)) {
            return a.fail(
                ERROR,
                &format!("fmi2SetupExperiment in state instantiated: startTime {start} must be finite and stopTime {stop} not before it"),
            );
        }
        a.time = start;
        a.stop_time = (stop_defined != 0).then_some(stop);
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Component) -> c_int {
    with(c, |a| match a.require("fmi2EnterInitializationMode") {
        Ok(()) => a.enter_initialization(a.time, a.stop_time),
        Err(code) => code,
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Component) -> c_int {
    fmi3::lifecycle(
        c,
        "fmi2ExitInitializationMode",
        Adapter::exit_initialization,
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Component) -> c_int {
    fmi3::lifecycle(c, "fmi2Terminate", Adapter::terminate)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Component) -> c_int {
    fmi3::lifecycle(c, "fmi2Reset", Adapter::reset)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(c: Component, t: f64, h: f64, _new_step: c_int) -> c_int {
    with(c, |a| {
        match a
            .require("fmi2DoStep")
            .and_then(|()| a.check_step("fmi2DoStep", t, h))
        {
            Ok(()) => a.do_step(t, h),
            Err(code) => code,
        }
    })
}

/// The physrc type behind an FMI 2.0 scalar type: the adapter's buffer for
/// one whole variable, and the plugin's get/set.
trait Wide: Copy + Default {
    const F64: bool;
    fn buffer(a: &mut Adapter) -> &mut Vec<Self>;
    fn get(a: &mut Adapter, vr: u32, values: &mut [Self]) -> c_int;
    fn set(a: &mut Adapter, vr: u32, values: &[Self]) -> c_int;
}

impl Wide for f64 {
    const F64: bool = true;
    fn buffer(a: &mut Adapter) -> &mut Vec<f64> {
        &mut a.buf_f
    }
    fn get(a: &mut Adapter, vr: u32, values: &mut [f64]) -> c_int {
        a.get_f64(&[vr], values)
    }
    fn set(a: &mut Adapter, vr: u32, values: &[f64]) -> c_int {
        a.set_f64(&[vr], values)
    }
}

impl Wide for i64 {
    const F64: bool = false;
    fn buffer(a: &mut Adapter) -> &mut Vec<i64> {
        &mut a.buf_i
    }
    fn get(a: &mut Adapter, vr: u32, values: &mut [i64]) -> c_int {
        a.get_i64(&[vr], values)
    }
    fn set(a: &mut Adapter, vr: u32, values: &[i64]) -> c_int {
        a.set_i64(&[vr], values)
    }
}

/// Locate scalar `vr` and read its whole physrc variable into the buffer.
fn read<T: Wide>(a: &mut Adapter, vr: u32) -> Result<Scalar, c_int> {
    let scalar = a.scalar(vr, T::F64)?;
    let var = &a.plugin.vars[scalar.var];
    let (pvr, n) = (var.value_ref, var.length);
    let mut buf = std::mem::take(T::buffer(a));
    buf.resize(n, T::default());
    let code = T::get(a, pvr, &mut buf);
    *T::buffer(a) = buf;
    if failed(code) {
        return Err(code);
    }
    Ok(scalar)
}

/// fmi2Get*: each scalar from its variable, converted by `narrow`.
unsafe fn get_scalars<T: Wide, U>(
    c: Component,
    function: &str,
    vrs: *const u32,
    n: usize,
    out: *mut U,
    narrow: impl Fn(&Adapter, u32, T, Half) -> Result<U, c_int>,
) -> c_int {
    with(c, |a| {
        if let Err(code) = a.require(function) {
            return code;
        }
        let (Some(vrs), Some(out)) = (slice(vrs, n), slice_mut(out, n)) else {
            return a.fail(
                ERROR,
                &format!("{function}: NULL array with a non-zero count"),
            );
        };
        for (vr, out) in vrs.iter().zip(out) {
            if let Some(s) = a.scalars.get(*vr as usize) {
                let state = crate::sequence::name(a.phase, false);
                if let Some(why) = crate::sequence::may_get2(&a.plugin.vars[s.var], a.phase) {
                    let message = format!(
                        "{function}: value reference {vr} cannot be read in state {state}: {why}"
                    );
                    return a.fail(ERROR, &message);
                }
            }
            let (value, half) = match read::<T>(a, *vr) {
                Ok(s) => (T::buffer(a)[s.element], s.half),
                Err(code) => return code,
            };
            match narrow(a, *vr, value, half) {
                Ok(v) => *out = v,
                Err(code) => return code,
            }
        }
        OK
    })
}

/// fmi2Set*: each scalar written into its whole variable (structural
/// parameters are fixed at export).
unsafe fn set_scalars<T: Wide, U: Copy>(
    c: Component,
    function: &str,
    vrs: *const u32,
    n: usize,
    values: *const U,
    widen: impl Fn(T, U, Half) -> T,
) -> c_int {
    with(c, |a| {
        if let Err(code) = a.require(function) {
            return code;
        }
        let (Some(vrs), Some(values)) = (slice(vrs, n), slice(values, n)) else {
            return a.fail(
                ERROR,
                &format!("{function}: NULL array with a non-zero count"),
            );
        };
        for (vr, v) in vrs.iter().zip(values) {
            let Scalar {
                var: i,
                element: e,
                half,
            } = match read::<T>(a, *vr) {
                Ok(x) => x,
                Err(code) => return code,
            };
            let state = crate::sequence::name(a.phase, false);
            if let Some(why) = crate::sequence::may_set(&a.plugin.vars[i], a.phase, false) {
                let message = format!(
                    "{function}: value reference {vr} cannot be set in state {state}: {why}"
                );
                return a.fail(ERROR, &message);
            }
            let mut buf = std::mem::take(T::buffer(a));
            buf[e] = widen(buf[e], *v, half);
            let code = T::set(a, a.plugin.vars[i].value_ref, &buf);
            *T::buffer(a) = buf;
            if failed(code) {
                return code;
            }
        }
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: Component,
    vrs: *const u32,
    n: usize,
    out: *mut f64,
) -> c_int {
    get_scalars(c, "fmi2GetReal", vrs, n, out, |_, _, v: f64, _| Ok(v))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: Component,
    vrs: *const u32,
    n: usize,
    values: *const f64,
) -> c_int {
    set_scalars(c, "fmi2SetReal", vrs, n, values, |_, v: f64, _| v)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: Component,
    vrs: *const u32,
    n: usize,
    out: *mut i32,
) -> c_int {
    get_scalars(c, "fmi2GetInteger", vrs, n, out, |a, vr, v: i64, half| {
        half.of(v).ok_or_else(|| {
            a.fail(
                ERROR,
                &format!(
                    "fmi2GetInteger: value {v} of reference {vr} does not fit a 32-bit Integer"
                ),
            )
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: Component,
    vrs: *const u32,
    n: usize,
    values: *const i32,
) -> c_int {
    set_scalars(
        c,
        "fmi2SetInteger",
        vrs,
        n,
        values,
        |old: i64, v: i32, half| half.with(old, v),
    )
}

/// Boolean and String variables: physrc components have none.
macro_rules! no_variables {
    ($($fmi:ident($t:ty);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $fmi(c: Component, vrs: *const u32, n: usize, _values: $t) -> c_int {
            with(c, |a| {
                if let Err(code) = a.require(stringify!($fmi)) {
                    return code;
                }
                if n == 0 {
                    return OK;
                }
                let vr = if vrs.is_null() { 0 } else { *vrs };
                a.fail(ERROR, &format!("{}: no variable of this type has value reference {vr}", stringify!($fmi)))
            })
        }
    )*};
}

no_variables! {
    fmi2GetBoolean(*mut c_int);
    fmi2SetBoolean(*const c_int);
    fmi2GetString(*mut *const c_char);
    fmi2SetString(*const *const c_char);
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Component, state: *mut *mut c_void) -> c_int {
    fmi3::get_state(c, "fmi2GetFMUstate", state)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Component, state: *mut c_void) -> c_int {
    fmi3::set_state(c, "fmi2SetFMUstate", state)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Component, state: *mut *mut c_void) -> c_int {
    fmi3::free_state(c, "fmi2FreeFMUstate", state)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Component,
    state: *mut c_void,
    size: *mut usize,
) -> c_int {
    fmi3::state_size(c, "fmi2SerializedFMUstateSize", state, size)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Component,
    state: *mut c_void,
    out: *mut u8,
    size: usize,
) -> c_int {
    fmi3::serialize(c, "fmi2SerializeFMUstate", state, out, size)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Component,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> c_int {
    fmi3::deserialize(c, "fmi2DeSerializeFMUstate", bytes, size, state)
}

/// Functions physrc FMUs do not provide.
macro_rules! unsupported {
    ($($fmi:ident($($arg:ident: $t:ty),*);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $fmi(c: Component, $($arg: $t),*) -> c_int {
            $(let _ = $arg;)*
            with(c, |a| a.fail(ERROR, concat!(stringify!($fmi), " is not supported by a physrc FMU")))
        }
    )*};
}

unsupported! {
    fmi2GetDirectionalDerivative(u: *const u32, nu: usize, k: *const u32, nk: usize, dv: *const f64, out: *mut f64);
    fmi2SetRealInputDerivatives(vrs: *const u32, n: usize, order: *const c_int, v: *const f64);
    fmi2GetRealOutputDerivatives(vrs: *const u32, n: usize, order: *const c_int, v: *mut f64);
    fmi2CancelStep();
    fmi2GetStatus(kind: c_int, out: *mut c_int);
    fmi2GetIntegerStatus(kind: c_int, out: *mut c_int);
    fmi2GetStringStatus(kind: c_int, out: *mut *const c_char);
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: Component, kind: c_int, out: *mut f64) -> c_int {
    with(c, |a| {
        if let Err(code) = a.require("fmi2GetRealStatus") {
            return code;
        }
        match (kind, out.is_null()) {
            (2, false) => {
                *out = a.time; // fmi2LastSuccessfulTime
                OK
            }
            _ => DISCARD,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: Component, kind: c_int, out: *mut c_int) -> c_int {
    with(c, |a| {
        if let Err(code) = a.require("fmi2GetBooleanStatus") {
            return code;
        }
        match (kind, out.is_null()) {
            (3, false) => {
                *out = 0; // fmi2Terminated: never asks to stop
                OK
            }
            _ => DISCARD,
        }
    })
}
