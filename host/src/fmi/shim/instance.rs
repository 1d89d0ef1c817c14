//! One imported FMU instance: the physrc state machine over the FMU's
//! lifecycle, step and state functions.

use super::super::binary::{self, Api, Callbacks2, FmuState, Instance as FmuInstance, Status};
use super::sink::Sink;
use super::Shared;
use crate::plugin::Start;
use physrc_abi::ffi;
pub(super) use physrc_abi::lifecycle::{Call, Phase};
use std::ffi::CString;
use std::sync::Arc;

/// One instance: the FMU instance, the physrc state and the values set
/// before initialization (FMI forbids reading them back then).
pub(super) struct ShimInstance {
    pub(super) shared: Arc<Shared>,
    pub(super) fmu: FmuInstance,
    pub(super) phase: Phase,
    /// The FMU returned a fatal (or unknown) status: only freeing is legal.
    pub(super) fatal: bool,
    /// Shim code panicked (a bug of the host): FATAL from then on.
    pub(super) panicked: bool,
    pub(super) sink: Box<Sink>,
    pub(super) _callbacks: Box<Callbacks2>,
    pub(super) last_error: CString,
    pub(super) values: Vec<Start>,
    pub(super) first_h: Option<f64>,
    pub(super) scratch_vrs: Vec<u32>,
    /// The time the FMU reached when its last step ended in a terminate
    /// request (see `terminate_requested` in docs/architecture.md).
    pub(super) terminate_at: Option<f64>,
}

pub(super) type Outcome<T = ()> = Result<T, (Status, String)>;

pub(super) fn error<T>(message: impl Into<String>) -> Outcome<T> {
    Err((ffi::PHYSRC_ERROR, message.into()))
}

pub(super) fn starts(shared: &Shared) -> Vec<Start> {
    shared.vars.iter().map(|v| v.desc.start.clone()).collect()
}

impl ShimInstance {
    /// Map an FMI status onto physrc's, taking the reason from the FMU's log.
    pub(super) fn fmi(&mut self, function: &str, code: Status) -> Outcome {
        let known = binary::status(code);
        // An unknown code is the worst case: nothing the FMU says is trusted.
        let status = known.unwrap_or(physrc_abi::Status::Fatal);
        if !status.failed() {
            return Ok(());
        }
        if status == physrc_abi::Status::Fatal {
            self.fatal = true;
        }
        let logged = std::mem::take(&mut *self.sink.fmu_error.borrow_mut());
        let name = known.map_or("an unknown status", binary::status_name);
        let mut message = format!("{}: {function} returned {name}", self.shared.file);
        if !logged.is_empty() {
            message = format!("{message}: {logged}");
        }
        Err((status.code(), message))
    }

    /// Refuse any call but freeing after a fatal FMU status.
    pub(super) fn usable(&self, what: &str) -> Outcome {
        if self.fatal {
            return Err((
                ffi::PHYSRC_ERROR,
                format!("{what}: the instance failed fatally; only free_instance is legal"),
            ));
        }
        Ok(())
    }

    /// The state `call` leads to, or the refusal of a call the lifecycle
    /// table (`physrc_abi::lifecycle`) does not allow here.
    pub(super) fn next(&self, call: Call, what: &str) -> Outcome<Phase> {
        self.usable(what)?;
        match self.phase.after(call) {
            Some(next) => Ok(next),
            None => error(format!("{what} is illegal in state {:?}", self.phase)),
        }
    }

    pub(super) fn enter_initialization(&mut self, start_time: f64) -> Outcome {
        let next = self.next(Call::EnterInitialization, "enter_initialization")?;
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
        self.phase = next;
        Ok(())
    }

    pub(super) fn plain(
        &mut self,
        call: Call,
        which: fn(&Api) -> (&'static str, unsafe extern "C" fn(FmuInstance) -> Status),
    ) -> Outcome {
        let (name, f) = which(&self.shared.binary.api);
        let next = self.next(call, name)?;
        let code = unsafe { f(self.fmu) };
        self.fmi(name, code)?;
        self.phase = next;
        Ok(())
    }

    pub(super) fn do_step(&mut self, t: f64, h: f64) -> Outcome {
        // A request belongs to the step that made it, not to a later one.
        self.terminate_at = None;
        self.next(Call::DoStep, "do_step")?;
        if !(h.is_finite() && h > 0.0 && t.is_finite()) {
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
                    return self.terminate_request(reached);
                }
            }
            Api::V2(a) => {
                let code = unsafe { (a.do_step)(fmu, t, h, 1) };
                // fmi2Discard is a failed step unless the FMU's status says
                // it wants the simulation to end.
                if binary::status(code) == Some(physrc_abi::Status::Discard) {
                    if let Some(reached) = self.terminated2(a, t + h) {
                        return self.terminate_request(reached);
                    }
                }
                self.fmi("fmi2DoStep", code)?;
            }
        }
        Ok(())
    }

    /// An FMI 2.0 FMU's answer to "terminated?" after a Discard, with the
    /// last successful time (`end` if it does not say).
    fn terminated2(&self, a: &super::super::binary::Api2, end: f64) -> Option<f64> {
        const LAST_SUCCESSFUL_TIME: i32 = 2;
        const TERMINATED: i32 = 3;
        let mut terminated = 0;
        // SAFETY: a live instance and one out-value, as the standard declares.
        let code = unsafe { (a.boolean_status?)(self.fmu, TERMINATED, &mut terminated) };
        if !binary::succeeded(code) || terminated == 0 {
            return None;
        }
        let mut reached = f64::NAN;
        let known = a.real_status.is_some_and(|f| {
            // SAFETY: as above.
            let code = unsafe { f(self.fmu, LAST_SUCCESSFUL_TIME, &mut reached) };
            binary::succeeded(code)
        });
        Some(if known && reached.is_finite() {
            reached
        } else {
            end
        })
    }

    /// A step that ended because the FMU asks to end the simulation: DISCARD
    /// for hosts that know only failed steps, and the time kept for
    /// `terminate_requested`.
    fn terminate_request(&mut self, reached: f64) -> Outcome {
        // Whatever the FMU logged on the way is not an error.
        self.sink.fmu_error.borrow_mut().clear();
        self.terminate_at = Some(reached);
        Err((
            ffi::PHYSRC_DISCARD,
            format!(
                "{}: the FMU asked to terminate the simulation at t={reached}",
                self.shared.file
            ),
        ))
    }

    /// physrc allows terminate from INITIALIZATION; FMI does not (3.0:
    /// only from step mode; 2.0: only once initialized), so the FMU leaves
    /// initialization first.
    pub(super) fn terminate(&mut self) -> Outcome {
        if self.phase == Phase::Initialization {
            self.plain(Call::ExitInitialization, |api| match api {
                Api::V3(a) => ("fmi3ExitInitializationMode", a.exit_initialization),
                Api::V2(a) => ("fmi2ExitInitializationMode", a.exit_initialization),
            })?;
        }
        self.terminate_at = None;
        self.plain(Call::Terminate, |api| match api {
            Api::V3(a) => ("fmi3Terminate", a.terminate),
            Api::V2(a) => ("fmi2Terminate", a.terminate),
        })
    }

    pub(super) fn reset(&mut self) -> Outcome {
        self.plain(Call::Reset, |api| match api {
            Api::V3(a) => ("fmi3Reset", a.reset),
            Api::V2(a) => ("fmi2Reset", a.reset),
        })?;
        self.values = starts(&self.shared);
        self.first_h = None;
        self.terminate_at = None;
        Ok(())
    }

    /// Take the FMU's state, hand it to `use_state`, and free it.
    pub(super) fn with_state<T>(
        &mut self,
        use_state: impl FnOnce(&super::super::binary::State3, FmuInstance, FmuState) -> (Status, T),
    ) -> Outcome<T> {
        self.next(Call::Snapshot, "get_state")?;
        let shared = Arc::clone(&self.shared);
        let s = state_functions(&shared)?;
        let mut state: FmuState = std::ptr::null_mut();
        let code = unsafe { (s.get)(self.fmu, &mut state) };
        self.fmi("GetFMUState", code)?;
        let (code, value) = use_state(s, self.fmu, state);
        unsafe { (s.free)(self.fmu, &mut state) };
        self.fmi("SerializeFMUState", code)?;
        Ok(value)
    }

    pub(super) fn set_state(&mut self, bytes: &[u8]) -> Outcome {
        self.next(Call::Snapshot, "set_state")?;
        let shared = Arc::clone(&self.shared);
        let s = state_functions(&shared)?;
        let mut state: FmuState = std::ptr::null_mut();
        let code = unsafe { (s.deserialize)(self.fmu, bytes.as_ptr(), bytes.len(), &mut state) };
        self.fmi("DeserializeFMUState", code)?;
        let code = unsafe { (s.set)(self.fmu, state) };
        unsafe { (s.free)(self.fmu, &mut state) };
        self.fmi("SetFMUState", code)
    }
}

/// The FMU's state functions, or the error that it has none.
fn state_functions(shared: &Shared) -> Outcome<&super::super::binary::State3> {
    let state = match &shared.binary.api {
        Api::V3(a) => a.state.as_ref(),
        Api::V2(a) => a.state.as_ref(),
    };
    state.ok_or_else(|| {
        (
            ffi::PHYSRC_ERROR,
            "the FMU cannot get, set and serialize its state".to_string(),
        )
    })
}
