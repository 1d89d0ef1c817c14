//! Shared helpers of the workspace-level tests: locating and building the
//! binaries and plugins, building the broken fixtures and the C plugins,
//! and running the `physrc` CLI the way a user would.
//!
//! Everything is built into the target folder this test binary itself was
//! built into (found from `current_exe`), so `cargo test` and
//! `cargo test --release` each test their own build.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

/// The root of the cargo workspace.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits inside the workspace")
        .to_path_buf()
}

/// `…/target/<profile>`: the test binary lives in `…/target/<profile>/deps/`.
pub fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test binary's path");
    exe.parent()
        .and_then(Path::parent)
        .expect("test binaries live in <target>/<profile>/deps")
        .to_path_buf()
}

/// `…/target`.
pub fn target_dir() -> PathBuf {
    profile_dir()
        .parent()
        .expect("<target>/<profile>")
        .to_path_buf()
}

/// The profile's folder name, as cargo names it.
fn profile_name() -> &'static str {
    if cfg!(debug_assertions) {
        "debug"
    } else {
        "release"
    }
}

fn cargo() -> Command {
    let mut cmd = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    cmd.current_dir(workspace_root());
    cmd
}

/// Run a build command; panic with its output if it fails.
fn build(mut cmd: Command, what: &str) {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run the {what} build: {e}"));
    assert!(
        out.status.success(),
        "the {what} build failed ({:?}):\n{}",
        cmd,
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Build the workspace's binaries and plugins, once per test binary.
pub fn ensure_built() {
    static BUILT: OnceLock<()> = OnceLock::new();
    BUILT.get_or_init(|| {
        let mut cmd = cargo();
        cmd.args(["build", "--workspace", "--target-dir"])
            .arg(target_dir());
        if !cfg!(debug_assertions) {
            cmd.arg("--release");
        }
        build(cmd, "workspace");
    });
}

/// The broken Rust plugins of `tests/fixtures` (a workspace of their own),
/// built once per test binary; returns the folder holding the libraries.
pub fn rust_fixtures() -> PathBuf {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT
        .get_or_init(|| {
            let target = target_dir().join("fixtures");
            let mut cmd = cargo();
            cmd.arg("build")
                .arg("--manifest-path")
                .arg(workspace_root().join("tests/fixtures/Cargo.toml"))
                .arg("--target-dir")
                .arg(&target);
            if !cfg!(debug_assertions) {
                cmd.arg("--release");
            }
            build(cmd, "fixtures");
            target.join(profile_name())
        })
        .clone()
}

/// File name of a shared library built from crate or source `name`.
pub fn library_file(name: &str) -> String {
    format!(
        "{}{}{}",
        std::env::consts::DLL_PREFIX,
        name.replace('-', "_"),
        std::env::consts::DLL_SUFFIX
    )
}

/// A workspace plugin library by crate name.
pub fn plugin_library(crate_name: &str) -> PathBuf {
    ensure_built();
    profile_dir().join(library_file(crate_name))
}

/// A broken Rust fixture library by crate name.
pub fn rust_fixture(crate_name: &str) -> PathBuf {
    rust_fixtures().join(library_file(crate_name))
}

/// The flags every C source of the tests must compile cleanly with.
pub const C_FLAGS: &[&str] = &[
    "-std=c99",
    "-Wall",
    "-Wextra",
    "-Werror",
    "-pedantic",
    "-O2",
];

/// Compile C `source` (relative to the workspace root) against physrc.h into
/// `<target>/c-plugins/<output>`, once per test binary. `extra` are further
/// arguments (`-shared -fPIC` for a plugin).
pub fn compile_c(source: &str, output: &str, extra: &[&str]) -> PathBuf {
    compile_c_against(source, output, extra, "interfaces/include")
}

/// As [`compile_c`], with the physrc.h found in `include` (relative to the
/// workspace root), e.g. the kept copy of the ABI 1.0 header.
pub fn compile_c_against(source: &str, output: &str, extra: &[&str], include: &str) -> PathBuf {
    static DONE: OnceLock<Mutex<HashMap<String, PathBuf>>> = OnceLock::new();
    let done = DONE.get_or_init(Default::default);
    let mut done = done.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(path) = done.get(output) {
        return path.clone();
    }
    let dir = target_dir().join("c-plugins");
    std::fs::create_dir_all(&dir).expect("create <target>/c-plugins");
    let path = dir.join(output);
    // Compile beside the target and rename, so a concurrent reader never
    // sees a half-written library.
    let partial = dir.join(format!("{output}.{}.partial", std::process::id()));
    let root = workspace_root();
    let cc = std::env::var_os("CC").unwrap_or_else(|| "cc".into());
    let mut cmd = Command::new(cc);
    cmd.args(C_FLAGS)
        .args(extra)
        .arg("-I")
        .arg(root.join(include))
        .arg(root.join(source))
        .arg("-o")
        .arg(&partial)
        .arg("-lm");
    build(cmd, &format!("C ({source})"));
    std::fs::rename(&partial, &path).expect("move the compiled C output in place");
    done.insert(output.to_string(), path.clone());
    path
}

/// A C plugin library from `source`, named for `name`.
pub fn c_plugin(source: &str, name: &str) -> PathBuf {
    compile_c(source, &library_file(name), &["-shared", "-fPIC"])
}

/// The good C plugin of `tests/c-plugin`.
pub fn c_lowpass() -> PathBuf {
    c_plugin("tests/c-plugin/lowpass.c", "c-lowpass")
}

/// The same C plugin built against the ABI 1.0 header kept in
/// `tests/c-plugin/abi-1.0`: what a plugin written before ABI 1.1 looks like.
pub fn c_lowpass_abi_1_0() -> PathBuf {
    compile_c_against(
        "tests/c-plugin/lowpass.c",
        &library_file("c-lowpass-abi-1-0"),
        &["-shared", "-fPIC"],
        "tests/c-plugin/abi-1.0",
    )
}

/// A broken C fixture of `tests/fixtures/c` by its file stem.
pub fn c_fixture(stem: &str) -> PathBuf {
    c_plugin(&format!("tests/fixtures/c/{stem}.c"), stem)
}

/// Every plugin crate under `plugins/` that builds a cdylib (the rlib
/// `arm-core` is skipped), as (crate name, folder).
pub fn cdylib_plugins() -> Vec<(String, PathBuf)> {
    let mut found = Vec::new();
    let entries = std::fs::read_dir(workspace_root().join("plugins")).expect("read plugins/");
    for entry in entries.flatten() {
        let manifest = entry.path().join("Cargo.toml");
        let Ok(text) = std::fs::read_to_string(&manifest) else {
            continue;
        };
        let is_cdylib = text
            .lines()
            .any(|l| l.trim_start().starts_with("crate-type") && l.contains("cdylib"));
        let name = text.lines().find_map(|l| {
            let (key, value) = l.split_once('=')?;
            (key.trim() == "name").then(|| value.trim().trim_matches('"').to_string())
        });
        if let (true, Some(name)) = (is_cdylib, name) {
            found.push((name, entry.path()));
        }
    }
    found.sort();
    found
}

/// What a finished command printed.
#[derive(Debug)]
pub struct Output {
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
}

impl Output {
    pub fn success(&self) -> bool {
        self.code == Some(0)
    }
}

/// The built `physrc` binary, with the environment of a clean shell (no
/// PHYSRC_PLUGIN_PATH: plugins come from the binary's own folder).
pub fn physrc() -> Command {
    ensure_built();
    let mut cmd =
        Command::new(profile_dir().join(format!("physrc{}", std::env::consts::EXE_SUFFIX)));
    cmd.env_remove("PHYSRC_PLUGIN_PATH");
    cmd
}

/// Run `physrc` with `args` and collect its output.
pub fn run_physrc<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    let mut cmd = physrc();
    cmd.args(args);
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    Output {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// A fresh scratch folder for one test.
pub fn scratch(test: &str) -> PathBuf {
    let dir = target_dir()
        .join("test-scratch")
        .join(format!("{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create a scratch folder");
    dir
}
