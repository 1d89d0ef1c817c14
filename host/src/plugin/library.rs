//! Loading a plugin library: open it with RTLD_NOW, resolve the entry
//! symbol, check the ABI version and struct sizes, and copy out the
//! component descriptors. The library stays mapped as long as any
//! [`Component`] or instance made from it lives.

use super::descriptor::{read_descriptor, ComponentDesc};
use super::PluginError;
use physrc_abi::ffi;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A loaded plugin library.
pub struct Library {
    path: PathBuf,
    abi_version: ffi::physrc_version_t,
    /// Each component's descriptor, its own table pointer (handed back to
    /// `instantiate`) and a copy of the table holding only the fields its
    /// `struct_size` covers (later minor versions' fields read as absent).
    components: Vec<(
        ComponentDesc,
        *const ffi::physrc_component_t,
        Box<ffi::physrc_component_t>,
    )>,
    // Dropped last: the pointers above point into it.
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

/// The ELF machine code of this build's target, where known.
fn host_machine() -> Option<u16> {
    match std::env::consts::ARCH {
        "x86_64" => Some(62),
        "x86" => Some(3),
        "aarch64" => Some(183),
        "arm" => Some(40),
        "riscv64" => Some(243),
        "powerpc64" => Some(21),
        "s390x" => Some(22),
        _ => None,
    }
}

/// A loader's error, made clear when the file is an ELF library of another
/// architecture or word size (the loader may only say "No such file or
/// directory" or "wrong ELF class").
pub(crate) fn explain_load_error(path: &Path, error: String) -> String {
    let mut head = [0u8; 20];
    let read =
        std::fs::File::open(path).and_then(|mut f| std::io::Read::read_exact(&mut f, &mut head));
    if read.is_err() || head[..4] != *b"\x7fELF" {
        return error;
    }
    let bits = match head[4] {
        1 => 32,
        2 => 64,
        _ => return error,
    };
    let machine = if head[5] == 2 {
        u16::from_be_bytes([head[18], head[19]])
    } else {
        u16::from_le_bytes([head[18], head[19]])
    };
    let host_bits = if cfg!(target_pointer_width = "64") {
        64
    } else {
        32
    };
    match host_machine() {
        Some(host) if host != machine || bits != host_bits => format!(
            "{} is a {bits}-bit library for another architecture (ELF machine {machine}; this \
             physrc is {}, ELF machine {host}): {error}",
            path.display(),
            std::env::consts::ARCH
        ),
        _ => error,
    }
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
        #[cfg(unix)]
        let lib: libloading::Library = {
            use libloading::os::unix::{Library as UnixLibrary, RTLD_LOCAL, RTLD_NOW};
            // SAFETY: loading runs the library's initializers; plugins are
            // trusted code by definition.
            unsafe { UnixLibrary::open(Some(load_path), RTLD_NOW | RTLD_LOCAL) }
                .map_err(|e| fail(explain_load_error(load_path, e.to_string())))?
                .into()
        };
        #[cfg(not(unix))]
        let lib =
            unsafe { libloading::Library::new(load_path) }.map_err(|e| fail(e.to_string()))?;

        // SAFETY: the symbol's type is fixed by the ABI.
        let get_entry: ffi::physrc_get_entry_fn = unsafe {
            *lib.get::<ffi::physrc_get_entry_fn>(ffi::PHYSRC_ENTRY_SYMBOL)
                .map_err(|_| fail("no 'physrc_get_entry' symbol: not a physrc plugin".into()))?
        };
        // SAFETY: see the header: returns a static entry or NULL.
        let entry = unsafe { get_entry() };
        if entry.is_null() {
            return Err(fail("physrc_get_entry returned NULL".into()));
        }
        // Read the version before trusting the rest of the struct's layout.
        let entry_size = unsafe { (*entry).struct_size } as usize;
        if entry_size < size_of::<u32>() + size_of::<ffi::physrc_version_t>() {
            return Err(fail(format!(
                "entry struct_size {entry_size} is too small to hold a version"
            )));
        }
        let version = unsafe { (*entry).abi_version };
        if version.major != ffi::PHYSRC_ABI_MAJOR {
            return Err(PluginError::AbiMismatch {
                path: path.to_path_buf(),
                found: format!("{}.{}.{}", version.major, version.minor, version.patch),
                expected: ffi::PHYSRC_ABI_MAJOR,
            });
        }
        if entry_size < size_of::<ffi::physrc_entry_t>() {
            return Err(fail(format!(
                "entry struct_size is {entry_size}, ABI {} needs at least {}",
                ffi::PHYSRC_ABI_MAJOR,
                size_of::<ffi::physrc_entry_t>()
            )));
        }
        let entry = unsafe { &*entry };
        let (Some(count), Some(get)) = (entry.component_count, entry.component) else {
            return Err(fail("entry has a NULL factory function".into()));
        };
        let mut components = Vec::new();
        for i in 0..count() {
            let c = get(i);
            if c.is_null() {
                return Err(fail(format!("component {i} of {} is NULL", count())));
            }
            let size = unsafe { (*c).struct_size } as usize;
            if size < ffi::PHYSRC_COMPONENT_SIZE_1_0 {
                return Err(fail(format!(
                    "component {i}: struct_size is {size}, ABI 1 needs at least {}",
                    ffi::PHYSRC_COMPONENT_SIZE_1_0
                )));
            }
            let desc = unsafe { read_descriptor((*c).descriptor) }
                .map_err(|e| fail(format!("component {i}: {e}")))?;
            let table = unsafe { copy_table(c, size) };
            let table = &table;
            let missing = [
                ("instantiate", table.instantiate.is_none()),
                ("free_instance", table.free_instance.is_none()),
                ("set_f64", table.set_f64.is_none()),
                ("get_f64", table.get_f64.is_none()),
                ("set_i64", table.set_i64.is_none()),
                ("get_i64", table.get_i64.is_none()),
                ("enter_initialization", table.enter_initialization.is_none()),
                ("exit_initialization", table.exit_initialization.is_none()),
                ("do_step", table.do_step.is_none()),
                ("terminate", table.terminate.is_none()),
                ("reset", table.reset.is_none()),
                ("last_error", table.last_error.is_none()),
            ];
            if let Some((name, _)) = missing.iter().find(|(_, m)| *m) {
                return Err(fail(format!(
                    "component '{}': required function '{name}' is NULL",
                    desc.id
                )));
            }
            if desc.supports_state()
                && (table.state_size.is_none()
                    || table.get_state.is_none()
                    || table.set_state.is_none())
            {
                return Err(fail(format!(
                    "component '{}' advertises state snapshots but a state function is NULL",
                    desc.id
                )));
            }
            components.push((desc, c, Box::new(*table)));
        }
        Ok(Arc::new(Library {
            path: path.to_path_buf(),
            abi_version: version,
            components,
            _lib: Keep::Loaded(lib),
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
                .map(|(desc, c)| (desc, c, Box::new(unsafe { *c })))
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
            None => &self.library.components[self.index].0,
        }
    }

    /// This component with its structural parameters at `values` (value
    /// reference, value): `desc()` then gives the lengths an instance has
    /// once those values are set. Out-of-range values are an error.
    pub fn with_structure(&self, values: &[(u32, i64)]) -> Result<Component, String> {
        let base = &self.library.components[self.index].0;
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
        &self.library.components[self.index].2
    }

    pub(crate) fn raw_ptr(&self) -> *const ffi::physrc_component_t {
        self.library.components[self.index].1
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

/// The component table at `c`, of which the plugin provides `size` bytes:
/// fields a later minor version appended read as absent (NULL) when the
/// plugin's table ends before them (see docs/architecture.md, versioning).
///
/// # Safety
/// `c` points to at least `size` readable bytes, `size` ≥ the 1.0 size.
unsafe fn copy_table(c: *const ffi::physrc_component_t, size: usize) -> ffi::physrc_component_t {
    let mut table = std::mem::MaybeUninit::<ffi::physrc_component_t>::zeroed();
    let n = size.min(size_of::<ffi::physrc_component_t>());
    std::ptr::copy_nonoverlapping(c as *const u8, table.as_mut_ptr() as *mut u8, n);
    // SAFETY: every field is an integer, a pointer or an Option of a
    // function pointer, for which all-zero bytes are valid (0, NULL, None).
    table.assume_init()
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
