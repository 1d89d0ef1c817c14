//! The physrc plugin library an FMU carries in `resources/`, loaded and
//! checked by `physrc_abi_host` as the host loads any plugin, and the
//! exported component's variable table as the adapter needs it.

use physrc_abi::ffi;
use physrc_abi::{Causality, VarType};
use physrc_abi_host::Loaded;
use std::path::Path;

/// One variable of the component, as the adapter needs it.
pub struct Var {
    pub value_ref: u32,
    pub f64: bool,
    pub length: usize,
    /// Which states may set it (see sequence.rs).
    pub causality: Causality,
    /// ABI 1.1: a structural parameter (exported as an FMI 3.0 UInt64).
    pub structural: bool,
}

/// ABI 1.1: array `array` holds `factor` elements per unit of parameter `by`.
pub struct Sizing {
    pub array: u32,
    pub by: u32,
    pub factor: usize,
}

/// The loaded library and the exported component of it.
pub struct Plugin {
    /// The component's checked table, and its own pointer for `instantiate`.
    pub table: ffi::physrc_component_t,
    pub ptr: *const ffi::physrc_component_t,
    pub vars: Vec<Var>,
    pub sizing: Vec<Sizing>,
    _library: Loaded,
}

impl Plugin {
    pub fn open(path: &Path, id: &str) -> Result<Plugin, String> {
        let fail = |e: String| format!("{}: {e}", path.display());
        let library = physrc_abi_host::load(path).map_err(|e| fail(e.to_string()))?;
        let Some(component) = library.components.iter().find(|c| c.desc.id == id) else {
            return Err(fail(format!("no component '{id}'")));
        };
        let desc = &component.desc;
        let sizing = desc
            .dimensions
            .iter()
            .map(|d| Sizing {
                array: d.value_ref,
                by: d.length_ref,
                factor: d.factor as usize,
            })
            .collect();
        let vars = desc
            .variables
            .iter()
            .map(|v| Var {
                value_ref: v.value_ref,
                f64: v.var_type == VarType::F64,
                length: v.length,
                causality: v.causality,
                structural: v.range.is_some(),
            })
            .collect();
        Ok(Plugin {
            table: component.table,
            ptr: component.ptr,
            vars,
            sizing,
            _library: library,
        })
    }
}
