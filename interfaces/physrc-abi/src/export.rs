//! The FFI side of a Rust plugin: descriptor tables built from
//! [`ComponentInfo`], the lifecycle state machine, argument checks and panic
//! containment. Plugin crates reach this only through
//! [`export_components!`](crate::export_components).

use crate::component::{Component, ComponentInfo};
use crate::ffi::{self, physrc_instance_t};
use crate::types::{Causality, Status, VarType};
use crate::values::{Layout, Values};
use std::any::Any;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;
use std::sync::Arc;

/// The static tables of one exported component. Lives in a `OnceLock` in the
/// plugin crate (one per component type) for as long as the library is loaded.
pub struct Built {
    component: ffi::physrc_component_t,
    _descriptor: Box<ffi::physrc_descriptor_t>,
    _variables: Vec<ffi::physrc_variable_t>,
    _strings: Vec<CString>,
    _starts_f64: Vec<Vec<f64>>,
    _starts_i64: Vec<Vec<i64>>,
    layout: Arc<Layout>,
    id: CString,
}

// SAFETY: every pointer in `Built` points into heap data owned by `Built`
// itself, which is never mutated after construction.
unsafe impl Send for Built {}
unsafe impl Sync for Built {}

/// Implemented by the export macro for each listed component type, giving
/// the generic FFI functions access to that type's static tables.
pub trait Exported: Component {
    fn built() -> &'static Built;
}

impl Built {
    pub fn new<C: Exported>() -> Built {
        let info: ComponentInfo = C::info();
        let mut strings = Vec::new();
        let mut cstr = |s: &str| -> *const c_char {
            let c = CString::new(s.replace('\0', " ")).expect("NULs were replaced");
            let p = c.as_ptr();
            strings.push(c);
            p
        };
        let mut starts_f64 = Vec::new();
        let mut starts_i64 = Vec::new();
        let mut variables = Vec::with_capacity(info.variables.len());
        for v in &info.variables {
            let (start_f64, start_i64) = match v.var_type {
                VarType::F64 => {
                    starts_f64.push(v.start_f64.clone());
                    (starts_f64.last().unwrap().as_ptr(), ptr::null())
                }
                VarType::I64 => {
                    starts_i64.push(v.start_i64.clone());
                    (ptr::null(), starts_i64.last().unwrap().as_ptr())
                }
            };
            variables.push(ffi::physrc_variable_t {
                struct_size: size_of::<ffi::physrc_variable_t>() as u32,
                name: cstr(&v.name),
                value_ref: v.value_ref,
                type_: v.var_type.code(),
                causality: v.causality.code(),
                length: v.len() as u32,
                start_f64,
                start_i64,
                unit: cstr(&v.unit),
                description: cstr(&v.description),
            });
        }
        let mut capabilities = 0;
        if C::supports_state() {
            capabilities |= ffi::PHYSRC_CAP_STATE;
        }
        if info.deterministic {
            capabilities |= ffi::PHYSRC_CAP_DETERMINISTIC;
        }
        let descriptor = Box::new(ffi::physrc_descriptor_t {
            struct_size: size_of::<ffi::physrc_descriptor_t>() as u32,
            id: cstr(&info.id),
            name: cstr(&info.name),
            version: cstr(&info.version),
            description: cstr(&info.description),
            role: info.role.code(),
            capabilities,
            variable_count: variables.len() as u32,
            variables: variables.as_ptr(),
        });
        let state = C::supports_state();
        let component = ffi::physrc_component_t {
            struct_size: size_of::<ffi::physrc_component_t>() as u32,
            descriptor: &*descriptor,
            instantiate: Some(instantiate::<C>),
            free_instance: Some(free_instance::<C>),
            set_f64: Some(set_f64::<C>),
            get_f64: Some(get_f64::<C>),
            set_i64: Some(set_i64::<C>),
            get_i64: Some(get_i64::<C>),
            enter_initialization: Some(enter_initialization::<C>),
            exit_initialization: Some(exit_initialization::<C>),
            do_step: Some(do_step::<C>),
            terminate: Some(terminate::<C>),
            reset: Some(reset::<C>),
            state_size: if state { Some(state_size::<C>) } else { None },
            get_state: if state { Some(get_state::<C>) } else { None },
            set_state: if state { Some(set_state::<C>) } else { None },
            last_error: Some(last_error::<C>),
        };
        Built {
            component,
            _descriptor: descriptor,
            _variables: variables,
            _strings: strings,
            _starts_f64: starts_f64,
            _starts_i64: starts_i64,
            layout: Arc::new(Layout::new(&info.variables)),
            id: CString::new(info.id.replace('\0', " ")).expect("NULs were replaced"),
        }
    }

    pub fn component(&self) -> *const ffi::physrc_component_t {
        &self.component
    }
}

/// Factory lookup used by the macro: the component table of `C`, or NULL if
/// building its descriptor panicked.
pub fn component_ptr<C: Exported>() -> *const ffi::physrc_component_t {
    catch_unwind(|| C::built().component()).unwrap_or(ptr::null())
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Initialization,
    Step,
    Terminated,
    /// After a caught panic: only `free_instance` is meaningful.
    Poisoned,
}

struct Instance<C> {
    built: &'static Built,
    host: Option<ffi::physrc_host_t>,
    phase: Phase,
    start_time: f64,
    vars: Values,
    component: Option<C>,
    last_error: CString,
}

type Outcome = Result<Status, (Status, String)>;

/// A checked get/set target: buffer offset, length, causality, name.
type Resolved = Vec<(usize, usize, Causality, String)>;

fn fail<T>(status: Status, message: impl Into<String>) -> Result<T, (Status, String)> {
    Err((status, message.into()))
}

impl<C: Exported> Instance<C> {
    fn report(&mut self, status: Status, message: &str) {
        self.last_error = CString::new(message.replace('\0', " ")).expect("NULs were replaced");
        if let Some(host) = self.host {
            if let Some(log) = host.log {
                // SAFETY: the host promised `log` accepts its own host_data and
                // strings valid for the duration of the call.
                unsafe {
                    log(
                        host.host_data,
                        status.code(),
                        self.built.id.as_ptr(),
                        self.last_error.as_ptr(),
                    )
                };
            }
        }
    }

    fn require(&self, allowed: &[Phase], call: &str) -> Result<(), (Status, String)> {
        if allowed.contains(&self.phase) {
            Ok(())
        } else {
            fail(
                Status::Error,
                format!("{call} is not allowed in state {:?}", self.phase),
            )
        }
    }

    /// Check a get/set request and return, per value reference, its offset
    /// and length in the typed buffer.
    fn resolve(
        &self,
        vrs: &[u32],
        nvalues: usize,
        var_type: VarType,
        setting: bool,
    ) -> Result<Resolved, (Status, String)> {
        let layout = &self.built.layout;
        let mut resolved = Vec::with_capacity(vrs.len());
        let mut total = 0;
        for &vr in vrs {
            let Some(slot) = layout.slot(vr) else {
                return fail(Status::Error, format!("unknown value reference {vr}"));
            };
            if slot.var_type != var_type {
                return fail(
                    Status::Error,
                    format!(
                        "variable '{}' (value reference {vr}) is {}, not {var_type}",
                        slot.name, slot.var_type
                    ),
                );
            }
            if setting {
                let legal = match slot.causality {
                    Causality::Parameter => {
                        matches!(self.phase, Phase::Instantiated | Phase::Initialization)
                    }
                    Causality::Input => {
                        matches!(
                            self.phase,
                            Phase::Instantiated | Phase::Initialization | Phase::Step
                        )
                    }
                    Causality::Output | Causality::Local => {
                        return fail(
                            Status::Error,
                            format!(
                                "variable '{}' is {} and cannot be set",
                                slot.name, slot.causality
                            ),
                        )
                    }
                };
                if !legal {
                    return fail(
                        Status::Error,
                        format!(
                            "{} '{}' cannot be set in state {:?}",
                            slot.causality, slot.name, self.phase
                        ),
                    );
                }
            }
            total += slot.len;
            resolved.push((slot.offset, slot.len, slot.causality, slot.name.clone()));
        }
        if total != nvalues {
            return fail(
                Status::Error,
                format!(
                    "the {} value reference(s) need {total} values in all, got {nvalues}",
                    vrs.len()
                ),
            );
        }
        Ok(resolved)
    }
}

/// Run `body` on the instance behind `raw` with every safeguard: NULL check,
/// poisoned check, panic containment, error reporting.
unsafe fn guard<C: Exported>(
    raw: *mut physrc_instance_t,
    body: impl FnOnce(&mut Instance<C>) -> Outcome,
) -> i32 {
    if raw.is_null() {
        return Status::Error.code();
    }
    let inst = raw as *mut Instance<C>;
    // SAFETY: the host passes only pointers this component's instantiate
    // returned and serializes calls per instance.
    if (*inst).phase == Phase::Poisoned {
        (*inst).report(
            Status::Fatal,
            "the instance is unusable after an earlier fatal error",
        );
        return Status::Fatal.code();
    }
    match catch_unwind(AssertUnwindSafe(|| body(&mut *inst))) {
        Ok(Ok(status)) => status.code(),
        Ok(Err((status, message))) => {
            (*inst).report(status, &message);
            status.code()
        }
        Err(payload) => {
            (*inst).phase = Phase::Poisoned;
            (*inst).component = None;
            let message = format!("plugin panicked: {}", panic_message(&payload));
            (*inst).report(Status::Fatal, &message);
            Status::Fatal.code()
        }
    }
}

fn panic_message(payload: &Box<dyn Any + Send>) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}

unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], (Status, String)> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        fail(
            Status::Error,
            format!("{what} is NULL but its count is {n}"),
        )
    } else {
        Ok(std::slice::from_raw_parts(p, n))
    }
}

unsafe fn slice_mut<'a, T>(
    p: *mut T,
    n: usize,
    what: &str,
) -> Result<&'a mut [T], (Status, String)> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        fail(
            Status::Error,
            format!("{what} is NULL but its count is {n}"),
        )
    } else {
        Ok(std::slice::from_raw_parts_mut(p, n))
    }
}

unsafe extern "C" fn instantiate<C: Exported>(
    _component: *const ffi::physrc_component_t,
    host: *const ffi::physrc_host_t,
    _instance_name: *const c_char,
) -> *mut physrc_instance_t {
    let result = catch_unwind(|| {
        let built = C::built();
        // A host struct older than ours lacks fields we would read: ignore it
        // rather than read past its end.
        let host =
            if host.is_null() || ((*host).struct_size as usize) < size_of::<ffi::physrc_host_t>() {
                None
            } else {
                Some(*host)
            };
        let inst = Instance::<C> {
            built,
            host,
            phase: Phase::Instantiated,
            start_time: 0.0,
            vars: built.layout.start_values(),
            component: None,
            last_error: CString::default(),
        };
        Box::into_raw(Box::new(inst)) as *mut physrc_instance_t
    });
    result.unwrap_or(ptr::null_mut())
}

unsafe extern "C" fn free_instance<C: Exported>(raw: *mut physrc_instance_t) {
    if !raw.is_null() {
        // Dropping plugin state may panic; it must not unwind into C.
        let _ = catch_unwind(|| drop(Box::from_raw(raw as *mut Instance<C>)));
    }
}

unsafe extern "C" fn set_f64<C: Exported>(
    raw: *mut physrc_instance_t,
    vrs: *const u32,
    nvr: usize,
    values: *const f64,
    nvalues: usize,
) -> i32 {
    guard::<C>(raw, |inst| {
        let vrs = slice(vrs, nvr, "vrs")?;
        let values = slice(values, nvalues, "values")?;
        let resolved = inst.resolve(vrs, nvalues, VarType::F64, true)?;
        let mut at = 0;
        for (_, len, causality, name) in &resolved {
            if let Some(i) = values[at..at + len].iter().position(|v| !v.is_finite()) {
                let index = if *len > 1 {
                    format!("[{i}]")
                } else {
                    String::new()
                };
                return fail(
                    Status::Error,
                    format!(
                        "{causality} '{name}{index}' must be finite, got {}",
                        values[at + i]
                    ),
                );
            }
            at += len;
        }
        let (f64s, _) = inst.vars.raw_mut();
        let mut at = 0;
        for (offset, len, _, _) in resolved {
            f64s[offset..offset + len].copy_from_slice(&values[at..at + len]);
            at += len;
        }
        Ok(Status::Ok)
    })
}

unsafe extern "C" fn get_f64<C: Exported>(
    raw: *mut physrc_instance_t,
    vrs: *const u32,
    nvr: usize,
    values: *mut f64,
    nvalues: usize,
) -> i32 {
    guard::<C>(raw, |inst| {
        let vrs = slice(vrs, nvr, "vrs")?;
        let values = slice_mut(values, nvalues, "values")?;
        let resolved = inst.resolve(vrs, nvalues, VarType::F64, false)?;
        let (f64s, _) = inst.vars.raw_mut();
        let mut at = 0;
        for (offset, len, _, _) in resolved {
            values[at..at + len].copy_from_slice(&f64s[offset..offset + len]);
            at += len;
        }
        Ok(Status::Ok)
    })
}

unsafe extern "C" fn set_i64<C: Exported>(
    raw: *mut physrc_instance_t,
    vrs: *const u32,
    nvr: usize,
    values: *const i64,
    nvalues: usize,
) -> i32 {
    guard::<C>(raw, |inst| {
        let vrs = slice(vrs, nvr, "vrs")?;
        let values = slice(values, nvalues, "values")?;
        let resolved = inst.resolve(vrs, nvalues, VarType::I64, true)?;
        let (_, i64s) = inst.vars.raw_mut();
        let mut at = 0;
        for (offset, len, _, _) in resolved {
            i64s[offset..offset + len].copy_from_slice(&values[at..at + len]);
            at += len;
        }
        Ok(Status::Ok)
    })
}

unsafe extern "C" fn get_i64<C: Exported>(
    raw: *mut physrc_instance_t,
    vrs: *const u32,
    nvr: usize,
    values: *mut i64,
    nvalues: usize,
) -> i32 {
    guard::<C>(raw, |inst| {
        let vrs = slice(vrs, nvr, "vrs")?;
        let values = slice_mut(values, nvalues, "values")?;
        let resolved = inst.resolve(vrs, nvalues, VarType::I64, false)?;
        let (_, i64s) = inst.vars.raw_mut();
        let mut at = 0;
        for (offset, len, _, _) in resolved {
            values[at..at + len].copy_from_slice(&i64s[offset..offset + len]);
            at += len;
        }
        Ok(Status::Ok)
    })
}

unsafe extern "C" fn enter_initialization<C: Exported>(
    raw: *mut physrc_instance_t,
    start_time: f64,
) -> i32 {
    guard::<C>(raw, |inst| {
        inst.require(&[Phase::Instantiated], "enter_initialization")?;
        if !start_time.is_finite() {
            return fail(
                Status::Error,
                format!("start_time must be finite, got {start_time}"),
            );
        }
        inst.start_time = start_time;
        inst.phase = Phase::Initialization;
        Ok(Status::Ok)
    })
}

unsafe extern "C" fn exit_initialization<C: Exported>(raw: *mut physrc_instance_t) -> i32 {
    guard::<C>(raw, |inst| {
        inst.require(&[Phase::Initialization], "exit_initialization")?;
        let component =
            C::build(&inst.vars, inst.start_time).or_else(|m| fail(Status::Error, m))?;
        component.write_outputs(&mut inst.vars);
        inst.component = Some(component);
        inst.phase = Phase::Step;
        Ok(Status::Ok)
    })
}

/// Name the first non-finite output, if any.
fn non_finite_output(layout: &Layout, vars: &Values) -> Option<String> {
    for slot in layout.slots() {
        if slot.causality == Causality::Output && slot.var_type == VarType::F64 {
            let values = vars.f64s(slot.value_ref);
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                let index = if slot.len > 1 {
                    format!("[{i}]")
                } else {
                    String::new()
                };
                return Some(format!("output '{}{index}' is {}", slot.name, values[i]));
            }
        }
    }
    None
}

unsafe extern "C" fn do_step<C: Exported>(raw: *mut physrc_instance_t, t: f64, h: f64) -> i32 {
    guard::<C>(raw, |inst| {
        inst.require(&[Phase::Step], "do_step")?;
        if !(h.is_finite() && h > 0.0) {
            return fail(
                Status::Error,
                format!("step size h must be finite and > 0, got {h}"),
            );
        }
        if !t.is_finite() {
            return fail(Status::Error, format!("time t must be finite, got {t}"));
        }
        let component = inst.component.as_mut().expect("a component exists in STEP");
        component
            .step(&inst.vars, t, h)
            .or_else(|m| fail(Status::Discard, format!("step at t = {t} failed: {m}")))?;
        component.write_outputs(&mut inst.vars);
        if let Some(bad) = non_finite_output(&inst.built.layout, &inst.vars) {
            return fail(Status::Discard, format!("step at t = {t} diverged: {bad}"));
        }
        Ok(Status::Ok)
    })
}

unsafe extern "C" fn terminate<C: Exported>(raw: *mut physrc_instance_t) -> i32 {
    guard::<C>(raw, |inst| {
        inst.require(&[Phase::Initialization, Phase::Step], "terminate")?;
        inst.phase = Phase::Terminated;
        Ok(Status::Ok)
    })
}

unsafe extern "C" fn reset<C: Exported>(raw: *mut physrc_instance_t) -> i32 {
    guard::<C>(raw, |inst| {
        inst.vars = inst.built.layout.start_values();
        inst.component = None;
        inst.phase = Phase::Instantiated;
        Ok(Status::Ok)
    })
}

/// A snapshot is: component state length, component state, every f64
/// variable, every i64 variable — so restored inputs match too.
fn snapshot<C: Exported>(inst: &mut Instance<C>) -> Result<Vec<u8>, (Status, String)> {
    inst.require(&[Phase::Step], "get_state")?;
    let mut state = Vec::new();
    if !inst
        .component
        .as_ref()
        .expect("a component exists in STEP")
        .save_state(&mut state)
    {
        return fail(
            Status::Error,
            "this component does not support state snapshots",
        );
    }
    let (f64s, i64s) = inst.vars.raw_mut();
    let mut bytes = Vec::with_capacity(8 * (1 + state.len() + f64s.len() + i64s.len()));
    bytes.extend_from_slice(&(state.len() as u64).to_le_bytes());
    state
        .iter()
        .chain(f64s.iter())
        .for_each(|v| bytes.extend_from_slice(&v.to_le_bytes()));
    i64s.iter()
        .for_each(|v| bytes.extend_from_slice(&v.to_le_bytes()));
    Ok(bytes)
}

unsafe extern "C" fn state_size<C: Exported>(raw: *mut physrc_instance_t, size: *mut usize) -> i32 {
    guard::<C>(raw, |inst| {
        if size.is_null() {
            return fail(Status::Error, "size is NULL");
        }
        *size = snapshot(inst)?.len();
        Ok(Status::Ok)
    })
}

unsafe extern "C" fn get_state<C: Exported>(
    raw: *mut physrc_instance_t,
    buffer: *mut u8,
    size: usize,
) -> i32 {
    guard::<C>(raw, |inst| {
        let bytes = snapshot(inst)?;
        if size != bytes.len() {
            return fail(
                Status::Error,
                format!(
                    "state buffer has {size} bytes, the state needs {}",
                    bytes.len()
                ),
            );
        }
        slice_mut(buffer, size, "buffer")?.copy_from_slice(&bytes);
        Ok(Status::Ok)
    })
}

unsafe extern "C" fn set_state<C: Exported>(
    raw: *mut physrc_instance_t,
    buffer: *const u8,
    size: usize,
) -> i32 {
    guard::<C>(raw, |inst| {
        inst.require(&[Phase::Step], "set_state")?;
        let bytes = slice(buffer, size, "buffer")?;
        let words = |b: &[u8]| -> Vec<[u8; 8]> {
            b.chunks_exact(8).map(|c| c.try_into().unwrap()).collect()
        };
        let (n_f64, n_i64) = {
            let (f, i) = inst.vars.raw_mut();
            (f.len(), i.len())
        };
        if size < 8 || !size.is_multiple_of(8) {
            return fail(Status::Error, format!("state of {size} bytes is malformed"));
        }
        let w = words(bytes);
        let n_state = u64::from_le_bytes(w[0]) as usize;
        if w.len() != 1 + n_state + n_f64 + n_i64 {
            return fail(
                Status::Error,
                format!("state of {size} bytes does not fit this instance"),
            );
        }
        let state: Vec<f64> = w[1..1 + n_state]
            .iter()
            .map(|b| f64::from_le_bytes(*b))
            .collect();
        let mut vars = inst.vars.clone();
        {
            let (f, i) = vars.raw_mut();
            for (dst, b) in f.iter_mut().zip(&w[1 + n_state..1 + n_state + n_f64]) {
                *dst = f64::from_le_bytes(*b);
            }
            for (dst, b) in i.iter_mut().zip(&w[1 + n_state + n_f64..]) {
                *dst = i64::from_le_bytes(*b);
            }
        }
        let component = inst.component.as_mut().expect("a component exists in STEP");
        component
            .load_state(&state)
            .or_else(|m| fail(Status::Error, m))?;
        inst.vars = vars;
        component.write_outputs(&mut inst.vars);
        Ok(Status::Ok)
    })
}

unsafe extern "C" fn last_error<C: Exported>(raw: *mut physrc_instance_t) -> *const c_char {
    static EMPTY: &CStr = c"";
    if raw.is_null() {
        return EMPTY.as_ptr();
    }
    (*(raw as *mut Instance<C>)).last_error.as_ptr()
}

/// Export the listed [`Component`] types as this library's physrc entry.
///
/// ```ignore
/// physrc_abi::export_components!(DelayLine, RandomInput);
/// ```
#[macro_export]
macro_rules! export_components {
    ($($component:ty),+ $(,)?) => {
        $(
            impl $crate::export::Exported for $component {
                fn built() -> &'static $crate::export::Built {
                    static CELL: ::std::sync::OnceLock<$crate::export::Built> = ::std::sync::OnceLock::new();
                    CELL.get_or_init($crate::export::Built::new::<$component>)
                }
            }
        )+

        #[no_mangle]
        pub extern "C" fn physrc_get_entry() -> *const $crate::ffi::physrc_entry_t {
            extern "C" fn component_count() -> u32 {
                [$($crate::export::component_ptr::<$component> as fn() -> _),+].len() as u32
            }
            extern "C" fn component(index: u32) -> *const $crate::ffi::physrc_component_t {
                let table = [$($crate::export::component_ptr::<$component> as fn() -> _),+];
                match table.get(index as usize) {
                    Some(get) => get(),
                    None => ::std::ptr::null(),
                }
            }
            static ENTRY: $crate::ffi::physrc_entry_t = $crate::ffi::physrc_entry_t {
                struct_size: ::std::mem::size_of::<$crate::ffi::physrc_entry_t>() as u32,
                abi_version: $crate::ffi::physrc_version_t {
                    major: $crate::ffi::PHYSRC_ABI_MAJOR,
                    minor: $crate::ffi::PHYSRC_ABI_MINOR,
                    patch: $crate::ffi::PHYSRC_ABI_PATCH,
                },
                component_count: Some(component_count),
                component: Some(component),
            };
            &ENTRY
        }
    };
}
