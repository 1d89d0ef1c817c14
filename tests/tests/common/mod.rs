//! Helpers shared by the run-level tests: write scenario text
//! ([`Scenario`]), build the workspace and the test reservoirs once, run
//! `physrc` on scenario text, read trial logs.
#![allow(dead_code)]

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Once;

mod scenario;
// Each test binary compiles this module and uses only some of it.
#[allow(unused_imports)]
pub use scenario::{Scenario, Task, ESN_DRIVE};

pub fn target_profile_dir() -> PathBuf {
    // .../target/<profile>/deps/<test-binary>
    let exe = std::env::current_exe().expect("test binary path");
    exe.parent()
        .and_then(Path::parent)
        .expect("target/<profile>")
        .to_path_buf()
}

pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace root")
        .to_path_buf()
}

pub fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(workspace_root());
    c
}

/// Build the workspace (binary + plugins) and the oracle reservoirs once.
pub fn build() -> (PathBuf, PathBuf) {
    static ONCE: Once = Once::new();
    let profile_dir = target_profile_dir();
    let target = profile_dir.parent().expect("target").to_path_buf();
    let release = !cfg!(debug_assertions);
    let oracles = target
        .join("reservoirs")
        .join(if release { "release" } else { "debug" });
    ONCE.call_once(|| {
        let mut ws = cargo();
        ws.args(["build", "--workspace", "--quiet"]);
        if release {
            ws.arg("--release");
        }
        assert!(
            ws.status().expect("cargo runs").success(),
            "cargo build --workspace failed"
        );
        let mut or = cargo();
        or.args([
            "build",
            "--quiet",
            "--manifest-path",
            "tests/reservoirs/Cargo.toml",
            "--target-dir",
        ])
        .arg(target.join("reservoirs"));
        if release {
            or.arg("--release");
        }
        assert!(
            or.status().expect("cargo runs").success(),
            "building the oracle reservoirs failed"
        );
    });
    (profile_dir.join("physrc"), oracles)
}

/// A fresh folder for one test's files.
pub fn tempdir(name: &str) -> PathBuf {
    let dir = target_profile_dir().join("test-runs").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Run `physrc` with the oracle reservoirs on the plugin path.
pub fn physrc(args: &[&std::ffi::OsStr]) -> Output {
    let (physrc, oracles) = build();
    Command::new(physrc)
        .args(args)
        .env("PHYSRC_PLUGIN_PATH", oracles)
        .output()
        .expect("physrc runs")
}

/// Run one single-trial scenario `text` (written to a fresh folder named
/// after `name`) with the oracle reservoirs on the plugin path; return its
/// record, which must be `ok`, and what `physrc run` printed.
pub fn run_one(name: &str, text: &str) -> (Value, String) {
    let dir = tempdir(name);
    let file = dir.join("scenario.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let result = physrc(&[
        "run".as_ref(),
        file.as_os_str(),
        "--output".as_ref(),
        out.as_os_str(),
    ]);
    assert!(
        result.status.success(),
        "physrc run failed: {}",
        String::from_utf8_lossy(&result.stderr)
    );
    let log = std::fs::read_to_string(out.join("trials.jsonl")).unwrap();
    let record: Value = serde_json::from_str(log.lines().next().expect("one record")).unwrap();
    assert_eq!(record["status"], "ok", "{record}");
    (record, String::from_utf8_lossy(&result.stdout).into_owned())
}

/// Every record of a trial log, sorted by (point, trial), with the fields
/// that legitimately differ between runs (wall-clock timings) removed.
pub fn records(dir: &Path) -> Vec<Value> {
    let text = std::fs::read_to_string(dir.join("trials.jsonl")).unwrap_or_default();
    let mut records: Vec<Value> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    for r in &mut records {
        r.as_object_mut().unwrap().remove("timings");
    }
    records.sort_by_key(|r| {
        (
            r["point_index"].as_u64().unwrap(),
            r["trial"].as_u64().unwrap(),
        )
    });
    records
}
