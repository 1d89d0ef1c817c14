//! The conformance checker behind `physrc check PLUGIN`: the contract every
//! plugin, ours or a user's, is held to (the rules of `physrc.h`; see
//! docs/architecture.md).
//!
//! Each check runs in a child process of its own ([`runner`] re-invokes
//! this executable; [`child`] is that process's side), so a plugin that
//! crashes, aborts or hangs fails that one check and the others still run.
//! The checks themselves are grouped by topic: [`descriptor`] (static
//! table), [`lifecycle`] (call sequences, many instances), [`arguments`]
//! (bad arguments), [`structural`] (ABI 1.1 lengths), [`reproducible`] (bit-identical reruns, isolation,
//! threads, snapshots) and [`faults`] (non-finite outputs, FATAL, FPU state).

mod arguments;
mod calls;
mod child;
mod descriptor;
mod drive;
mod faults;
mod fpu;
mod lifecycle;
mod reproducible;
mod runner;
mod structural;

pub use child::run_child;
pub use runner::{check_plugin, Options, Outcome, Verdict};

use crate::plugin::Component;

/// `Ok(note)` passes (a non-empty note says what was or was not checked);
/// `Err(reason)` fails, naming the problem; [`not_applicable`] says the
/// check could not be run on this component at all.
pub type CheckResult = Result<String, String>;

/// How a note starts when the check could not test anything here: the
/// parent reports it as N/A (neither a pass nor a failure).
pub const NOT_APPLICABLE: &str = "not applicable: ";

/// The result of a check that physrc cannot run on this component, and why
/// (the component broke no rule).
pub fn not_applicable(reason: impl std::fmt::Display) -> CheckResult {
    Ok(format!("{NOT_APPLICABLE}{reason}"))
}

/// One check of one component.
pub struct Check {
    /// Stable name, used on the command line and in reports.
    pub name: &'static str,
    /// One line: what the check holds the plugin to.
    pub about: &'static str,
    run: fn(&Component) -> CheckResult,
}

/// The library-level check that runs first: the library resolves and loads
/// (entry symbol, ABI version, struct sizes, function tables).
pub const LOAD: &str = "load";
pub const LOAD_ABOUT: &str =
    "the library loads: entry symbol, ABI major version, struct sizes, complete function tables";

/// Every per-component check, in report order.
pub const CHECKS: &[Check] = &[
    Check {
        name: "descriptor",
        about: "id [a-z0-9-]+, unique names and value references, finite start values, role's variables",
        run: descriptor::descriptor,
    },
    Check {
        name: "start-values",
        about: "a fresh instance reads every start value; outputs keep them until exit_initialization",
        run: lifecycle::start_values,
    },
    Check {
        name: "lifecycle",
        about: "the legal sequence works: set parameters/inputs, initialize, step, terminate, reset",
        run: lifecycle::lifecycle,
    },
    Check {
        name: "instances",
        about: "200 instances at once freed in mixed order; free from every state; NULL log callback",
        run: lifecycle::instances,
    },
    Check {
        name: "call-sequence",
        about: "illegal call sequences return ERROR with a reason and change nothing",
        run: lifecycle::call_sequence,
    },
    Check {
        name: "unknown-value-reference",
        about: "unknown value references return ERROR and set nothing",
        run: arguments::unknown_value_reference,
    },
    Check {
        name: "wrong-length",
        about: "nvalues that does not match the variables' lengths returns ERROR",
        run: arguments::wrong_length,
    },
    Check {
        name: "structural",
        about: "ABI 1.1: lengths follow their structural parameter; out-of-range values and counts for another length return ERROR",
        run: structural::structural,
    },
    Check {
        name: "wrong-type",
        about: "get/set through the other type's functions returns ERROR",
        run: arguments::wrong_type,
    },
    Check {
        name: "null-arguments",
        about: "NULL value or reference arrays with non-zero counts return ERROR",
        run: arguments::null_arguments,
    },
    Check {
        name: "non-finite-input",
        about: "NaN, +Inf and -Inf inputs return ERROR and are not set",
        run: arguments::non_finite_input,
    },
    Check {
        name: "step-size",
        about: "do_step with h = 0, -0, negative, NaN or +Inf returns ERROR",
        run: arguments::step_size,
    },
    Check {
        name: "reset",
        about: "reset from every state restores start values; the re-run is bit-identical",
        run: reproducible::reset,
    },
    Check {
        name: "isolation",
        about: "two interleaved instances match isolated runs (no hidden global state)",
        run: reproducible::isolation,
    },
    Check {
        name: "threads",
        about: "two instances on two threads at once match sequential runs",
        run: reproducible::threads,
    },
    Check {
        name: "state",
        about: "snapshot/restore continues identically, also in a fresh instance",
        run: reproducible::state,
    },
    Check {
        name: "finite-outputs",
        about: "outputs stay finite on a plausible deterministic drive (no NaN, Inf or DISCARD)",
        run: faults::finite_outputs,
    },
    Check {
        name: "fatal-is-final",
        about: "a FATAL status carries a reason and every later call returns FATAL or ERROR",
        run: faults::fatal_is_final,
    },
    Check {
        name: "fp-control",
        about: "no call changes the floating-point control state (rounding, masks, flush-to-zero)",
        run: faults::fp_control,
    },
];

pub fn find(name: &str) -> Option<&'static Check> {
    CHECKS.iter().find(|c| c.name == name)
}
