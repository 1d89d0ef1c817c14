//! Loading a plugin library: open it with RTLD_NOW, resolve the one entry
//! symbol, check the ABI version and struct sizes, and read every
//! component's function table and descriptor. Whatever loads it (the host,
//! the FMU adapter) applies the same checks, so a library is a plugin or
//! not the same way everywhere.

use crate::descriptor::{read_descriptor, ComponentDesc};
use physrc_abi::ffi;
use std::path::Path;

/// Why a library is not a loadable physrc plugin.
#[derive(Debug, Clone)]
pub enum LoadError {
    /// The loader refused the file (its message, explained for a library
    /// of another architecture).
    Open(String),
    /// The library has no `physrc_get_entry` symbol.
    NotPlugin,
    /// Built for another major version.
    AbiMismatch(ffi::physrc_version_t),
    /// The entry, a table or a descriptor breaks the header's rules.
    Invalid(String),
}

impl std::fmt::Display for LoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LoadError::Open(reason) | LoadError::Invalid(reason) => f.write_str(reason),
            LoadError::NotPlugin => {
                f.write_str("no 'physrc_get_entry' symbol: not a physrc plugin")
            }
            LoadError::AbiMismatch(v) => write!(
                f,
                "built for physrc ABI {}.{}.{}, this build speaks ABI {}.x",
                v.major,
                v.minor,
                v.patch,
                ffi::PHYSRC_ABI_MAJOR
            ),
        }
    }
}

/// One component of a loaded library.
pub struct Table {
    /// The plugin's own table, handed back to `instantiate`.
    pub ptr: *const ffi::physrc_component_t,
    /// A copy holding only the fields its `struct_size` covers (fields of
    /// later minor versions read as absent); its pointers point into the
    /// library.
    pub table: ffi::physrc_component_t,
    pub desc: ComponentDesc,
}

/// A loaded, checked library. The tables point into `library`, which is
/// declared last so it is unloaded after them.
pub struct Loaded {
    pub version: ffi::physrc_version_t,
    pub components: Vec<Table>,
    pub library: libloading::Library,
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
pub fn explain_load_error(path: &Path, error: String) -> String {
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

/// Open the library at `path` (as given: the caller decides how a bare
/// file name is meant) and check it.
pub fn load(path: &Path) -> Result<Loaded, LoadError> {
    #[cfg(unix)]
    let library: libloading::Library = {
        use libloading::os::unix::{Library as UnixLibrary, RTLD_LOCAL, RTLD_NOW};
        // SAFETY: loading runs the library's initializers; plugins are
        // trusted code by definition.
        unsafe { UnixLibrary::open(Some(path), RTLD_NOW | RTLD_LOCAL) }
            .map_err(|e| LoadError::Open(explain_load_error(path, e.to_string())))?
            .into()
    };
    #[cfg(not(unix))]
    let library =
        unsafe { libloading::Library::new(path) }.map_err(|e| LoadError::Open(e.to_string()))?;
    let invalid = LoadError::Invalid;
    // SAFETY: the symbol's type is fixed by the ABI.
    let get_entry: ffi::physrc_get_entry_fn = unsafe {
        *library
            .get::<ffi::physrc_get_entry_fn>(ffi::PHYSRC_ENTRY_SYMBOL)
            .map_err(|_| LoadError::NotPlugin)?
    };
    // SAFETY: see the header: returns a static entry or NULL.
    let entry = unsafe { get_entry() };
    if entry.is_null() {
        return Err(invalid("physrc_get_entry returned NULL".into()));
    }
    // Read the version before trusting the rest of the struct's layout.
    let entry_size = unsafe { (*entry).struct_size } as usize;
    if entry_size < size_of::<u32>() + size_of::<ffi::physrc_version_t>() {
        return Err(invalid(format!(
            "entry struct_size {entry_size} is too small to hold a version"
        )));
    }
    let version = unsafe { (*entry).abi_version };
    if version.major != ffi::PHYSRC_ABI_MAJOR {
        return Err(LoadError::AbiMismatch(version));
    }
    if entry_size < size_of::<ffi::physrc_entry_t>() {
        return Err(invalid(format!(
            "entry struct_size is {entry_size}, ABI {} needs at least {}",
            ffi::PHYSRC_ABI_MAJOR,
            size_of::<ffi::physrc_entry_t>()
        )));
    }
    let entry = unsafe { &*entry };
    let (Some(count), Some(get)) = (entry.component_count, entry.component) else {
        return Err(invalid("entry has a NULL factory function".into()));
    };
    let mut components = Vec::new();
    for i in 0..count() {
        let c = get(i);
        if c.is_null() {
            return Err(invalid(format!("component {i} of {} is NULL", count())));
        }
        let size = unsafe { (*c).struct_size } as usize;
        if size < ffi::PHYSRC_COMPONENT_SIZE_1_0 {
            return Err(invalid(format!(
                "component {i}: struct_size is {size}, ABI 1 needs at least {}",
                ffi::PHYSRC_COMPONENT_SIZE_1_0
            )));
        }
        let desc = unsafe { read_descriptor((*c).descriptor) }
            .map_err(|e| invalid(format!("component {i}: {e}")))?;
        let table = unsafe { copy_table(c, size) };
        check_table(&table, &desc).map_err(invalid)?;
        components.push(Table {
            ptr: c,
            table,
            desc,
        });
    }
    Ok(Loaded {
        version,
        components,
        library,
    })
}

/// Every function the header requires is there, and the state functions
/// when the descriptor advertises snapshots.
fn check_table(table: &ffi::physrc_component_t, desc: &ComponentDesc) -> Result<(), String> {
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
        return Err(format!(
            "component '{}': required function '{name}' is NULL",
            desc.id
        ));
    }
    if desc.supports_state()
        && (table.state_size.is_none() || table.get_state.is_none() || table.set_state.is_none())
    {
        return Err(format!(
            "component '{}' advertises state snapshots but a state function is NULL",
            desc.id
        ));
    }
    Ok(())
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
