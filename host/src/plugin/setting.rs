//! Named values as typed settings of a component's variables: the one
//! reading of a value against the variable table, shared by the scenario's
//! parameter tables (`experiment::plan`, TOML values) and the command
//! line's `NAME=VALUE` / `NAME[i]=VALUE` (`simulate --set`, `fmu export
//! --set`). Which variables a source may set, what an f64 or i64 takes and
//! every reason for a refusal live here, so the two sources cannot accept
//! different values; each caller only says where the value came from (the
//! scenario key, the `--set` flag). Without an index a command-line value
//! sets every element of an array.

use super::{parse_address, ComponentDesc, VarDesc};
use physrc_abi::{Causality, VarType};
use std::fmt;
use std::ops::Range;

/// One value, typed by the variable it sets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scalar {
    F64(f64),
    I64(i64),
}

/// The variables a source may set. A scenario's parameter tables set
/// parameters only (its inputs are driven per step); the command line sets
/// parameters and inputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Settable {
    Parameters,
    ParametersAndInputs,
}

impl Settable {
    fn allows(self, causality: Causality) -> bool {
        match self {
            Settable::Parameters => causality == Causality::Parameter,
            Settable::ParametersAndInputs => {
                matches!(causality, Causality::Parameter | Causality::Input)
            }
        }
    }

    fn one(self) -> &'static str {
        match self {
            Settable::Parameters => "parameter",
            // Not found at all: "no variable" is the whole truth.
            Settable::ParametersAndInputs => "variable",
        }
    }

    fn all(self) -> &'static str {
        match self {
            Settable::Parameters => "parameters",
            Settable::ParametersAndInputs => "parameters and inputs",
        }
    }
}

/// A value as its source wrote it, before the variable's type reads it:
/// command-line text, or a TOML value already read as a number (or as
/// something else, kept in its TOML spelling for the message).
#[derive(Clone, Debug, PartialEq)]
pub enum Written {
    Text(String),
    Integer(i64),
    Float(f64),
    Other(String),
}

impl fmt::Display for Written {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Written::Text(t) => write!(f, "'{t}'"),
            Written::Integer(i) => write!(f, "{i}"),
            Written::Float(x) => write!(f, "{x:?}"),
            Written::Other(o) => write!(f, "{o}"),
        }
    }
}

/// The variable `name` of `desc`, if `may` includes it. The reasons name
/// the component and list what could have been meant.
pub fn variable<'d>(
    desc: &'d ComponentDesc,
    name: &str,
    may: Settable,
) -> Result<&'d VarDesc, String> {
    let var = desc.variable(name).ok_or_else(|| {
        let known: Vec<&str> = desc
            .variables
            .iter()
            .filter(|v| may.allows(v.causality))
            .map(|v| v.name.as_str())
            .collect();
        format!(
            "'{}' has no {} '{name}' (its {}: {})",
            desc.id,
            may.one(),
            may.all(),
            known.join(", ")
        )
    })?;
    if !may.allows(var.causality) {
        let article = if matches!(var.causality, Causality::Input | Causality::Output) {
            "an"
        } else {
            "a"
        };
        return Err(format!(
            "'{name}' is {article} {} of '{}' and cannot be set (only {})",
            var.causality,
            desc.id,
            may.all()
        ));
    }
    Ok(var)
}

/// `value` as the type of `var`: an f64 takes a finite number (integers
/// included), an i64 an integer (no fraction, no exponent). The reason
/// ends in `, got VALUE`.
pub fn typed(var: &VarDesc, value: &Written) -> Result<Scalar, String> {
    let refuse = |takes: &str| {
        format!(
            "'{}' takes {takes} ({}), got {value}",
            var.name, var.var_type
        )
    };
    match var.var_type {
        VarType::F64 => {
            let x = match value {
                Written::Float(x) => Some(*x),
                Written::Integer(i) => Some(*i as f64),
                // An integer first, as TOML reads it, so `-0` is 0 from
                // either source.
                Written::Text(t) => {
                    let t = t.trim();
                    t.parse::<i64>()
                        .map(|i| i as f64)
                        .or_else(|_| t.parse::<f64>())
                        .ok()
                }
                Written::Other(_) => None,
            };
            match x {
                Some(x) if x.is_finite() => Ok(Scalar::F64(x)),
                _ => Err(refuse("finite numbers")),
            }
        }
        VarType::I64 => match value {
            Written::Integer(i) => Ok(Scalar::I64(*i)),
            Written::Text(t) => t
                .trim()
                .parse::<i64>()
                .map(Scalar::I64)
                .map_err(|_| refuse("integers")),
            Written::Float(_) | Written::Other(_) => Err(refuse("integers")),
        },
    }
}

/// One checked command-line setting.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    pub value_ref: u32,
    /// The variable's name, without an index.
    pub name: String,
    /// The elements it sets: one, or all of them.
    pub elements: Range<usize>,
    pub value: Scalar,
}

impl Setting {
    /// Read `NAME=VALUE` or `NAME[i]=VALUE` against `desc`. The error says
    /// why (callers put the flag and `text` in front: `--set 'text': …`).
    pub fn parse(desc: &ComponentDesc, text: &str) -> Result<Setting, String> {
        let (address, value) = text
            .split_once('=')
            .ok_or_else(|| "expected NAME=VALUE".to_string())?;
        let (name, _) = parse_address(address)?;
        let var = variable(desc, name, Settable::ParametersAndInputs)?;
        let (_, element) = desc.address(address)?;
        let value = typed(var, &Written::Text(value.trim().to_string()))?;
        Ok(Setting {
            value_ref: var.value_ref,
            name: var.name.clone(),
            elements: element.map_or(0..var.length, |e| e..e + 1),
            value,
        })
    }

    /// Write the value into the elements it sets of `all` (the variable's
    /// current values). Types were checked against the same variable.
    pub fn fill_f64(&self, all: &mut [f64]) {
        if let Scalar::F64(x) = self.value {
            all[self.elements.clone()].fill(x);
        }
    }

    pub fn fill_i64(&self, all: &mut [i64]) {
        if let Scalar::I64(x) = self.value {
            all[self.elements.clone()].fill(x);
        }
    }
}

/// Command-line settings split by [`split_structural`].
#[derive(Debug)]
pub struct Split<'s> {
    /// (value reference, value) of each structural parameter set.
    pub structural: Vec<(u32, i64)>,
    /// The other settings, as given.
    pub others: Vec<&'s String>,
}

/// The settings among `sets` that set a structural parameter, as (value
/// reference, value), and the others as given. Structural settings are
/// read first, against the unresolved table, because their values fix the
/// lengths every other setting's index is checked against. An error is
/// the setting's text and the reason.
pub fn split_structural<'s>(
    desc: &ComponentDesc,
    sets: &'s [String],
) -> Result<Split<'s>, (&'s str, String)> {
    let mut structural = Vec::new();
    let mut others = Vec::new();
    for set in sets {
        let address = set.split_once('=').map_or(set.as_str(), |(a, _)| a);
        let name = parse_address(address).map_or("", |(n, _)| n);
        if desc.structural().any(|v| v.name == name) {
            let setting = Setting::parse(desc, set).map_err(|e| (set.as_str(), e))?;
            if let Scalar::I64(n) = setting.value {
                structural.push((setting.value_ref, n));
            }
        } else {
            others.push(set);
        }
    }
    Ok(Split { structural, others })
}

/// A small table for the tests of both sources: f64 and i64 parameters,
/// an f64 input array, an output.
#[cfg(test)]
pub(crate) fn toy() -> ComponentDesc {
    use crate::plugin::Start;
    let var = |name: &str, vr: u32, causality, var_type, length: usize| VarDesc {
        name: name.into(),
        value_ref: vr,
        causality,
        var_type,
        length,
        start: match var_type {
            VarType::F64 => Start::F64(vec![0.0; length]),
            VarType::I64 => Start::I64(vec![0; length]),
        },
        unit: String::new(),
        description: String::new(),
        length_from: None,
        range: None,
    };
    ComponentDesc {
        id: "toy".into(),
        name: "toy".into(),
        version: String::new(),
        description: String::new(),
        role: physrc_abi::Role::Model,
        capabilities: 0,
        dimensions: Vec::new(),
        variables: vec![
            var("gain", 0, Causality::Parameter, VarType::F64, 1),
            var("n", 1, Causality::Parameter, VarType::I64, 1),
            var("u", 2, Causality::Input, VarType::F64, 3),
            var("y", 3, Causality::Output, VarType::F64, 1),
            VarDesc {
                range: Some((1, 4)),
                ..var("sections", 4, Causality::Parameter, VarType::I64, 1)
            },
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn desc() -> ComponentDesc {
        toy()
    }

    #[test]
    fn a_value_sets_one_element_or_all_of_them() {
        let d = desc();
        let all = Setting::parse(&d, "u = 2.5").unwrap();
        let one = Setting::parse(&d, "u[1]=-1").unwrap();
        assert_eq!((all.value_ref, all.elements.clone()), (2, 0..3));
        assert_eq!(one.elements, 1..2);
        let mut v = [0.0; 3];
        all.fill_f64(&mut v);
        one.fill_f64(&mut v);
        assert_eq!(v, [2.5, -1.0, 2.5]);
        let n = Setting::parse(&d, "n=7").unwrap();
        assert_eq!(n.value, Scalar::I64(7));
    }

    #[test]
    fn bad_settings_say_why() {
        let d = desc();
        let why = |text: &str| Setting::parse(&d, text).unwrap_err();
        assert_eq!(why("gain"), "expected NAME=VALUE");
        assert_eq!(
            why("y=1"),
            "'y' is an output of 'toy' and cannot be set (only parameters and inputs)"
        );
        assert_eq!(
            why("gain=fast"),
            "'gain' takes finite numbers (f64), got 'fast'"
        );
        assert_eq!(
            why("gain=inf"),
            "'gain' takes finite numbers (f64), got 'inf'"
        );
        assert_eq!(why("n=1.5"), "'n' takes integers (i64), got '1.5'");
        assert!(
            why("u[3]=0").contains("index 3 is out of range"),
            "{}",
            why("u[3]=0")
        );
        assert_eq!(
            why("v=0"),
            "'toy' has no variable 'v' (its parameters and inputs: gain, n, u, sections)"
        );
    }

    #[test]
    fn structural_settings_come_apart_from_the_others() {
        let d = desc();
        let sets: Vec<String> = ["u[1]=2", "sections=3", "gain=1"]
            .map(String::from)
            .to_vec();
        let split = split_structural(&d, &sets).unwrap();
        assert_eq!(split.structural, [(4, 3)]);
        assert_eq!(split.others, [&sets[0], &sets[2]]);
        let bad = ["sections=2.5".to_string()];
        let (text, why) = split_structural(&d, &bad).unwrap_err();
        assert_eq!(
            (text, why.as_str()),
            ("sections=2.5", "'sections' takes integers (i64), got '2.5'")
        );
    }
}
