//! Safe enums for the integer codes of the ABI, shared by host and plugins.

use crate::ffi;
use std::fmt;

/// Status codes with FMI 3.0 meanings (see the header).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
}

impl Status {
    pub fn code(self) -> i32 {
        match self {
            Status::Ok => ffi::PHYSRC_OK,
            Status::Warning => ffi::PHYSRC_WARNING,
            Status::Discard => ffi::PHYSRC_DISCARD,
            Status::Error => ffi::PHYSRC_ERROR,
            Status::Fatal => ffi::PHYSRC_FATAL,
        }
    }

    /// Whether the call failed: DISCARD, ERROR or FATAL (an unknown code
    /// decodes as FATAL, so it fails too).
    pub fn failed(self) -> bool {
        self > Status::Warning
    }

    /// Decode a status; an unknown code is treated as FATAL since nothing
    /// about the instance can be trusted after it.
    pub fn from_code(code: i32) -> Status {
        match code {
            ffi::PHYSRC_OK => Status::Ok,
            ffi::PHYSRC_WARNING => Status::Warning,
            ffi::PHYSRC_DISCARD => Status::Discard,
            ffi::PHYSRC_ERROR => Status::Error,
            _ => Status::Fatal,
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(match self {
            Status::Ok => "OK",
            Status::Warning => "WARNING",
            Status::Discard => "DISCARD",
            Status::Error => "ERROR",
            Status::Fatal => "FATAL",
        })
    }
}

macro_rules! code_enum {
    ($(#[$meta:meta])* $name:ident { $($variant:ident = $code:path => $text:literal),+ $(,)? }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $name { $($variant),+ }

        impl $name {
            pub fn code(self) -> i32 {
                match self { $($name::$variant => $code),+ }
            }
            pub fn from_code(code: i32) -> Option<$name> {
                match code { $(c if c == $code => Some($name::$variant),)+ _ => None }
            }
            /// The lowercase name used in CLI output, JSON and scenario files.
            pub fn as_str(self) -> &'static str {
                match self { $($name::$variant => $text),+ }
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.pad(self.as_str())
            }
        }
    };
}

code_enum!(
    /// What a component is for.
    Role {
        Model = ffi::PHYSRC_ROLE_MODEL => "model",
        Input = ffi::PHYSRC_ROLE_INPUT => "input",
        Task = ffi::PHYSRC_ROLE_TASK => "task",
    }
);

code_enum!(
    /// Value type of a variable.
    VarType {
        F64 = ffi::PHYSRC_TYPE_F64 => "f64",
        I64 = ffi::PHYSRC_TYPE_I64 => "i64",
    }
);

code_enum!(
    /// Who sets a variable and when.
    Causality {
        Parameter = ffi::PHYSRC_CAUSALITY_PARAMETER => "parameter",
        Input = ffi::PHYSRC_CAUSALITY_INPUT => "input",
        Output = ffi::PHYSRC_CAUSALITY_OUTPUT => "output",
        Local = ffi::PHYSRC_CAUSALITY_LOCAL => "local",
    }
);

#[cfg(feature = "serde")]
mod serde_impls {
    use super::{Causality, Role, Status, VarType};

    macro_rules! as_str_serialize {
        ($($t:ty),+) => {$(
            impl serde::Serialize for $t {
                fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                    s.serialize_str(&self.to_string())
                }
            }
        )+};
    }
    as_str_serialize!(Role, VarType, Causality, Status);
}
