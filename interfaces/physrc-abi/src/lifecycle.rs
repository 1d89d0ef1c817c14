//! The lifecycle of an instance as `physrc.h` defines it, written once: the
//! export layer enforces it and the host's ABI fuzzer predicts with it.

use crate::types::Causality;

/// The states of a live instance (FREED and the post-FATAL state are the
/// caller's business: after them no call but `free_instance` is legal).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    Instantiated,
    Initialization,
    Step,
    Terminated,
}

/// The calls that depend on or change the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Call {
    EnterInitialization,
    ExitInitialization,
    DoStep,
    Terminate,
    Reset,
    /// `state_size`, `get_state` or `set_state`.
    Snapshot,
}

impl Call {
    pub fn name(self) -> &'static str {
        match self {
            Call::EnterInitialization => "enter_initialization",
            Call::ExitInitialization => "exit_initialization",
            Call::DoStep => "do_step",
            Call::Terminate => "terminate",
            Call::Reset => "reset",
            Call::Snapshot => "a state snapshot call",
        }
    }
}

impl Phase {
    /// The state after `call` succeeds here, or `None` if the call is
    /// illegal in this state (it then returns ERROR and changes nothing).
    pub fn after(self, call: Call) -> Option<Phase> {
        use Phase::*;
        match (call, self) {
            (Call::EnterInitialization, Instantiated) => Some(Initialization),
            (Call::ExitInitialization, Initialization) => Some(Step),
            (Call::DoStep | Call::Snapshot, Step) => Some(Step),
            (Call::Terminate, Initialization | Step) => Some(Terminated),
            (Call::Reset, _) => Some(Instantiated),
            _ => None,
        }
    }

    /// Whether a variable of `causality` may be set in this state;
    /// `structural` marks a structural parameter (ABI 1.1), settable only
    /// before initialization because it fixes array lengths.
    pub fn may_set(self, causality: Causality, structural: bool) -> bool {
        use Phase::*;
        match causality {
            Causality::Parameter if structural => self == Instantiated,
            Causality::Parameter => matches!(self, Instantiated | Initialization),
            Causality::Input => matches!(self, Instantiated | Initialization | Step),
            Causality::Output | Causality::Local => false,
        }
    }
}
