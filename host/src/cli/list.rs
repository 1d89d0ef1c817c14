//! `physrc list`: what plugins the search path holds.

use super::CliResult;
use crate::plugin::SearchPath;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> CliResult {
    let search = SearchPath::standard(None);
    let mut rows = Vec::new();
    let mut broken = Vec::new();
    for library in crate::catalog::discover(&search) {
        match library {
            Ok(library) => {
                for c in library.components() {
                    let d = c.desc();
                    rows.push(serde_json::json!({
                        "id": d.id, "name": d.name, "version": d.version, "role": d.role,
                        "path": library.path().display().to_string(),
                    }));
                }
            }
            Err(e) => broken.push(e.to_string()),
        }
    }
    // Two libraries offering one id: resolving that id is an error, say so here too.
    for (i, r) in rows.iter().enumerate() {
        if let Some(first) = rows[..i].iter().find(|f| f["id"] == r["id"]) {
            broken.push(format!(
                "two plugins have a component '{}': {} and {}; resolving it by id fails",
                r["id"].as_str().unwrap_or(""),
                first["path"].as_str().unwrap_or(""),
                r["path"].as_str().unwrap_or("")
            ));
        }
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({"components": rows, "errors": broken})
            )?
        );
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "search path: {}",
        search
            .dirs
            .iter()
            .map(|d| d.display().to_string())
            .collect::<Vec<_>>()
            .join(":")
    );
    if rows.is_empty() {
        println!("no plugins found (set PHYSRC_PLUGIN_PATH or build with `cargo build --release --workspace`)");
    } else {
        println!(
            "{:<16} {:<6} {:<8} {:<40} library",
            "ID", "ROLE", "VERSION", "NAME"
        );
        for r in &rows {
            println!(
                "{:<16} {:<6} {:<8} {:<40} {}",
                r["id"].as_str().unwrap_or(""),
                r["role"].as_str().unwrap_or(""),
                r["version"].as_str().unwrap_or(""),
                r["name"].as_str().unwrap_or(""),
                r["path"].as_str().unwrap_or("")
            );
        }
    }
    for e in &broken {
        println!("skipped: {e}");
    }
    Ok(ExitCode::SUCCESS)
}
