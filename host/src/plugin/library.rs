//! A loaded plugin library as the host keeps it: the checks of
//! `physrc_abi_host::load` (entry symbol, version, struct sizes, tables,
//! descriptors) turned into [`PluginError`]s, and the components, which
//! keep the library mapped as long as any [`Component`] or instance made
//! from it lives. Tables built in the host (the FMU import) are kept the
//! same way.

use super::PluginError;
use physrc_abi::ffi;
use physrc_abi_host::{ComponentDesc, LoadError, Table};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A loaded plugin library.
pub struct Library {
    path: PathBuf,
    abi_version: ffi::physrc_version_t,
    components: Vec<Table>,
    // Dropped last: the tables above point into it.
    _lib: Keep,
}

/// What keeps the component tables alive: the loaded library, or the host
/// memory of an in-process table (the FMU import shim).
#[allow(dead_code)]
enum Keep {
    Loaded(libloading::Library),
    InProcess(Box<dyn std::any::Any + Send + Sync>),
}

// SAFETY: the ABI requires entry, factory and descriptors to be immutable
// and callable from any thread; instances carry their own serialization.
unsafe impl Send for Library {}
unsafe impl Sync for Library {}

/// One component of a loaded library. Cheap to clone; keeps the library alive.
#[derive(Clone)]
pub struct Component {
    library: Arc<Library>,
    index: usize,
    /// The descriptor at chosen structural parameter values (ABI 1.1), if
    /// any were chosen; otherwise the library's own, at start values.
    resolved: Option<Arc<ComponentDesc>>,
}

impl Library {
    /// Load the physrc plugin library at `path` and read its components.
    /// Each call loads anew; `catalog::open` keeps one per file.
    pub fn open(path: &Path) -> Result<Arc<Library>, PluginError> {
        let fail = |reason: String| PluginError::Load {
            path: path.to_path_buf(),
            reason,
        };
        // dlopen searches the system library path for a bare file name;
        // the user meant the file in the current folder.
        let local;
        let load_path = if path.parent() == Some(Path::new("")) {
            local = Path::new(".").join(path);
            &local
        } else {
            path
        };
        // dlopen would block for ever on a FIFO; a missing file keeps
        // dlopen's own message.
        if load_path.exists() {
            crate::files::check_regular(load_path).map_err(|e| fail(e.to_string()))?;
        }
        let loaded = physrc_abi_host::load(load_path).map_err(|e| match e {
            LoadError::AbiMismatch(version) => PluginError::AbiMismatch {
                path: path.to_path_buf(),
                found: format!("{}.{}.{}", version.major, version.minor, version.patch),
                expected: ffi::PHYSRC_ABI_MAJOR,
            },
            other => fail(other.to_string()),
        })?;
        Ok(Arc::new(Library {
            path: path.to_path_buf(),
            abi_version: loaded.version,
            components: loaded.components,
            _lib: Keep::Loaded(loaded.library),
        }))
    }

    /// A library whose component tables live in host memory owned by `keep`.
    pub(crate) fn in_process(
        path: &Path,
        components: Vec<(ComponentDesc, *const ffi::physrc_component_t)>,
        keep: Box<dyn std::any::Any + Send + Sync>,
    ) -> Arc<Library> {
        Arc::new(Library {
            path: path.to_path_buf(),
            abi_version: ffi::physrc_version_t {
                major: ffi::PHYSRC_ABI_MAJOR,
                minor: ffi::PHYSRC_ABI_MINOR,
                patch: ffi::PHYSRC_ABI_PATCH,
            },
            components: components
                .into_iter()
                // SAFETY: the caller's tables are complete host-built structs.
                .map(|(desc, ptr)| Table {
                    ptr,
                    table: unsafe { *ptr },
                    desc,
                })
                .collect(),
            _lib: Keep::InProcess(keep),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn abi_version(&self) -> (u32, u32, u32) {
        (
            self.abi_version.major,
            self.abi_version.minor,
            self.abi_version.patch,
        )
    }

    /// All components of the library.
    pub fn components(self: &Arc<Self>) -> Vec<Component> {
        (0..self.components.len())
            .map(|index| Component {
                library: Arc::clone(self),
                index,
                resolved: None,
            })
            .collect()
    }
}

impl Component {
    /// The descriptor, with every array at its resolved length.
    pub fn desc(&self) -> &ComponentDesc {
        match &self.resolved {
            Some(desc) => desc,
            None => &self.library.components[self.index].desc,
        }
    }

    /// This component with its structural parameters at `values` (value
    /// reference, value): `desc()` then gives the lengths an instance has
    /// once those values are set. Out-of-range values are an error.
    pub fn with_structure(&self, values: &[(u32, i64)]) -> Result<Component, String> {
        let base = &self.library.components[self.index].desc;
        let relevant: Vec<(u32, i64)> = values
            .iter()
            .copied()
            .filter(|(vr, _)| base.structural().any(|v| v.value_ref == *vr))
            .collect();
        let mut out = self.clone();
        out.resolved = if relevant.is_empty() {
            None
        } else {
            Some(Arc::new(base.with_structure(&relevant)?))
        };
        Ok(out)
    }

    pub fn id(&self) -> &str {
        &self.desc().id
    }

    pub fn library(&self) -> &Arc<Library> {
        &self.library
    }

    /// The raw function table; valid while `self` lives.
    pub(crate) fn raw(&self) -> &ffi::physrc_component_t {
        // A copy made at load; its pointers point into the library, which
        // `self` keeps loaded.
        &self.library.components[self.index].table
    }

    pub(crate) fn raw_ptr(&self) -> *const ffi::physrc_component_t {
        self.library.components[self.index].ptr
    }
}

impl std::fmt::Debug for Component {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Component({} from {})",
            self.id(),
            self.library.path.display()
        )
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_library_for_another_architecture_is_named_as_such() {
        let dir = std::env::temp_dir().join(format!("physrc-elf-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("libother.so");
        let mut elf = vec![0u8; 64];
        elf[..4].copy_from_slice(b"\x7fELF");
        elf[4] = 2;
        elf[5] = 1;
        let other: u16 = if std::env::consts::ARCH == "aarch64" {
            62
        } else {
            183
        };
        elf[18..20].copy_from_slice(&other.to_le_bytes());
        std::fs::write(&file, &elf).unwrap();
        let e = match super::Library::open(&file) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("a foreign ELF file loaded"),
        };
        assert!(e.contains("for another architecture"), "{e}");
        assert!(e.contains(&format!("ELF machine {other}")), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
