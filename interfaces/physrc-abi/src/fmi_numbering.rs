//! How an exported FMU numbers a component's variables, for the two sides
//! that must agree on it: the host writing the model description
//! (`fmi::describe`) and the adapter mapping FMI calls back (`physrc-fmu`).
//! FMI 3.0 keeps physrc's value references and adds `time` after the
//! largest; FMI 2.0 numbers scalars from 0 in table order, each Int64
//! element but a structural parameter being two Integers
//! ([`crate::int64_pair`], docs/architecture.md "64-bit integers in FMI 2.0").

use crate::int64_pair;

/// The FMI 3.0 value reference of the independent variable `time`.
pub fn time_value_ref(value_refs: impl IntoIterator<Item = u32>) -> u32 {
    value_refs.into_iter().max().map_or(0, |m| m + 1)
}

/// Which part of a physrc element one FMI 2.0 scalar is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Half {
    Whole,
    Hi,
    Lo,
}

impl Half {
    /// The scalars of one element of a variable: an Int64 that is not a
    /// structural parameter is a `.hi`, `.lo` pair.
    pub fn of_element(int64: bool, structural: bool) -> &'static [Half] {
        if int64 && !structural {
            &[Half::Hi, Half::Lo]
        } else {
            &[Half::Whole]
        }
    }

    /// This half of `v` as an FMI 2.0 Integer; `None` if `Whole` does not fit.
    pub fn of(self, v: i64) -> Option<i32> {
        match self {
            Half::Whole => i32::try_from(v).ok(),
            Half::Hi => Some(int64_pair::hi(v)),
            Half::Lo => Some(int64_pair::lo(v)),
        }
    }

    /// `v` with this half replaced by `part`.
    pub fn with(self, v: i64, part: i32) -> i64 {
        match self {
            Half::Whole => i64::from(part),
            Half::Hi => int64_pair::join(part, int64_pair::lo(v)),
            Half::Lo => int64_pair::join(int64_pair::hi(v), part),
        }
    }
}

/// One FMI 2.0 scalar: element `element` of variable `var` (an index into
/// the table), or one half of it. A scalar's value reference is its index
/// in [`scalars`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Scalar {
    pub var: usize,
    pub element: usize,
    pub half: Half,
}

/// The FMI 2.0 scalars of a table given as (length, is Int64, is
/// structural) per variable, in value reference order.
pub fn scalars(vars: impl IntoIterator<Item = (usize, bool, bool)>) -> Vec<Scalar> {
    let mut out = Vec::new();
    for (var, (length, int64, structural)) in vars.into_iter().enumerate() {
        for element in 0..length {
            for &half in Half::of_element(int64, structural) {
                out.push(Scalar { var, element, half });
            }
        }
    }
    out
}
