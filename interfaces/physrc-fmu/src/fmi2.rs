//! The FMI 2.0 co-simulation functions. FMI 2.0 has no arrays: value
//! reference k is the k-th scalar of the physrc variable table, and a set
//! rewrites the whole physrc variable with one element changed.

use crate::adapter::{
    own_resources, slice, slice_mut, uri_path, with, Adapter, Logger, Phase, Sink, ERROR, OK,
};
use crate::fmi3;
use std::cell::Cell;
use std::ffi::{c_char, c_int, c_void, CStr, CString};

type Component = *mut c_void;
const DISCARD: c_int = 2;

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
    _n: usize,
    _categories: *const *const c_char,
) -> c_int {
    with(c, |a| {
        a.sink.logging_on.set(on != 0);
        OK
    })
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
        logging_on: Cell::new(logging_on != 0),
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
    _stop_defined: c_int,
    _stop: f64,
) -> c_int {
    with(c, |a| {
        match a.require(&[Phase::Instantiated], "fmi2SetupExperiment") {
            Ok(()) => {
                a.time = start;
                OK
            }
            Err(code) => code,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Component) -> c_int {
    with(c, |a| {
        match a.require(&[Phase::Instantiated], "fmi2EnterInitializationMode") {
            Ok(()) => a.enter_initialization(a.time),
            Err(code) => code,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Component) -> c_int {
    fmi3::fmi3ExitInitializationMode(c)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Component) -> c_int {
    fmi3::fmi3Terminate(c)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Component) -> c_int {
    fmi3::fmi3Reset(c)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(c: Component, t: f64, h: f64, _new_step: c_int) -> c_int {
    with(c, |a| match a.require(&[Phase::Step], "fmi2DoStep") {
        Ok(()) => a.do_step(t, h),
        Err(code) => code,
    })
}

const READABLE: &[Phase] = &[Phase::Initialization, Phase::Step, Phase::Terminated];
const WRITABLE: &[Phase] = &[Phase::Instantiated, Phase::Initialization, Phase::Step];

/// Read the whole physrc variable `i` into the adapter's buffer.
fn read_f64(a: &mut Adapter, i: usize) -> c_int {
    let var = &a.plugin.vars[i];
    let (vr, n) = (var.value_ref, var.length);
    let mut buf = std::mem::take(&mut a.buf_f);
    buf.resize(n, 0.0);
    let code = a.get_f64(&[vr], &mut buf);
    a.buf_f = buf;
    code
}

fn read_i64(a: &mut Adapter, i: usize) -> c_int {
    let var = &a.plugin.vars[i];
    let (vr, n) = (var.value_ref, var.length);
    let mut buf = std::mem::take(&mut a.buf_i);
    buf.resize(n, 0);
    let code = a.get_i64(&[vr], &mut buf);
    a.buf_i = buf;
    code
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: Component,
    vrs: *const u32,
    n: usize,
    out: *mut f64,
) -> c_int {
    with(c, |a| {
        if let Err(code) = a.require(READABLE, "fmi2GetReal") {
            return code;
        }
        let (Some(vrs), Some(out)) = (slice(vrs, n), slice_mut(out, n)) else {
            return a.fail(ERROR, "fmi2GetReal: NULL array with a non-zero count");
        };
        for (vr, out) in vrs.iter().zip(out) {
            let (i, e) = match a.scalar(*vr, true) {
                Ok(x) => x,
                Err(code) => return code,
            };
            let code = read_f64(a, i);
            if code > 1 {
                return code;
            }
            *out = a.buf_f[e];
        }
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: Component,
    vrs: *const u32,
    n: usize,
    values: *const f64,
) -> c_int {
    with(c, |a| {
        if let Err(code) = a.require(WRITABLE, "fmi2SetReal") {
            return code;
        }
        let (Some(vrs), Some(values)) = (slice(vrs, n), slice(values, n)) else {
            return a.fail(ERROR, "fmi2SetReal: NULL array with a non-zero count");
        };
        for (vr, v) in vrs.iter().zip(values) {
            let (i, e) = match a.scalar(*vr, true) {
                Ok(x) => x,
                Err(code) => return code,
            };
            let code = read_f64(a, i);
            if code > 1 {
                return code;
            }
            a.buf_f[e] = *v;
            let buf = std::mem::take(&mut a.buf_f);
            let code = a.set_f64(&[a.plugin.vars[i].value_ref], &buf);
            a.buf_f = buf;
            if code > 1 {
                return code;
            }
        }
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: Component,
    vrs: *const u32,
    n: usize,
    out: *mut i32,
) -> c_int {
    with(c, |a| {
        if let Err(code) = a.require(READABLE, "fmi2GetInteger") {
            return code;
        }
        let (Some(vrs), Some(out)) = (slice(vrs, n), slice_mut(out, n)) else {
            return a.fail(ERROR, "fmi2GetInteger: NULL array with a non-zero count");
        };
        for (vr, out) in vrs.iter().zip(out) {
            let (i, e) = match a.scalar(*vr, false) {
                Ok(x) => x,
                Err(code) => return code,
            };
            let code = read_i64(a, i);
            if code > 1 {
                return code;
            }
            let Ok(v) = i32::try_from(a.buf_i[e]) else {
                return a.fail(
                    ERROR,
                    &format!(
                        "value {} of reference {vr} does not fit a 32-bit Integer",
                        a.buf_i[e]
                    ),
                );
            };
            *out = v;
        }
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: Component,
    vrs: *const u32,
    n: usize,
    values: *const i32,
) -> c_int {
    with(c, |a| {
        if let Err(code) = a.require(WRITABLE, "fmi2SetInteger") {
            return code;
        }
        let (Some(vrs), Some(values)) = (slice(vrs, n), slice(values, n)) else {
            return a.fail(ERROR, "fmi2SetInteger: NULL array with a non-zero count");
        };
        for (vr, v) in vrs.iter().zip(values) {
            let (i, e) = match a.scalar(*vr, false) {
                Ok(x) => x,
                Err(code) => return code,
            };
            if a.plugin.vars[i].structural {
                return a.fail(ERROR, &format!("fmi2SetInteger: {vr} is a structural parameter, fixed when the FMU was exported"));
            }
            let code = read_i64(a, i);
            if code > 1 {
                return code;
            }
            a.buf_i[e] = i64::from(*v);
            let buf = std::mem::take(&mut a.buf_i);
            let code = a.set_i64(&[a.plugin.vars[i].value_ref], &buf);
            a.buf_i = buf;
            if code > 1 {
                return code;
            }
        }
        OK
    })
}

/// Boolean and String variables: physrc components have none.
macro_rules! no_variables {
    ($($fmi:ident($t:ty);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $fmi(c: Component, vrs: *const u32, n: usize, _values: $t) -> c_int {
            with(c, |a| {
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
    fmi3::fmi3GetFMUState(c, state)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Component, state: *mut c_void) -> c_int {
    fmi3::fmi3SetFMUState(c, state)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Component, state: *mut *mut c_void) -> c_int {
    fmi3::fmi3FreeFMUState(c, state)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Component,
    state: *mut c_void,
    size: *mut usize,
) -> c_int {
    fmi3::fmi3SerializedFMUStateSize(c, state, size)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Component,
    state: *mut c_void,
    out: *mut u8,
    size: usize,
) -> c_int {
    fmi3::fmi3SerializeFMUState(c, state, out, size)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Component,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> c_int {
    fmi3::fmi3DeserializeFMUState(c, bytes, size, state)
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
    with(c, |a| match (kind, out.is_null()) {
        (2, false) => {
            *out = a.time; // fmi2LastSuccessfulTime
            OK
        }
        _ => DISCARD,
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: Component, kind: c_int, out: *mut c_int) -> c_int {
    with(c, |_| match (kind, out.is_null()) {
        (3, false) => {
            *out = 0; // fmi2Terminated: never asks to stop
            OK
        }
        _ => DISCARD,
    })
}
