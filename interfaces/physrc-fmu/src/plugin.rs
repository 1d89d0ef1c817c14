//! Loading the physrc plugin library an FMU carries in `resources/` and
//! finding its component and variable table.

use physrc_abi::ffi;
use std::ffi::CStr;
use std::path::Path;

/// One variable of the component, as the adapter needs it.
pub struct Var {
    pub value_ref: u32,
    pub f64: bool,
    pub length: usize,
    /// `PHYSRC_CAUSALITY_*`: which states may set it (see sequence.rs).
    pub causality: i32,
    /// ABI 1.1: a structural parameter (exported as an FMI 3.0 UInt64).
    pub structural: bool,
}

/// ABI 1.1: array `array` holds `factor` elements per unit of parameter `by`.
pub struct Sizing {
    pub array: u32,
    pub by: u32,
    pub factor: usize,
}

/// The loaded library and the component's function table.
pub struct Plugin {
    pub table: &'static ffi::physrc_component_t,
    pub vars: Vec<Var>,
    pub sizing: Vec<Sizing>,
    _lib: libloading::Library,
}

impl Plugin {
    pub fn open(path: &Path, id: &str) -> Result<Plugin, String> {
        let fail = |e: String| format!("{}: {e}", path.display());
        #[cfg(unix)]
        let lib: libloading::Library = {
            use libloading::os::unix::{Library as UnixLibrary, RTLD_LOCAL, RTLD_NOW};
            // SAFETY: the FMU's own plugin library.
            unsafe { UnixLibrary::open(Some(path), RTLD_NOW | RTLD_LOCAL) }
                .map_err(|e| fail(e.to_string()))?
                .into()
        };
        #[cfg(not(unix))]
        let lib = unsafe { libloading::Library::new(path) }.map_err(|e| fail(e.to_string()))?;
        // SAFETY: the symbol's type is fixed by the physrc ABI.
        let get_entry: ffi::physrc_get_entry_fn = unsafe {
            *lib.get::<ffi::physrc_get_entry_fn>(ffi::PHYSRC_ENTRY_SYMBOL)
                .map_err(|_| fail("not a physrc plugin".into()))?
        };
        // SAFETY: a static entry or NULL (see physrc.h).
        let entry = unsafe { get_entry().as_ref() }.ok_or_else(|| fail("NULL entry".into()))?;
        if entry.abi_version.major != ffi::PHYSRC_ABI_MAJOR {
            return Err(fail(format!(
                "built for physrc ABI {}",
                entry.abi_version.major
            )));
        }
        let (Some(count), Some(get)) = (entry.component_count, entry.component) else {
            return Err(fail("NULL factory".into()));
        };
        for i in 0..count() {
            // SAFETY: static tables owned by the library, which `Plugin` keeps loaded.
            let Some(table) = (unsafe { get(i).as_ref::<'static>() }) else {
                continue;
            };
            let Some(desc) = (unsafe { table.descriptor.as_ref() }) else {
                continue;
            };
            if desc.id.is_null() || unsafe { CStr::from_ptr(desc.id) }.to_bytes() != id.as_bytes() {
                continue;
            }
            let required = [
                table.instantiate.is_some(),
                table.free_instance.is_some(),
                table.set_f64.is_some(),
                table.get_f64.is_some(),
                table.set_i64.is_some(),
                table.get_i64.is_some(),
                table.enter_initialization.is_some(),
                table.exit_initialization.is_some(),
                table.do_step.is_some(),
                table.terminate.is_some(),
                table.reset.is_some(),
            ];
            if required.contains(&false) {
                return Err(fail(format!("component '{id}' lacks a required function")));
            }
            // The 1.1 dimension table, when the descriptor is long enough to hold it.
            let sizing: Vec<Sizing> = if desc.struct_size as usize
                >= size_of::<ffi::physrc_descriptor_t>()
                && !desc.dimensions.is_null()
            {
                (0..desc.dimension_count as usize)
                    .map(|k| {
                        // SAFETY: dimension_count entries (see physrc.h).
                        let d = unsafe { &*desc.dimensions.add(k) };
                        Sizing {
                            array: d.value_ref,
                            by: d.length_ref,
                            factor: d.factor as usize,
                        }
                    })
                    .collect()
            } else {
                Vec::new()
            };
            let vars = (0..desc.variable_count as usize)
                .map(|k| {
                    // SAFETY: variable_count entries (see physrc.h).
                    let v = unsafe { &*desc.variables.add(k) };
                    Var {
                        value_ref: v.value_ref,
                        f64: v.type_ == ffi::PHYSRC_TYPE_F64,
                        length: v.length as usize,
                        causality: v.causality,
                        structural: sizing.iter().any(|d| d.by == v.value_ref),
                    }
                })
                .collect();
            return Ok(Plugin {
                table,
                vars,
                sizing,
                _lib: lib,
            });
        }
        Err(fail(format!("no component '{id}'")))
    }
}
