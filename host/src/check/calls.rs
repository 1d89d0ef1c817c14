//! Calls whose outcome a check asserts: "this must be rejected with ERROR
//! and a reason", and typed reads/writes of whole variables.

use super::child::mark;
use crate::plugin::{CallError, CallResult, Instance, Start, VarDesc};
use physrc_abi::{Status, VarType};

/// How a call that must fail with ERROR (and a reason) did not. Typed,
/// because [`took_effect`] words its complaint by the kind.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    #[error("{what} returned OK, expected ERROR")]
    Accepted { what: String },
    #[error("{what} returned ERROR without a reason (last_error is empty and nothing was logged)")]
    NoReason { what: String },
    #[error("{what} returned {status}, expected ERROR: {message}")]
    Other {
        what: String,
        status: Status,
        message: String,
    },
}

/// A check's problems are lines of text; `?` turns a refusal into one.
impl From<Refusal> for String {
    fn from(r: Refusal) -> String {
        r.to_string()
    }
}

/// What to say when a call expected to be rejected changed a value anyway:
/// `verdict` is [`rejected`]'s result for that call.
pub fn took_effect(what: &str, verdict: &Result<(), Refusal>, difference: &str) -> String {
    if matches!(verdict, Err(Refusal::Accepted { .. })) {
        format!("{what} was accepted (OK) and took effect: {difference}")
    } else {
        format!("{what} was rejected but took effect: {difference}")
    }
}

/// Make a call that the header says must fail with ERROR (and a reason);
/// `Err` says how it did not.
pub fn rejected<T>(
    inst: &mut Instance,
    what: &str,
    call: impl FnOnce(&mut Instance) -> CallResult<T>,
) -> Result<(), Refusal> {
    mark(what);
    let what = what.to_string();
    match call(inst) {
        Ok(_) => Err(Refusal::Accepted { what }),
        Err(e) if e.status == Status::Error => {
            if e.message.trim().is_empty() {
                Err(Refusal::NoReason { what })
            } else {
                Ok(())
            }
        }
        Err(e) => Err(Refusal::Other {
            what,
            status: e.status,
            message: e.message,
        }),
    }
}

/// The result of a raw call's status `code`, with the plugin's reason.
pub fn from_code(inst: &mut Instance, function: &'static str, code: i32) -> CallResult {
    let status = Status::from_code(code);
    if matches!(status, Status::Ok | Status::Warning) && status.code() == code {
        return Ok(status);
    }
    let mut message = inst.last_error();
    if message.is_empty() {
        message = inst.take_log().pop().map(|m| m.1).unwrap_or_default();
    }
    if status.code() != code {
        message = CallError::unknown_status_reason(code, &message);
    }
    Err(CallError {
        component: inst.component().id().to_string(),
        function,
        status,
        message,
    })
}

/// Collects the violations of a check so it reports all of them, not just the first.
#[derive(Default)]
pub struct Problems {
    list: Vec<String>,
    /// How many assertions held.
    pub passed: usize,
}

impl Problems {
    pub fn note(&mut self, result: Result<(), impl std::fmt::Display>) {
        match result {
            Ok(()) => self.passed += 1,
            Err(e) => self.list.push(e.to_string()),
        }
    }

    pub fn push(&mut self, problem: String) {
        self.list.push(problem);
    }

    /// `Ok(note)` if nothing was wrong, else every problem.
    pub fn finish(self, note: impl FnOnce(usize) -> String) -> Result<String, String> {
        if self.list.is_empty() {
            Ok(note(self.passed))
        } else {
            Err(self.list.join("; "))
        }
    }
}

/// The current values of a whole variable.
pub fn read(inst: &mut Instance, var: &VarDesc) -> CallResult<Start> {
    match var.var_type {
        VarType::F64 => {
            let mut v = vec![0.0; var.length];
            inst.get_f64(&[var.value_ref], &mut v)?;
            Ok(Start::F64(v))
        }
        VarType::I64 => {
            let mut v = vec![0; var.length];
            inst.get_i64(&[var.value_ref], &mut v)?;
            Ok(Start::I64(v))
        }
    }
}

/// Write a whole variable.
pub fn write(inst: &mut Instance, var: &VarDesc, values: &Start) -> CallResult {
    match values {
        Start::F64(v) => inst.set_f64(&[var.value_ref], v),
        Start::I64(v) => inst.set_i64(&[var.value_ref], v),
    }
}

/// A value different from `values` but as harmless: for rejected writes,
/// so that a write which wrongly took effect shows up on reading back.
pub fn perturbed(values: &Start) -> Start {
    match values {
        Start::F64(v) => Start::F64(v.iter().map(|x| x + 0.5 * (x.abs() + 1.0)).collect()),
        Start::I64(v) => Start::I64(v.iter().map(|x| x.wrapping_add(1)).collect()),
    }
}

/// Where `now` differs from `expected` for `var`, as "'y[3]' reads 1, expected 0".
pub fn differs(var: &VarDesc, now: &Start, expected: &Start) -> Option<String> {
    let element = |i: usize| {
        if var.length > 1 {
            format!("{}[{i}]", var.name)
        } else {
            var.name.clone()
        }
    };
    match (now, expected) {
        (Start::F64(a), Start::F64(b)) => a
            .iter()
            .zip(b)
            .position(|(x, y)| x.to_bits() != y.to_bits() && x != y)
            .map(|i| format!("'{}' reads {}, expected {}", element(i), a[i], b[i])),
        (Start::I64(a), Start::I64(b)) => a
            .iter()
            .zip(b)
            .position(|(x, y)| x != y)
            .map(|i| format!("'{}' reads {}, expected {}", element(i), a[i], b[i])),
        _ => Some(format!("'{}' changed type", var.name)),
    }
}

/// Every variable reads its start value; `state` names the situation.
pub fn at_start(inst: &mut Instance, vars: &[&VarDesc], state: &str) -> Result<(), String> {
    for var in vars {
        mark(&format!("reading '{}' {state}", var.name));
        let now = read(inst, var)
            .map_err(|e| super::drive::failed(&format!("reading '{}' {state}", var.name), &e))?;
        if let Some(d) = differs(var, &now, &var.start) {
            return Err(format!("{state}, {d} (its start value)"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod message_tests {
    use super::*;

    #[test]
    fn a_write_that_returned_ok_is_not_called_rejected() {
        let what = "setting 'gain'".to_string();
        let accepted = Refusal::Accepted { what: what.clone() };
        assert_eq!(
            accepted.to_string(),
            "setting 'gain' returned OK, expected ERROR"
        );
        assert_eq!(
            took_effect(&what, &Err(accepted), "1 → 2"),
            "setting 'gain' was accepted (OK) and took effect: 1 → 2"
        );
        let fatal = Err(Refusal::Other {
            what: what.clone(),
            status: Status::Fatal,
            message: "boom".into(),
        });
        assert_eq!(
            took_effect(&what, &fatal, "1 → 2"),
            "setting 'gain' was rejected but took effect: 1 → 2"
        );
        assert_eq!(
            took_effect("setting 'gain'", &Ok(()), "1 → 2"),
            "setting 'gain' was rejected but took effect: 1 → 2"
        );
    }
}
