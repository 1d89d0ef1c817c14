//! Finding, loading and calling plugins. Everything the host does through
//! the C ABI lives below this module; the rest of the host sees safe types.

mod descriptor;
mod instance;
mod library;
pub mod probe;

pub use descriptor::{parse_address, ComponentDesc, Dimension, LengthFrom, Start, VarDesc};
pub use instance::{CallError, CallResult, Instance};
pub(crate) use library::explain_load_error;
pub use library::{Component, Library};

use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Why a plugin could not be found or loaded.
#[derive(Debug, thiserror::Error)]
pub enum PluginError {
    #[error("cannot load plugin {}: {reason}", path.display())]
    Load { path: PathBuf, reason: String },
    #[error(
        "plugin {} was built for physrc ABI {found}, this host speaks ABI {expected}.x: rebuild the plugin against interfaces/include/physrc.h",
        path.display()
    )]
    AbiMismatch {
        path: PathBuf,
        found: String,
        expected: u32,
    },
    #[error("no plugin with a component '{name}' on the search path ({searched}); found: {found}")]
    NotFound {
        name: String,
        searched: String,
        found: String,
    },
    #[error("plugin library {} holds {} components ({}); name one by id", path.display(), ids.len(), ids.join(", "))]
    Ambiguous { path: PathBuf, ids: Vec<String> },
    #[error("two plugins on the search path have a component '{id}': {} and {}; remove one or name it by path", first.display(), second.display())]
    Duplicate {
        id: String,
        first: PathBuf,
        second: PathBuf,
    },
}

/// File name suffix of shared libraries on this platform.
pub const LIBRARY_SUFFIX: &str = std::env::consts::DLL_SUFFIX;

/// The folders where plugins are looked up by id, in priority order.
#[derive(Debug, Clone, Default)]
pub struct SearchPath {
    pub dirs: Vec<PathBuf>,
}

impl SearchPath {
    /// The standard search path: `extra` first (a scenario's folder), then
    /// every entry of `PHYSRC_PLUGIN_PATH`, then the folder of the running
    /// `physrc` binary.
    pub fn standard(extra: Option<&Path>) -> SearchPath {
        let mut dirs = Vec::new();
        if let Some(dir) = extra {
            dirs.push(dir.to_path_buf());
        }
        if let Some(var) = std::env::var_os("PHYSRC_PLUGIN_PATH") {
            dirs.extend(std::env::split_paths(&var).filter(|p| !p.as_os_str().is_empty()));
        }
        if let Some(dir) = std::env::current_exe()
            .ok()
            .and_then(|p| p.parent().map(Path::to_path_buf))
        {
            dirs.push(dir);
        }
        let mut unique: Vec<PathBuf> = Vec::new();
        for d in dirs {
            if !unique.contains(&d) {
                unique.push(d);
            }
        }
        SearchPath { dirs: unique }
    }

    /// Every shared library in the search folders, in priority order.
    pub fn candidates(&self) -> Vec<PathBuf> {
        let mut out = Vec::new();
        for dir in &self.dirs {
            let Ok(entries) = std::fs::read_dir(dir) else {
                continue;
            };
            let mut files: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file() && p.to_string_lossy().ends_with(LIBRARY_SUFFIX))
                .collect();
            files.sort();
            out.extend(files);
        }
        out
    }

    /// Load every plugin on the path. Files that are not physrc plugins are
    /// skipped; broken plugins are returned as errors so `list` can show them.
    /// Each library is probed in a child process first (see [`probe`]), so
    /// one that crashes while loading is an error here, not our crash.
    pub fn discover(&self) -> Vec<Result<Arc<Library>, PluginError>> {
        let mut seen: Vec<PathBuf> = Vec::new();
        self.candidates()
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
                    |()| Library::open(&path),
                ) {
                    Err(PluginError::Load { reason, .. })
                        if reason.contains("not a physrc plugin") =>
                    {
                        None
                    }
                    other => Some(other),
                }
            })
            .collect()
    }

    /// Resolve a plugin named by path (contains a path separator or ends in
    /// the library suffix) or by component id.
    pub fn resolve(&self, name: &str) -> Result<Component, PluginError> {
        if looks_like_path(name) {
            let library = Library::open(Path::new(name))?;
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
        for library in self.discover().into_iter().flatten() {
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
            searched: self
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

    /// Resolve every component of a library given by path, or the one
    /// component with the given id.
    pub fn resolve_all(&self, name: &str) -> Result<Vec<Component>, PluginError> {
        if looks_like_path(name) {
            Ok(Library::open(Path::new(name))?.components())
        } else {
            self.resolve(name).map(|c| vec![c])
        }
    }
}

pub fn looks_like_path(name: &str) -> bool {
    name.contains(std::path::MAIN_SEPARATOR)
        || name.contains('/')
        || name.ends_with(LIBRARY_SUFFIX)
        || crate::fmi::is_fmu(Path::new(name))
}
