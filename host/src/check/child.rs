//! The child side of `physrc check`: run one named check in this process and
//! report through a line protocol on stdout. A plugin that crashes or hangs
//! takes down only this process; the parent reads how far it got from the
//! last progress mark.

use super::{find, CheckResult, LOAD};
use crate::plugin::SearchPath;
use physrc_abi::ffi;
use std::io::Write;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::process::ExitCode;

/// Every protocol line starts with this, so stray plugin output is ignored.
pub const PREFIX: &str = "@physrc-check";

/// Record what the child is about to do; a crash report names the last mark.
pub fn mark(what: &str) {
    emit("at", what);
}

fn emit(kind: &str, text: &str) {
    let mut out = std::io::stdout().lock();
    // Flushed at once: after a crash, the pipe holds exactly what was marked.
    let _ = writeln!(out, "{PREFIX} {kind} {}", one_line(text));
    let _ = out.flush();
}

/// Protocol lines are single lines.
pub fn one_line(text: &str) -> String {
    text.trim().replace('\n', "; ")
}

/// Run check `name` on component `component` of the library at `plugin`
/// (for the load check: `plugin` as the user named it) and print the result.
pub fn run_child(name: &str, component: Option<&str>, plugin: &str) -> ExitCode {
    disable_core_dumps();
    // This process is the isolation: a crash while loading is this check's result.
    crate::plugin::probe::isolated();
    let result = catch_unwind(AssertUnwindSafe(|| {
        if name == LOAD {
            load(plugin)
        } else {
            run_check(name, component, plugin)
        }
    }))
    .unwrap_or_else(|payload| {
        Err(format!(
            "checker error: the check itself panicked: {}",
            physrc_abi::panic_message(&*payload)
        ))
    });
    match result {
        Ok(note) => match note.strip_prefix(super::NOT_APPLICABLE) {
            Some(reason) => emit("result", &format!("NA {reason}")),
            None => emit("result", &format!("PASS {note}")),
        },
        Err(reason) => emit("result", &format!("FAIL {reason}")),
    }
    ExitCode::SUCCESS
}

/// Resolve and load the plugin: the entry symbol, ABI version, struct sizes
/// and function tables are all checked by the loader; a load error is this
/// check's failure. On success, announce the library and its components.
fn load(plugin: &str) -> CheckResult {
    mark("loading the library");
    let components = crate::catalog::resolve_all(&SearchPath::standard(None), plugin)
        .map_err(|e| e.to_string())?;
    let Some(first) = components.first() else {
        return Err("the library holds no components (component_count is 0)".into());
    };
    let library = first.library();
    let mut ids: Vec<&str> = Vec::new();
    for c in &components {
        if ids.contains(&c.id()) {
            return Err(format!(
                "two components of the library have the id '{}'",
                c.id()
            ));
        }
        ids.push(c.id());
    }
    // Absolute, so the per-check children (and dlopen) find the same file.
    let path = std::fs::canonicalize(library.path()).unwrap_or_else(|_| library.path().into());
    // An FMU's table is the host's own import shim: no factory to probe.
    if !crate::fmi::is_fmu(&path) {
        factory_bounds(&path)?;
    }
    emit("library", &path.display().to_string());
    for id in &ids {
        emit("component", id);
    }
    let (major, minor, patch) = library.abi_version();
    let mut note = format!(
        "ABI {major}.{minor}.{patch}; components: {}",
        ids.join(", ")
    );
    if minor > physrc_abi::ffi::PHYSRC_ABI_MINOR {
        note.push_str(&format!(
            "; built against a newer minor version than this host's 1.{}, newer fields are ignored",
            physrc_abi::ffi::PHYSRC_ABI_MINOR
        ));
    }
    Ok(note)
}

/// What the loader does not ask: the factory returns NULL past its count,
/// and the entry is the same static struct on every call.
fn factory_bounds(path: &Path) -> Result<(), String> {
    mark("calling the factory out of range");
    // SAFETY: the library is already loaded (this only adds a reference)
    // and the loader has validated the symbol's entry.
    let lib = unsafe { libloading::Library::new(path) }.map_err(|e| e.to_string())?;
    let get_entry = unsafe { lib.get::<ffi::physrc_get_entry_fn>(ffi::PHYSRC_ENTRY_SYMBOL) }
        .map_err(|e| e.to_string())?;
    let (first, second) = unsafe { (get_entry(), get_entry()) };
    if first != second {
        return Err(
            "physrc_get_entry returns a different entry on each call (it must be static)".into(),
        );
    }
    // SAFETY: validated by the loader: non-NULL, both factory functions set.
    let entry = unsafe { &*first };
    let (Some(count), Some(component)) = (entry.component_count, entry.component) else {
        return Err("entry has a NULL factory function".into());
    };
    let n = count();
    if !component(n).is_null() {
        return Err(format!(
            "component({n}) returned non-NULL, but component_count is {n} (out of range must be NULL)"
        ));
    }
    Ok(())
}

fn run_check(name: &str, component: Option<&str>, path: &str) -> CheckResult {
    let check = find(name).ok_or_else(|| format!("checker error: no check named '{name}'"))?;
    let id = component.ok_or("checker error: --component is required with --run-one")?;
    mark("loading the library");
    let library = crate::catalog::open(Path::new(path)).map_err(|e| e.to_string())?;
    let component = library
        .components()
        .into_iter()
        .find(|c| c.id() == id)
        .ok_or_else(|| format!("the library has no component '{id}' any more"))?;
    (check.run)(&component)
}

/// Crashing is an expected outcome here; don't litter the disk with cores.
fn disable_core_dumps() {
    #[cfg(unix)]
    {
        let none = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: setrlimit only reads the struct we pass.
        unsafe { libc::setrlimit(libc::RLIMIT_CORE, &none) };
    }
}
