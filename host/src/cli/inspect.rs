//! `physrc inspect`: a component's descriptor, for people or as JSON.

use super::CliResult;
use crate::plugin::{SearchPath, Start};
use anyhow::{anyhow, bail};
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// Plugin id (e.g. `cc-arm`), path to a plugin library, or an FMU (`*.fmu`).
    plugin: String,
    /// Print the descriptor as JSON.
    #[arg(long)]
    json: bool,
    /// Show the component with a structural parameter set: NAME=VALUE
    /// (e.g. `sections=2`); array lengths follow it.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    sets: Vec<String>,
}

pub fn run(args: Args) -> CliResult {
    let mut components = crate::catalog::resolve_all(&SearchPath::standard(None), &args.plugin)?;
    let mut names = Vec::new();
    for set in &args.sets {
        let (name, _) = set
            .split_once('=')
            .ok_or_else(|| anyhow!("--set '{set}': expected NAME=VALUE"))?;
        names.push(name.trim());
    }
    for c in &mut components {
        let known: Vec<&str> = c.desc().variables.iter().map(|v| v.name.as_str()).collect();
        for name in &names {
            if !known.contains(name) {
                bail!(
                    "--set '{name}': component '{}' has no variable '{name}'",
                    c.id()
                );
            }
            if c.desc().structural().all(|v| v.name != *name) {
                bail!(
                    "--set '{name}': '{name}' of '{}' is not a structural parameter; inspect shows how parameters shape the component, `physrc simulate --set` sets others",
                    c.id()
                );
            }
        }
        let structure = crate::plugin::setting::split_structural(c.desc(), &args.sets)
            .map_err(|(set, e)| anyhow!("--set '{set}': {e}"))?
            .structural;
        *c = c
            .with_structure(&structure)
            .map_err(|e| anyhow!("--set: {e}"))?;
    }
    if args.json {
        let mut descs = Vec::new();
        for c in &components {
            let mut value = serde_json::to_value(c.desc())?;
            // An FMU's JSON names what the table leaves out, as the text does.
            if crate::fmi::is_fmu(c.library().path()) {
                let notes = crate::fmi::import_notes(c.library().path())
                    .map_err(|e| anyhow!("{}: {e}", c.library().path().display()))?;
                if let Some(object) = value.as_object_mut() {
                    object.insert("skipped".into(), serde_json::to_value(&notes.skipped)?);
                    object.insert(
                        "calculated".into(),
                        serde_json::to_value(&notes.calculated)?,
                    );
                }
            }
            descs.push(value);
        }
        let value = if descs.len() == 1 {
            descs.remove(0)
        } else {
            serde_json::Value::Array(descs)
        };
        println!("{}", serde_json::to_string_pretty(&value)?);
        return Ok(ExitCode::SUCCESS);
    }
    for c in &components {
        let d = c.desc();
        let fmu = if crate::fmi::is_fmu(c.library().path()) {
            Some(
                crate::fmi::import_notes(c.library().path())
                    .map_err(|e| anyhow!("{}: {e}", c.library().path().display()))?,
            )
        } else {
            None
        };
        let calculated = match &fmu {
            Some(notes) => calculated_values(c, &notes.calculated),
            None => Vec::new(),
        };
        let version = if d.version.is_empty() {
            "no version".to_string()
        } else {
            format!("version {}", d.version)
        };
        println!("{} — {} ({version}, role {})", d.id, d.name, d.role);
        println!("library: {}", c.library().path().display());
        let (major, minor, patch) = c.library().abi_version();
        println!("ABI: {major}.{minor}.{patch}");
        let mut caps = Vec::new();
        if d.supports_state() {
            caps.push("state");
        }
        if d.deterministic() {
            caps.push("deterministic");
        }
        println!(
            "capabilities: {}",
            if caps.is_empty() {
                "none".to_string()
            } else {
                caps.join(", ")
            }
        );
        if !d.description.is_empty() {
            println!("\n{}\n", d.description);
        }
        println!(
            "{:<4} {:<22} {:<10} {:<4} {:>4}  {:<18} {:<8} description",
            "VR", "NAME", "CAUSALITY", "TYPE", "LEN", "START", "UNIT"
        );
        for v in &d.variables {
            let kind = if v.range.is_some() {
                "structural".to_string()
            } else {
                v.causality.to_string()
            };
            let mut description = v.description.clone();
            if let Some((min, max)) = v.range {
                description = format!("{description} [{min}..={max}]");
            }
            if let Some(rule) = &v.length_from {
                description = format!("{description} [length {}·{}]", rule.factor, rule.parameter);
            }
            // An FMU calculates values without a declared start itself:
            // show what it calculated, not the table's placeholder.
            let start = match calculated.iter().find(|(name, _)| *name == v.name) {
                Some((_, Some(value))) => format!("{} (calc.)", start_summary(value)),
                Some((_, None)) => "calculated".to_string(),
                None => start_summary(&v.start),
            };
            println!(
                "{:<4} {:<22} {:<10} {:<4} {:>4}  {:<18} {:<8} {}",
                v.value_ref, v.name, kind, v.var_type, v.length, start, v.unit, description
            );
        }
        if let Some(notes) = fmu.filter(|n| !n.skipped.is_empty()) {
            println!("\nnot shown (physrc cannot hold these variables):");
            for v in &notes.skipped {
                println!(
                    "{:<4} {:<22} {:<10} {:<11} {}",
                    "-", v.name, v.causality, v.type_name, v.reason
                );
            }
        }
        println!();
    }
    Ok(ExitCode::SUCCESS)
}

/// The values an FMU calculates for `names` during initialization (outputs,
/// calculated parameters), read from a fresh instance; `None` where it
/// cannot be read.
fn calculated_values<'a>(
    c: &crate::plugin::Component,
    names: &'a [String],
) -> Vec<(&'a str, Option<Start>)> {
    let mut inst = crate::plugin::Instance::new(c, "inspect")
        .ok()
        .filter(|_| !names.is_empty());
    let initialized = inst
        .as_mut()
        .is_some_and(|i| i.enter_initialization(0.0).is_ok());
    names
        .iter()
        .map(|name| {
            let value = c
                .desc()
                .variables
                .iter()
                .find(|v| &v.name == name)
                .zip(inst.as_mut().filter(|_| initialized))
                .and_then(|(v, inst)| match &v.start {
                    Start::F64(s) => {
                        let mut out = vec![0.0; s.len()];
                        inst.get_f64(&[v.value_ref], &mut out)
                            .ok()
                            .map(|_| Start::F64(out))
                    }
                    Start::I64(s) => {
                        let mut out = vec![0; s.len()];
                        inst.get_i64(&[v.value_ref], &mut out)
                            .ok()
                            .map(|_| Start::I64(out))
                    }
                });
            (name.as_str(), value)
        })
        .collect()
}

/// A short rendering of start values: the value, the common value of an
/// array, the whole array up to [`SHOWN`] entries, or its first entries and
/// how many more (`--json` has every value).
fn start_summary(start: &Start) -> String {
    const SHOWN: usize = 6;
    fn summarize<T: PartialEq + std::fmt::Display>(v: &[T]) -> String {
        match v {
            [one] => one.to_string(),
            [first, rest @ ..] if rest.iter().all(|x| x == first) => format!("all {first}"),
            _ => {
                let head: Vec<String> = v.iter().take(SHOWN).map(|x| x.to_string()).collect();
                if v.len() <= SHOWN {
                    format!("[{}]", head.join(", "))
                } else {
                    format!("[{}, … {} more]", head.join(", "), v.len() - SHOWN)
                }
            }
        }
    }
    match start {
        Start::F64(v) => summarize(v),
        Start::I64(v) => summarize(v),
    }
}

#[cfg(test)]
mod tests {
    use super::start_summary;
    use crate::plugin::Start;

    #[test]
    fn short_arrays_are_shown_whole_and_long_ones_say_how_many_more() {
        assert_eq!(start_summary(&Start::F64(vec![2.5])), "2.5");
        assert_eq!(start_summary(&Start::I64(vec![3, 3, 3])), "all 3");
        assert_eq!(start_summary(&Start::I64(vec![1, 2, 3, 4])), "[1, 2, 3, 4]");
        assert_eq!(
            start_summary(&Start::I64((0..9).collect())),
            "[0, 1, 2, 3, 4, 5, … 3 more]"
        );
    }
}
