//! Scanning the search path without trusting it: before a library found by
//! scanning is loaded into this process, a child process (`physrc
//! probe-library FILE`) loads it first. A library whose initializer or
//! entry point crashes then costs one line (`crashed while loading (signal
//! 6, SIGABRT)`), not the command. Libraries named explicitly by path are
//! the user's choice and are loaded directly; an FMU's binary, which the
//! user did not build into a physrc plugin, is probed the same way before
//! it is loaded. The child itself is `catalog::probe_child`, which opens
//! whatever kind of file the parent would.
//!
//! Verdicts are kept per process, keyed by the file's path, length and
//! modification time. A parent that has probed the path hands the
//! knowledge to its worker processes with [`TRUSTED_ENV`], so a sweep's
//! workers do not probe again. When this process is not the `physrc`
//! binary (a test linking the library), no child can be started and
//! libraries are loaded directly.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The hidden subcommand the child runs.
pub const SUBCOMMAND: &str = "probe-library";
/// Set (to "1") for child processes of a process that has probed the
/// search path: they load libraries without probing.
pub const TRUSTED_ENV: &str = "PHYSRC_PLUGINS_PROBED";
/// Exit status of a probe whose library loaded but is no physrc plugin or
/// is refused (the parent then loads it itself to get the exact error).
pub const PROBE_REFUSED: i32 = 3;

type Key = (PathBuf, u64, Option<std::time::SystemTime>);

static VERDICTS: Mutex<Option<HashMap<Key, Result<(), String>>>> = Mutex::new(None);

/// Set in processes that are themselves the isolation (a probe child, a
/// `check` worker): they load without probing.
static ISOLATED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// This process is a child whose crash costs only itself: load directly.
pub fn isolated() {
    ISOLATED.store(true, std::sync::atomic::Ordering::SeqCst);
}

/// Whether `path` may be loaded here: Err(reason) if loading it crashed a
/// child process.
pub fn check(path: &Path) -> Result<(), String> {
    if std::env::var_os(TRUSTED_ENV).is_some() || ISOLATED.load(std::sync::atomic::Ordering::SeqCst)
    {
        return Ok(());
    }
    let Some(exe) = physrc_exe() else {
        return Ok(());
    };
    let meta = std::fs::metadata(path).ok();
    let key: Key = (
        path.to_path_buf(),
        meta.as_ref().map_or(0, |m| m.len()),
        meta.and_then(|m| m.modified().ok()),
    );
    let mut verdicts = VERDICTS.lock().unwrap_or_else(|e| e.into_inner());
    let verdicts = verdicts.get_or_insert_with(HashMap::new);
    if let Some(v) = verdicts.get(&key) {
        return v.clone();
    }
    let verdict = run_child(&exe, path);
    verdicts.insert(key, verdict.clone());
    verdict
}

/// The running binary, if it is `physrc` (and so has the probe subcommand).
fn physrc_exe() -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    let stem = exe.file_stem()?.to_string_lossy().into_owned();
    (stem == "physrc").then_some(exe)
}

fn run_child(exe: &Path, path: &Path) -> Result<(), String> {
    let status = std::process::Command::new(exe)
        .arg(SUBCOMMAND)
        .arg(path)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status();
    match status {
        // Cannot probe (e.g. no processes left): load as before.
        Err(_) => Ok(()),
        Ok(s) if s.success() || s.code() == Some(PROBE_REFUSED) => Ok(()),
        Ok(s) => Err(crash_reason(&s)),
    }
}

/// "crashed while loading (signal 6, SIGABRT)" or "... (exit status 134)".
fn crash_reason(status: &std::process::ExitStatus) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(sig) = status.signal() {
            return format!(
                "crashed while loading (signal {sig}, {})",
                crate::signals::name(sig)
            );
        }
    }
    match status.code() {
        Some(c) => format!("crashed while loading (exit status {c})"),
        None => "crashed while loading".into(),
    }
}
