//! The FMU's shared library: open it and resolve the co-simulation functions
//! the import shim calls. The C signatures are declared here from the FMI 3.0
//! and 2.0 standards (only the functions physrc uses); a required function
//! the library lacks is an error naming it.

use super::model::Kind;
use std::ffi::{c_char, c_int, c_void};
use std::path::Path;

/// An FMI status code as the FMU returns it; [`status`] reads it.
pub type Status = c_int;

/// What an FMI status code means, in physrc's terms: FMI 3.0's and 2.0's
/// codes 0–4 are OK, Warning, Discard, Error and Fatal, like physrc's;
/// FMI 2.0's fmi2Pending (5) comes only from asynchronous steps, which
/// physrc never asks for, so it is an error. Any other code is None: an
/// FMU that returns one can be trusted with nothing.
pub fn status(code: Status) -> Option<physrc_abi::Status> {
    use physrc_abi::Status as S;
    match code {
        0..=4 => Some(S::from_code(code)),
        5 => Some(S::Error),
        _ => None,
    }
}

/// Whether a call returned OK or Warning.
pub fn succeeded(code: Status) -> bool {
    status(code).is_some_and(|s| !s.failed())
}

/// The standard's name of a status (FMI spells them `fmi3OK`, `fmi3Warning`, …).
pub fn status_name(status: physrc_abi::Status) -> &'static str {
    use physrc_abi::Status as S;
    match status {
        S::Ok => "OK",
        S::Warning => "Warning",
        S::Discard => "Discard",
        S::Error => "Error",
        S::Fatal => "Fatal",
    }
}
pub type Instance = *mut c_void;
pub type FmuState = *mut c_void;

/// FMI 3.0 `fmi3LogMessageCallback`.
pub type Log3 = unsafe extern "C" fn(*mut c_void, Status, *const c_char, *const c_char);
/// FMI 2.0 `fmi2CallbackLogger`. The real callback is variadic; physrc's
/// logger reads only the fixed arguments, which the C calling convention
/// passes the same way (the message's `%` directives stay unexpanded).
pub type Log2 =
    unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char);

/// FMI 2.0 `fmi2CallbackFunctions`.
#[repr(C)]
pub struct Callbacks2 {
    pub logger: Option<Log2>,
    pub allocate: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    pub environment: *mut c_void,
}

type Get<T> = unsafe extern "C" fn(Instance, *const u32, usize, *mut T, usize) -> Status;
type Set<T> = unsafe extern "C" fn(Instance, *const u32, usize, *const T, usize) -> Status;
type Get2<T> = unsafe extern "C" fn(Instance, *const u32, usize, *mut T) -> Status;
type Set2<T> = unsafe extern "C" fn(Instance, *const u32, usize, *const T) -> Status;
type Plain = unsafe extern "C" fn(Instance) -> Status;
/// FMI 3.0 get/set of an integer or Boolean type; the element type of the
/// value array follows the function (see [`Ints3`]).
pub type GetRaw = unsafe extern "C" fn(Instance, *const u32, usize, *mut c_void, usize) -> Status;
pub type SetRaw = unsafe extern "C" fn(Instance, *const u32, usize, *const c_void, usize) -> Status;
/// FMI 2.0 `fmi2GetBoolean`/`fmi2SetBoolean` (`fmi2Boolean` is a C int).
pub type GetBool2 = Get2<c_int>;
pub type SetBool2 = Set2<c_int>;

/// The FMI 3.0 get/set functions of the integer and Boolean kinds an FMU
/// uses (enumerations go through Int64), resolved only for those kinds.
#[derive(Default)]
pub struct Ints3 {
    fns: Vec<(Kind, GetRaw, SetRaw)>,
}

impl Ints3 {
    pub fn of(&self, kind: Kind) -> Option<(GetRaw, SetRaw)> {
        let kind = if kind == Kind::Enumeration {
            Kind::Int64
        } else {
            kind
        };
        self.fns
            .iter()
            .find(|(k, _, _)| *k == kind)
            .map(|(_, g, s)| (*g, *s))
    }
}

/// The FMI 3.0 functions physrc calls.
pub struct Api3 {
    pub instantiate: unsafe extern "C" fn(
        *const c_char,
        *const c_char,
        *const c_char,
        bool,
        bool,
        bool,
        bool,
        *const u32,
        usize,
        *mut c_void,
        Option<Log3>,
        *const c_void,
    ) -> Instance,
    pub free_instance: unsafe extern "C" fn(Instance),
    pub enter_initialization: unsafe extern "C" fn(Instance, bool, f64, f64, bool, f64) -> Status,
    pub exit_initialization: Plain,
    pub do_step: unsafe extern "C" fn(
        Instance,
        f64,
        f64,
        bool,
        *mut bool,
        *mut bool,
        *mut bool,
        *mut f64,
    ) -> Status,
    pub terminate: Plain,
    pub reset: Plain,
    pub get_f64: Get<f64>,
    pub set_f64: Set<f64>,
    pub ints: Ints3,
    pub state: Option<State3>,
}

/// FMI 3.0 state functions, present when the FMU can get, set and serialize its state.
pub struct State3 {
    pub get: unsafe extern "C" fn(Instance, *mut FmuState) -> Status,
    pub set: unsafe extern "C" fn(Instance, FmuState) -> Status,
    pub free: unsafe extern "C" fn(Instance, *mut FmuState) -> Status,
    pub size: unsafe extern "C" fn(Instance, FmuState, *mut usize) -> Status,
    pub serialize: unsafe extern "C" fn(Instance, FmuState, *mut u8, usize) -> Status,
    pub deserialize: unsafe extern "C" fn(Instance, *const u8, usize, *mut FmuState) -> Status,
}

/// The FMI 2.0 functions physrc calls.
pub struct Api2 {
    pub instantiate: unsafe extern "C" fn(
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const Callbacks2,
        c_int,
        c_int,
    ) -> Instance,
    pub free_instance: unsafe extern "C" fn(Instance),
    pub setup_experiment: unsafe extern "C" fn(Instance, c_int, f64, f64, c_int, f64) -> Status,
    pub enter_initialization: Plain,
    pub exit_initialization: Plain,
    pub do_step: unsafe extern "C" fn(Instance, f64, f64, c_int) -> Status,
    pub terminate: Plain,
    pub reset: Plain,
    pub get_real: Get2<f64>,
    pub set_real: Set2<f64>,
    pub get_integer: Get2<i32>,
    pub set_integer: Set2<i32>,
    /// Present when the FMU has Boolean variables.
    pub boolean: Option<(GetBool2, SetBool2)>,
    /// `fmi2GetBooleanStatus` and `fmi2GetRealStatus`: how a Discard is
    /// told apart from a terminate request (optional in the library).
    pub boolean_status: Option<unsafe extern "C" fn(Instance, c_int, *mut c_int) -> Status>,
    pub real_status: Option<unsafe extern "C" fn(Instance, c_int, *mut f64) -> Status>,
    pub state: Option<State2>,
}

/// FMI 2.0 state functions (same shapes as FMI 3.0's).
pub type State2 = State3;

/// Which standard's functions the library provides.
pub enum Api {
    V3(Api3),
    V2(Api2),
}

/// The opened library and its functions; the library stays loaded while this lives.
pub struct Binary {
    pub api: Api,
    _lib: libloading::Library,
}

/// Resolve one symbol as a function pointer of type `T`.
fn symbol<T: Copy>(lib: &libloading::Library, name: &str) -> Result<T, String> {
    // SAFETY: the caller names the type the standard gives the function.
    unsafe { lib.get::<T>(name.as_bytes()) }
        .map(|s| *s)
        .map_err(|_| format!("the binary has no function {name}"))
}

impl Binary {
    /// Open `path` and resolve the functions of FMI 3.0 (`v3`) or 2.0;
    /// `state` asks for the state functions as well, `kinds` (the kinds of
    /// the FMU's variables) for their get and set functions.
    pub fn open(path: &Path, v3: bool, state: bool, kinds: &[Kind]) -> Result<Binary, String> {
        #[cfg(unix)]
        let lib: libloading::Library = {
            use libloading::os::unix::{Library as UnixLibrary, RTLD_LOCAL, RTLD_NOW};
            // SAFETY: loading runs the FMU's initializers; an FMU is trusted code.
            unsafe { UnixLibrary::open(Some(path), RTLD_NOW | RTLD_LOCAL) }
                .map_err(|e| {
                    let e = physrc_abi_host::explain_load_error(path, e.to_string());
                    format!("cannot load the binary: {e}")
                })?
                .into()
        };
        #[cfg(not(unix))]
        let lib = unsafe { libloading::Library::new(path) }
            .map_err(|e| format!("cannot load the binary: {e}"))?;
        let s = |p: &str| -> Result<State3, String> {
            Ok(State3 {
                get: symbol(&lib, &format!("{p}GetFMU{}", state_word(p)))?,
                set: symbol(&lib, &format!("{p}SetFMU{}", state_word(p)))?,
                free: symbol(&lib, &format!("{p}FreeFMU{}", state_word(p)))?,
                size: symbol(&lib, &format!("{p}SerializedFMU{}Size", state_word(p)))?,
                serialize: symbol(&lib, &format!("{p}SerializeFMU{}", state_word(p)))?,
                deserialize: symbol(
                    &lib,
                    &if p == "fmi3" {
                        "fmi3DeserializeFMUState".to_string()
                    } else {
                        "fmi2DeSerializeFMUstate".to_string()
                    },
                )?,
            })
        };
        let api = if v3 {
            Api::V3(Api3 {
                instantiate: symbol(&lib, "fmi3InstantiateCoSimulation")?,
                free_instance: symbol(&lib, "fmi3FreeInstance")?,
                enter_initialization: symbol(&lib, "fmi3EnterInitializationMode")?,
                exit_initialization: symbol(&lib, "fmi3ExitInitializationMode")?,
                do_step: symbol(&lib, "fmi3DoStep")?,
                terminate: symbol(&lib, "fmi3Terminate")?,
                reset: symbol(&lib, "fmi3Reset")?,
                get_f64: symbol(&lib, "fmi3GetFloat64")?,
                set_f64: symbol(&lib, "fmi3SetFloat64")?,
                ints: {
                    let mut ints = Ints3::default();
                    for &kind in kinds {
                        let kind = if kind == Kind::Enumeration {
                            Kind::Int64
                        } else {
                            kind
                        };
                        if kind == Kind::Float64 || ints.of(kind).is_some() {
                            continue;
                        }
                        let name = kind.name();
                        ints.fns.push((
                            kind,
                            symbol(&lib, &format!("fmi3Get{name}"))?,
                            symbol(&lib, &format!("fmi3Set{name}"))?,
                        ));
                    }
                    ints
                },
                state: if state { Some(s("fmi3")?) } else { None },
            })
        } else {
            Api::V2(Api2 {
                instantiate: symbol(&lib, "fmi2Instantiate")?,
                free_instance: symbol(&lib, "fmi2FreeInstance")?,
                setup_experiment: symbol(&lib, "fmi2SetupExperiment")?,
                enter_initialization: symbol(&lib, "fmi2EnterInitializationMode")?,
                exit_initialization: symbol(&lib, "fmi2ExitInitializationMode")?,
                do_step: symbol(&lib, "fmi2DoStep")?,
                terminate: symbol(&lib, "fmi2Terminate")?,
                reset: symbol(&lib, "fmi2Reset")?,
                get_real: symbol(&lib, "fmi2GetReal")?,
                set_real: symbol(&lib, "fmi2SetReal")?,
                get_integer: symbol(&lib, "fmi2GetInteger")?,
                set_integer: symbol(&lib, "fmi2SetInteger")?,
                boolean: if kinds.contains(&Kind::Boolean) {
                    Some((
                        symbol(&lib, "fmi2GetBoolean")?,
                        symbol(&lib, "fmi2SetBoolean")?,
                    ))
                } else {
                    None
                },
                boolean_status: symbol(&lib, "fmi2GetBooleanStatus").ok(),
                real_status: symbol(&lib, "fmi2GetRealStatus").ok(),
                state: if state { Some(s("fmi2")?) } else { None },
            })
        };
        Ok(Binary { api, _lib: lib })
    }
}

/// FMI 3.0 writes `FMUState`, FMI 2.0 `FMUstate`.
fn state_word(prefix: &str) -> &'static str {
    if prefix == "fmi3" {
        "State"
    } else {
        "state"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use physrc_abi::Status as S;

    #[test]
    fn fmi_codes_read_as_physrc_statuses() {
        let read: Vec<_> = (-1..=6).map(status).collect();
        assert_eq!(
            read,
            [
                None,
                Some(S::Ok),
                Some(S::Warning),
                Some(S::Discard),
                Some(S::Error),
                Some(S::Fatal),
                Some(S::Error), // fmi2Pending
                None,
            ]
        );
        let ok: Vec<bool> = (-1..=6).map(succeeded).collect();
        assert_eq!(ok, [false, true, true, false, false, false, false, false]);
        assert_eq!(status_name(S::Warning), "Warning");
    }
}
