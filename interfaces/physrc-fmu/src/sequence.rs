//! The legal call sequences of FMI 3.0 and FMI 2.0 co-simulation without
//! event mode, as the adapter enforces them: one table per version giving,
//! for each exported function, the states in which the standard allows it,
//! and the per-variable rules (causality and state) for setting and getting
//! values. docs/architecture.md ("The FMU adapter's call sequences") lists
//! the same tables in prose.

use crate::adapter::Phase::{self, *};
use crate::plugin::Var;
use physrc_abi::Causality;

/// FMI 3.0 "FMU State Settable": every state but Configuration Mode.
const SETTABLE3: &[Phase] = &[Instantiated, Initialization, Step, Terminated];
const GET3: &[Phase] = &[Instantiated, Initialization, Step, Terminated];
/// Setting is legal in these states for some variables; [`may_set`] decides which.
const SET3: &[Phase] = &[Instantiated, Configuration, Initialization, Step];

/// FMI 3.0: function → states in which it may be called. Functions of
/// modes a physrc FMU does not have (event mode, model exchange, clocks)
/// are absent: they are refused in every state.
pub const FMI3: &[(&str, &[Phase])] = &[
    ("fmi3SetDebugLogging", SETTABLE3),
    ("fmi3Reset", SETTABLE3),
    ("fmi3GetFMUState", SETTABLE3),
    ("fmi3SetFMUState", SETTABLE3),
    ("fmi3FreeFMUState", SETTABLE3),
    ("fmi3SerializedFMUStateSize", SETTABLE3),
    ("fmi3SerializeFMUState", SETTABLE3),
    ("fmi3DeserializeFMUState", SETTABLE3),
    // Reconfiguration (from Step Mode) needs a tunable structural parameter;
    // physrc's are fixed, so only Instantiated may enter.
    ("fmi3EnterConfigurationMode", &[Instantiated]),
    ("fmi3ExitConfigurationMode", &[Configuration]),
    ("fmi3EnterInitializationMode", &[Instantiated]),
    ("fmi3ExitInitializationMode", &[Initialization]),
    // Terminate leaves the Initialized super state (Step Mode here), which
    // Initialization Mode is not part of.
    ("fmi3Terminate", &[Step]),
    ("fmi3DoStep", &[Step]),
    ("fmi3GetFloat64", GET3),
    ("fmi3GetInt64", GET3),
    ("fmi3GetUInt64", GET3),
    ("fmi3SetFloat64", SET3),
    ("fmi3SetInt64", SET3),
    ("fmi3SetUInt64", SET3),
];

/// FMI 2.0 states an instance can be in (stepInProgress and stepCanceled
/// never occur: doStep is synchronous).
const ALL2: &[Phase] = &[
    Instantiated,
    Initialization,
    Step,
    StepFailed,
    Terminated,
    Error,
];
const GET2: &[Phase] = &[Initialization, Step, StepFailed, Terminated, Error];
const SET2: &[Phase] = &[Instantiated, Initialization, Step];
const STATUS2: &[Phase] = &[Step, StepFailed, Terminated];

/// FMI 2.0: function → states in which it may be called (`Step` is
/// stepComplete, `StepFailed` follows a doStep that returned Discard).
pub const FMI2: &[(&str, &[Phase])] = &[
    ("fmi2SetDebugLogging", ALL2),
    ("fmi2SetupExperiment", &[Instantiated]),
    ("fmi2EnterInitializationMode", &[Instantiated]),
    ("fmi2ExitInitializationMode", &[Initialization]),
    ("fmi2Terminate", &[Step, StepFailed]),
    ("fmi2Reset", ALL2),
    ("fmi2GetReal", GET2),
    ("fmi2GetInteger", GET2),
    ("fmi2GetBoolean", GET2),
    ("fmi2GetString", GET2),
    ("fmi2SetReal", SET2),
    ("fmi2SetInteger", SET2),
    ("fmi2SetBoolean", SET2),
    ("fmi2SetString", SET2),
    ("fmi2GetFMUstate", ALL2),
    ("fmi2SetFMUstate", ALL2),
    ("fmi2FreeFMUstate", ALL2),
    ("fmi2SerializedFMUstateSize", ALL2),
    ("fmi2SerializeFMUstate", ALL2),
    ("fmi2DeSerializeFMUstate", ALL2),
    ("fmi2DoStep", &[Step]),
    ("fmi2GetStatus", STATUS2),
    ("fmi2GetRealStatus", STATUS2),
    ("fmi2GetIntegerStatus", STATUS2),
    ("fmi2GetBooleanStatus", STATUS2),
    ("fmi2GetStringStatus", STATUS2),
];

/// The states in which `function` is legal, from its version's table.
pub fn states(function: &str) -> &'static [Phase] {
    let table = if function.starts_with("fmi3") {
        FMI3
    } else {
        FMI2
    };
    table
        .iter()
        .find(|(name, _)| *name == function)
        .map_or(&[], |(_, states)| states)
}

/// The state's name as the standard of `v3` calls it.
pub fn name(phase: Phase, v3: bool) -> &'static str {
    match (phase, v3) {
        (Instantiated, true) => "Instantiated",
        (Instantiated, false) => "instantiated",
        (Configuration, _) => "ConfigurationMode",
        (Initialization, _) => "InitializationMode",
        (Step, true) => "StepMode",
        (Step, false) => "stepComplete",
        (StepFailed, _) => "stepFailed",
        (Terminated, true) => "Terminated",
        (Terminated, false) => "terminated",
        (Error, _) => "error",
        (Broken, _) => "fatal",
    }
}

/// Why the standard forbids setting `var` in `phase`, or None if it allows it.
pub fn may_set(var: &Var, phase: Phase, v3: bool) -> Option<&'static str> {
    let parameter = var.causality == Causality::Parameter;
    let input = var.causality == Causality::Input;
    if v3 {
        match phase {
            Configuration if var.structural => None,
            Configuration => Some("only structural parameters may be set in ConfigurationMode"),
            _ if var.structural => Some(
                "a structural parameter may be set only in ConfigurationMode (call fmi3EnterConfigurationMode first)",
            ),
            Instantiated | Initialization if parameter || input => None,
            Step if input => None,
            Step if parameter => {
                Some("a fixed parameter may be set only before fmi3ExitInitializationMode")
            }
            _ => Some("only parameters and inputs may be set"),
        }
    } else {
        match phase {
            _ if var.structural => {
                Some("a calculatedParameter (structural parameter) is fixed at export")
            }
            Instantiated if parameter => None,
            // Inputs carry no `initial` attribute in FMI 2.0, which excludes them here.
            Instantiated if input => {
                Some("an input may be set only from fmi2EnterInitializationMode on")
            }
            Initialization if parameter || input => None,
            Step if input => None,
            Step if parameter => {
                Some("a fixed parameter may be set only before fmi2ExitInitializationMode")
            }
            _ => Some("only parameters and inputs may be set"),
        }
    }
}

/// Why FMI 2.0 forbids getting `var` in `phase`, or None if it allows it:
/// in initialization mode only outputs and the initial unknowns (the
/// structural parameters) may be read.
pub fn may_get2(var: &Var, phase: Phase) -> Option<&'static str> {
    let listed = var.causality == Causality::Output || var.structural;
    (phase == Initialization && !listed)
        .then_some("in InitializationMode only outputs and InitialUnknowns may be read")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terminate_is_illegal_during_initialization_in_both_versions() {
        assert!(!states("fmi3Terminate").contains(&Initialization));
        assert!(!states("fmi2Terminate").contains(&Initialization));
        assert!(states("fmi2Terminate").contains(&StepFailed));
    }

    #[test]
    fn configuration_mode_allows_only_structural_sets_and_leaving_it() {
        let legal: Vec<&str> = FMI3
            .iter()
            .filter(|(_, s)| s.contains(&Configuration))
            .map(|(n, _)| *n)
            .collect();
        assert_eq!(
            legal,
            [
                "fmi3ExitConfigurationMode",
                "fmi3SetFloat64",
                "fmi3SetInt64",
                "fmi3SetUInt64"
            ]
        );
    }

    #[test]
    fn an_unknown_function_is_legal_nowhere() {
        assert!(states("fmi3EnterEventMode").is_empty());
        assert!(states("fmi2CancelStep").is_empty());
    }
}
