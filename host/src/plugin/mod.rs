//! Loading and calling physrc plugin libraries. Everything the host does
//! through the C ABI lives below this module; the rest of the host sees
//! safe types. Which file a name means (a library, an FMU) is decided above
//! this module, in `catalog`.

mod instance;
mod library;
pub mod probe;
pub mod setting;

pub use instance::{CallError, CallResult, Instance};
pub use library::{Component, Library};
pub use physrc_abi_host::{parse_address, ComponentDesc, Dimension, LengthFrom, Start, VarDesc};

use std::path::{Path, PathBuf};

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
}
