//! `physrc inspect`: a component's descriptor, for people or as JSON.

use super::CliResult;
use crate::plugin::{ComponentDesc, SearchPath, Start};
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// Plugin id (e.g. `cc-arm`) or path to a plugin library.
    plugin: String,
    /// Print the descriptor as JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> CliResult {
    let components = SearchPath::standard(None).resolve_all(&args.plugin)?;
    if args.json {
        let descs: Vec<&ComponentDesc> = components.iter().map(|c| c.desc()).collect();
        let value = if descs.len() == 1 {
            serde_json::to_value(descs[0])?
        } else {
            serde_json::to_value(descs)?
        };
        println!("{}", serde_json::to_string_pretty(&value)?);
        return Ok(ExitCode::SUCCESS);
    }
    for c in &components {
        let d = c.desc();
        println!(
            "{} — {} (version {}, role {})",
            d.id, d.name, d.version, d.role
        );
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
            println!(
                "{:<4} {:<22} {:<10} {:<4} {:>4}  {:<18} {:<8} {}",
                v.value_ref,
                v.name,
                v.causality,
                v.var_type,
                v.length,
                start_summary(&v.start),
                v.unit,
                v.description
            );
        }
        println!();
    }
    Ok(ExitCode::SUCCESS)
}

/// A short rendering of start values: the value, or the common value of an
/// array, or its first few entries.
fn start_summary(start: &Start) -> String {
    fn summarize<T: PartialEq + std::fmt::Display>(v: &[T]) -> String {
        match v {
            [one] => one.to_string(),
            [first, rest @ ..] if rest.iter().all(|x| x == first) => format!("all {first}"),
            _ => {
                let head: Vec<String> = v.iter().take(3).map(|x| x.to_string()).collect();
                format!("[{}, …]", head.join(", "))
            }
        }
    }
    match start {
        Start::F64(v) => summarize(v),
        Start::I64(v) => summarize(v),
    }
}
