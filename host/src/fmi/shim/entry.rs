//! The physrc C ABI entry points of the shim: argument checks, the
//! instance's error reporting, instantiation and freeing.

use super::super::binary::{Api, Callbacks2, Status};
use super::instance::{error, starts, Call, Outcome, Phase, ShimInstance};
#[cfg(unix)]
use super::sink::{allocate, release};
use super::sink::{log2, log3, Sink};
use super::ShimComponent;
use physrc_abi::ffi;
use physrc_abi::raw::{slice, slice_mut};
use std::cell::RefCell;
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Arc;

/// Run one instance call inside the panic guard: report a failure through
/// the host log and `last_error`, and return its status. A panic in the
/// shim (a host bug) must not unwind into the C caller, which would abort
/// physrc: it becomes FATAL, and so does every later call on the instance.
unsafe fn call(
    instance: *mut ffi::physrc_instance_t,
    f: impl FnOnce(&mut ShimInstance) -> Outcome,
) -> Status {
    let inst = instance as *mut ShimInstance;
    let Some(mut panicked) = inst.as_ref().map(|i| i.panicked) else {
        return ffi::PHYSRC_ERROR;
    };
    let outcome = guarded(&mut panicked, || f(&mut *inst));
    let inst = &mut *inst;
    inst.panicked = panicked;
    match outcome {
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

/// `body`'s outcome, or FATAL if it panics now or panicked before
/// (`panicked` is the instance's flag).
fn guarded(panicked: &mut bool, body: impl FnOnce() -> Outcome) -> Outcome {
    if *panicked {
        return Err((
            ffi::PHYSRC_FATAL,
            "the instance is unusable after an earlier fatal error".into(),
        ));
    }
    physrc_abi::contain(body).unwrap_or_else(|panic| {
        *panicked = true;
        Err((
            ffi::PHYSRC_FATAL,
            format!("the FMU import panicked: {panic}"),
        ))
    })
}

pub(super) unsafe extern "C" fn instantiate(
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
        fatal: false,
        panicked: false,
        sink,
        _callbacks: callbacks,
        last_error: CString::default(),
        values,
        first_h: None,
        scratch_vrs: Vec::new(),
        terminate_at: None,
    })) as *mut ffi::physrc_instance_t
}

pub(super) unsafe extern "C" fn free_instance(instance: *mut ffi::physrc_instance_t) {
    if instance.is_null() {
        return;
    }
    let inst = Box::from_raw(instance as *mut ShimInstance);
    match &inst.shared.binary.api {
        Api::V3(a) => (a.free_instance)(inst.fmu),
        Api::V2(a) => (a.free_instance)(inst.fmu),
    }
}

macro_rules! accessor {
    ($name:ident, $method:ident, $t:ty, $ptr:ty, $slice:ident) => {
        pub(super) unsafe extern "C" fn $name(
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

pub(super) unsafe extern "C" fn enter_initialization(
    instance: *mut ffi::physrc_instance_t,
    t: f64,
) -> Status {
    call(instance, |inst| inst.enter_initialization(t))
}

pub(super) unsafe extern "C" fn exit_initialization(
    instance: *mut ffi::physrc_instance_t,
) -> Status {
    call(instance, |inst| {
        inst.plain(Call::ExitInitialization, |api| match api {
            Api::V3(a) => ("fmi3ExitInitializationMode", a.exit_initialization),
            Api::V2(a) => ("fmi2ExitInitializationMode", a.exit_initialization),
        })
    })
}

pub(super) unsafe extern "C" fn do_step(
    instance: *mut ffi::physrc_instance_t,
    t: f64,
    h: f64,
) -> Status {
    call(instance, |inst| inst.do_step(t, h))
}

pub(super) unsafe extern "C" fn terminate(instance: *mut ffi::physrc_instance_t) -> Status {
    call(instance, |inst| {
        inst.next(Call::Terminate, "terminate")?;
        inst.terminate()
    })
}

pub(super) unsafe extern "C" fn terminate_requested(
    instance: *mut ffi::physrc_instance_t,
    requested: *mut i32,
    time: *mut f64,
) -> Status {
    call(instance, |inst| {
        if requested.is_null() || time.is_null() {
            return error("NULL requested or time pointer");
        }
        inst.usable("terminate_requested")?;
        if inst.phase != Phase::Step {
            return error(format!(
                "terminate_requested is illegal in state {:?}",
                inst.phase
            ));
        }
        *requested = i32::from(inst.terminate_at.is_some());
        *time = inst.terminate_at.unwrap_or(f64::NAN);
        Ok(())
    })
}

pub(super) unsafe extern "C" fn reset(instance: *mut ffi::physrc_instance_t) -> Status {
    call(instance, |inst| inst.reset())
}

pub(super) unsafe extern "C" fn state_size(
    instance: *mut ffi::physrc_instance_t,
    size: *mut usize,
) -> Status {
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

pub(super) unsafe extern "C" fn get_state(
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
            if !super::super::binary::succeeded(code) {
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

pub(super) unsafe extern "C" fn set_state(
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

pub(super) unsafe extern "C" fn last_error(instance: *mut ffi::physrc_instance_t) -> *const c_char {
    match (instance as *const ShimInstance).as_ref() {
        Some(inst) => inst.last_error.as_ptr(),
        None => c"NULL instance".as_ptr(),
    }
}

#[cfg(test)]
mod tests {
    use super::guarded;
    use physrc_abi::ffi;

    /// A panic inside a shim call is FATAL with its message, not an abort,
    /// and the instance stays FATAL without running anything more.
    #[test]
    fn a_panic_in_a_shim_call_is_a_fatal_status() {
        let mut panicked = false;
        let outcome = guarded(&mut panicked, || panic!("value table out of step"));
        let (status, message) = outcome.expect_err("a panic is an error");
        assert_eq!(status, ffi::PHYSRC_FATAL);
        assert!(message.contains("value table out of step"), "{message}");
        assert!(panicked);
        let mut ran = false;
        let again = guarded(&mut panicked, || {
            ran = true;
            Ok(())
        });
        assert_eq!(again.map_err(|e| e.0), Err(ffi::PHYSRC_FATAL));
        assert!(!ran, "a call after a panic ran its body");
        let mut fresh = false;
        assert_eq!(guarded(&mut fresh, || Ok(())), Ok(()));
    }
}
