//! The C descriptor of an imported FMU: the physrc variable table laid out
//! as `physrc_descriptor_t` (by `physrc_abi::c_descriptor`, the export
//! layer's writer), so the shim is a complete physrc component (the
//! conformance checker reads the raw table too).

use crate::plugin::{ComponentDesc, Start};
use physrc_abi::c_descriptor::{CDescriptor, Entry, Header, Starts};

/// `desc` as C tables. An imported FMU has no dimension table: its
/// lengths are fixed by the model description.
pub fn raw_descriptor(desc: &ComponentDesc) -> CDescriptor {
    let header = Header {
        id: &desc.id,
        name: &desc.name,
        version: &desc.version,
        description: &desc.description,
        role: desc.role,
        capabilities: desc.capabilities,
    };
    let entries = desc.variables.iter().map(|v| Entry {
        name: &v.name,
        value_ref: v.value_ref,
        causality: v.causality,
        length: v.length,
        start: match &v.start {
            Start::F64(s) => Starts::F64(s),
            Start::I64(s) => Starts::I64(s),
        },
        unit: &v.unit,
        description: &v.description,
    });
    CDescriptor::new(header, entries, Vec::new())
}
