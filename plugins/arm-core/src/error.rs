//! The one error type of the crate: bad parameters, bad inputs, divergence.

use std::fmt;

/// Everything that can go wrong; never a panic.
#[derive(Clone, Debug, PartialEq)]
pub enum ArmError {
    /// A parameter is out of range: which field, and why.
    InvalidParam {
        /// Field of [`crate::ArmParams`].
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// An input to a call is malformed (wrong length, not finite, h <= 0, ...).
    InvalidInput(String),
    /// The integration left the physical range or produced non-finite numbers.
    Diverged {
        /// Simulated time at the start of the failing substep (s).
        time: f64,
        /// What was detected.
        reason: String,
    },
}

impl fmt::Display for ArmError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ArmError::InvalidParam { field, reason } => {
                write!(f, "invalid parameter `{field}`: {reason}")
            }
            ArmError::InvalidInput(msg) => write!(f, "invalid input: {msg}"),
            ArmError::Diverged { time, reason } => {
                write!(f, "arm simulation diverged at t = {time} s: {reason}")
            }
        }
    }
}

impl std::error::Error for ArmError {}
