//! `NAME=VALUE` and `NAME[i]=VALUE` settings of a component's parameters
//! and inputs as a command line gives them (`simulate --set`, `fmu export
//! --set`): read and checked against the variable table here, once, so
//! every command accepts the same forms and refuses them with the same
//! reasons. Without an index a value sets every element of an array.

use super::ComponentDesc;
use physrc_abi::{Causality, VarType};
use std::ops::Range;

/// One value, typed by the variable it sets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scalar {
    F64(f64),
    I64(i64),
}

/// One checked setting.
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
    /// Read `text` against `desc`. The error says why, without repeating
    /// `text` (callers put it in front: `--set 'text': …`).
    pub fn parse(desc: &ComponentDesc, text: &str) -> Result<Setting, String> {
        let (name, value) = text
            .split_once('=')
            .ok_or_else(|| "expected NAME=VALUE".to_string())?;
        let (var, element) = desc.address(name.trim())?;
        if !matches!(var.causality, Causality::Parameter | Causality::Input) {
            return Err(format!(
                "'{}' is an {} and cannot be set (only parameters and inputs)",
                var.name, var.causality
            ));
        }
        let value = value.trim();
        let value = match var.var_type {
            VarType::F64 => Scalar::F64(
                value
                    .parse()
                    .map_err(|_| format!("'{value}' is not a number ('{}' is f64)", var.name))?,
            ),
            VarType::I64 => Scalar::I64(
                value
                    .parse()
                    .map_err(|_| format!("'{value}' is not an integer ('{}' is i64)", var.name))?,
            ),
        };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plugin::{Start, VarDesc};

    fn desc() -> ComponentDesc {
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
            ],
        }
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
        assert!(
            why("y=1").contains("'y' is an output and cannot be set"),
            "{}",
            why("y=1")
        );
        assert_eq!(why("gain=fast"), "'fast' is not a number ('gain' is f64)");
        assert_eq!(why("n=1.5"), "'1.5' is not an integer ('n' is i64)");
        assert!(
            why("u[3]=0").contains("index 3 is out of range"),
            "{}",
            why("u[3]=0")
        );
        assert!(why("v=0").contains("has no variable 'v'"), "{}", why("v=0"));
    }
}
