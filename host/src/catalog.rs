//! From a name to a loaded library: a component id looked up on the search
//! path, or a file named by path that is either a physrc plugin library
//! (`plugin`) or an FMU (`fmi`). This is the one place that knows both
//! kinds of file, so the plugin loader never asks "is this an FMU?" and the
//! FMU import is a client of the loader, not a branch inside it.

use crate::plugin::{probe, Component, Library, PluginError, SearchPath, LIBRARY_SUFFIX};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Whether `name` names a file (a path, a library file name or an FMU)
/// rather than a component id.
pub fn looks_like_path(name: &str) -> bool {
    name.contains(std::path::MAIN_SEPARATOR)
        || name.contains('/')
        || name.ends_with(LIBRARY_SUFFIX)
        || crate::fmi::is_fmu(Path::new(name))
}

/// Libraries already opened by this process, by file identity. Planning
/// resolves every component of every grid point, and each resolution by id
/// scans the whole search path: without this, every point re-read every
/// library's descriptors (and re-unpacked and re-verified every FMU), about
/// 0.3 MB and several ms per point, so grids inside the documented limit
/// could not be planned.
type Opened = std::collections::HashMap<(PathBuf, Vec<u64>), Arc<Library>>;
static OPENED: std::sync::Mutex<Option<Opened>> = std::sync::Mutex::new(None);

/// What identifies the file at `path`: the path as given (a library keeps
/// the path it was opened by, which messages show), and the file's device,
/// inode, size and modification time, so a rebuilt library is opened anew.
fn identity(path: &Path) -> Option<(PathBuf, Vec<u64>)> {
    let meta = std::fs::metadata(path).ok()?;
    let mtime = meta
        .modified()
        .ok()?
        .duration_since(std::time::UNIX_EPOCH)
        .ok()?
        .as_nanos() as u64;
    #[cfg(unix)]
    let id = {
        use std::os::unix::fs::MetadataExt;
        vec![meta.dev(), meta.ino(), meta.len(), mtime]
    };
    #[cfg(not(unix))]
    let id = vec![meta.len(), mtime];
    Some((path.to_path_buf(), id))
}

/// The library at `path` (an FMU or a physrc plugin library), or the one
/// this process already opened from the same file.
pub fn open(path: &Path) -> Result<Arc<Library>, PluginError> {
    let key = identity(path);
    if let Some(key) = &key {
        let opened = OPENED.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(library) = opened.as_ref().and_then(|m| m.get(key)) {
            return Ok(library.clone());
        }
    }
    let library = if crate::fmi::is_fmu(path) {
        crate::fmi::open_library(path)?
    } else {
        Library::open(path)?
    };
    if let Some(key) = key {
        let mut opened = OPENED.lock().unwrap_or_else(|e| e.into_inner());
        opened
            .get_or_insert_with(Default::default)
            .insert(key, library.clone());
    }
    Ok(library)
}

/// The probe child's side (`physrc probe-library FILE`): open the file as
/// the parent would and say how it went by exit status.
pub fn probe_child(path: &Path) -> i32 {
    probe::isolated();
    match open(path) {
        Ok(_) => 0,
        Err(_) => probe::PROBE_REFUSED,
    }
}

/// Load every plugin library on the path. Files that are not physrc
/// plugins are skipped; broken plugins are returned as errors so `list` can
/// show them. Each library is probed in a child process first (see
/// [`probe`]), so one that crashes while loading is an error here, not our
/// crash.
pub fn discover(search: &SearchPath) -> Vec<Result<Arc<Library>, PluginError>> {
    let mut seen: Vec<PathBuf> = Vec::new();
    search
        .candidates()
        .into_iter()
        // The same file reached through two folders (a link) is one library.
        .filter(|path| {
            let real = path.canonicalize().unwrap_or_else(|_| path.clone());
            let new = !seen.contains(&real);
            seen.push(real);
            new
        })
        .filter_map(|path| {
            match probe::check(&path).map_or_else(
                |reason| {
                    Err(PluginError::Load {
                        path: path.clone(),
                        reason,
                    })
                },
                |()| open(&path),
            ) {
                Err(PluginError::Load { reason, .. }) if reason.contains("not a physrc plugin") => {
                    None
                }
                other => Some(other),
            }
        })
        .collect()
}

/// Resolve a component named by path (see [`looks_like_path`]) or by id.
pub fn resolve(search: &SearchPath, name: &str) -> Result<Component, PluginError> {
    if looks_like_path(name) {
        let library = open(Path::new(name))?;
        let components = library.components();
        return match components.len() {
            1 => Ok(components.into_iter().next().expect("one component")),
            _ => Err(PluginError::Ambiguous {
                path: library.path().to_path_buf(),
                ids: components.iter().map(|c| c.id().to_string()).collect(),
            }),
        };
    }
    // Every library is scanned, so an id offered twice is caught.
    let mut found = Vec::new();
    let mut hit: Option<Component> = None;
    for library in discover(search).into_iter().flatten() {
        for c in library.components() {
            if c.id() != name {
                found.push(c.id().to_string());
            } else if let Some(first) = &hit {
                return Err(PluginError::Duplicate {
                    id: name.to_string(),
                    first: first.library().path().to_path_buf(),
                    second: library.path().to_path_buf(),
                });
            } else {
                hit = Some(c);
            }
        }
    }
    if let Some(c) = hit {
        return Ok(c);
    }
    found.sort();
    found.dedup();
    Err(PluginError::NotFound {
        name: name.to_string(),
        searched: search
            .dirs
            .iter()
            .map(|d| d.display().to_string())
            .collect::<Vec<_>>()
            .join(":"),
        found: if found.is_empty() {
            "none".into()
        } else {
            found.join(", ")
        },
    })
}

/// Every component of a library given by path, or the one component with
/// the given id.
pub fn resolve_all(search: &SearchPath, name: &str) -> Result<Vec<Component>, PluginError> {
    if looks_like_path(name) {
        Ok(open(Path::new(name))?.components())
    } else {
        resolve(search, name).map(|c| vec![c])
    }
}
