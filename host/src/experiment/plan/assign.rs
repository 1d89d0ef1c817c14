//! A scenario's parameter table as typed assignments. Which names may be
//! set and what each type takes are `plugin::setting`'s, the same reading
//! the command line's `--set` gets; this module adds only the TOML shape
//! (one value for every element, or one per element) and the scenario key
//! an error is located at.

use super::Assignment;
use crate::plugin::setting::{typed, variable, Scalar, Settable, Written};
use crate::plugin::ComponentDesc;
use crate::scenario::ScenarioError;
use physrc_abi::VarType;
use std::collections::BTreeMap;

/// Convert the scenario's parameter table to typed assignments, checking
/// each name, causality, type and length; an error is at `base.NAME`.
pub(super) fn assignments(
    desc: &ComponentDesc,
    values: &BTreeMap<String, toml::Value>,
    base: &str,
    err: &dyn Fn(&str, String) -> ScenarioError,
) -> Result<Vec<Assignment>, ScenarioError> {
    let mut out = Vec::new();
    for (name, value) in values {
        out.push(assignment(desc, name, value).map_err(|why| err(&format!("{base}.{name}"), why))?);
    }
    // Structural parameters first: setting one resets the arrays it sizes.
    out.sort_by_key(
        |a| !matches!(a, Assignment::I64(vr, _) if desc.structural().any(|s| s.value_ref == *vr)),
    );
    Ok(out)
}

/// One entry of a parameter table: a value for every element or an array
/// of one value per element.
fn assignment(desc: &ComponentDesc, name: &str, value: &toml::Value) -> Result<Assignment, String> {
    let var = variable(desc, name, Settable::Parameters)?;
    let items: Vec<&toml::Value> = match value {
        toml::Value::Array(a) => a.iter().collect(),
        v => vec![v],
    };
    if items.len() != 1 && items.len() != var.length {
        return Err(format!(
            "'{name}' has {} element(s), {} given",
            var.length,
            items.len()
        ));
    }
    // `typed` gives each value the variable's own type, so one of the two
    // lists stays empty.
    let (mut reals, mut integers) = (Vec::new(), Vec::new());
    for item in items.iter().cycle().take(var.length) {
        match typed(var, &written(item))? {
            Scalar::F64(x) => reals.push(x),
            Scalar::I64(i) => integers.push(i),
        }
    }
    Ok(match var.var_type {
        VarType::F64 => Assignment::F64(var.value_ref, reals),
        VarType::I64 => Assignment::I64(var.value_ref, integers),
    })
}

/// A TOML value as written, for [`typed`].
fn written(value: &toml::Value) -> Written {
    match value {
        toml::Value::Integer(i) => Written::Integer(*i),
        toml::Value::Float(x) => Written::Float(*x),
        other => Written::Other(other.to_string()),
    }
}

/// The structural parameter values among `assignments` (ABI 1.1): what
/// [`crate::plugin::Component::with_structure`] takes.
pub(super) fn structure(desc: &ComponentDesc, assignments: &[Assignment]) -> Vec<(u32, i64)> {
    assignments
        .iter()
        .filter_map(|a| match a {
            Assignment::I64(vr, v) if desc.structural().any(|s| s.value_ref == *vr) => {
                v.first().map(|&n| (*vr, n))
            }
            _ => None,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plugin::setting::{toy, Setting};

    /// What one source made of a value: the numbers set, or the reason
    /// without the value as that source spells it (`, got …`).
    fn outcome<T>(
        r: Result<T, String>,
        numbers: impl Fn(T) -> Vec<u64>,
    ) -> Result<Vec<u64>, String> {
        r.map(numbers)
            .map_err(|why| why.split(", got").next().unwrap_or_default().to_string())
    }

    /// The scenario and the command line read the same written value of
    /// the same variable alike: both set the same bits or both refuse for
    /// the same reason. A rule added to one source only fails here.
    #[test]
    fn a_scenario_and_the_command_line_read_a_value_alike() {
        let d = toy();
        let texts = [
            "2.5",
            "-1",
            "-0",
            "3",
            "+3",
            "3.0",
            "-0.0",
            "1e3",
            "1.5e-300",
            "9007199254740993",
            "inf",
            "-inf",
            "nan",
            "fast",
            "true",
            "\"2\"",
            "",
        ];
        for name in ["gain", "n", "sections"] {
            for text in texts {
                // TOML's reading of the text; what TOML cannot read is a string.
                let value = format!("v = {text}")
                    .parse::<toml::Table>()
                    .map(|t| t["v"].clone())
                    .unwrap_or_else(|_| toml::Value::String(text.into()));
                let scenario = outcome(assignment(&d, name, &value), |a| match a {
                    Assignment::F64(_, v) => v.iter().map(|x| x.to_bits()).collect(),
                    Assignment::I64(_, v) => v.iter().map(|&i| i as u64).collect(),
                });
                let line = outcome(Setting::parse(&d, &format!("{name}={text}")), |s| {
                    match s.value {
                        Scalar::F64(x) => vec![x.to_bits()],
                        Scalar::I64(i) => vec![i as u64],
                    }
                });
                assert_eq!(scenario, line, "{name} = {text}");
            }
        }
    }

    /// The one difference is deliberate: a scenario's inputs are driven, so
    /// its parameter tables refuse them, while `--set` may set one.
    #[test]
    fn only_the_command_line_sets_an_input() {
        let d = toy();
        assert_eq!(
            assignment(&d, "u", &toml::Value::Float(1.0)).unwrap_err(),
            "'u' is an input of 'toy' and cannot be set (only parameters)"
        );
        assert!(Setting::parse(&d, "u=1").is_ok());
        assert_eq!(
            assignment(&d, "v", &toml::Value::Float(1.0)).unwrap_err(),
            "'toy' has no parameter 'v' (its parameters: gain, n, sections)"
        );
    }

    #[test]
    fn an_array_has_one_value_or_one_per_element() {
        let mut d = toy();
        d.variables[0].length = 2;
        let two = toml::Value::Array(vec![toml::Value::Float(1.0), toml::Value::Integer(2)]);
        assert!(
            matches!(assignment(&d, "gain", &two), Ok(Assignment::F64(0, v)) if v == [1.0, 2.0])
        );
        assert!(
            matches!(assignment(&d, "gain", &toml::Value::Float(4.0)), Ok(Assignment::F64(0, v)) if v == [4.0, 4.0])
        );
        let three = toml::Value::Array(vec![toml::Value::Integer(1); 3]);
        assert_eq!(
            assignment(&d, "gain", &three).unwrap_err(),
            "'gain' has 2 element(s), 3 given"
        );
    }
}
