//! The import shim: a physrc component function table implemented in the
//! host over an FMU's co-simulation functions. The rest of the host loads an
//! FMU as an ordinary physrc library and drives it through the same C ABI
//! calls as any plugin, so no experiment code knows about FMI.
//!
//! The shim keeps the physrc lifecycle rules (legal states, value
//! references, lengths, finite inputs, `h > 0`) itself, so a foreign FMU
//! sees only legal FMI call sequences.

mod entry;
mod instance;
mod sink;
mod values;

use super::binary::Binary;
use super::model::{Kind, ModelDescription};
use crate::plugin::VarDesc;
use entry::*;
use physrc_abi::ffi;
use std::collections::HashMap;
use std::ffi::CString;
use std::sync::Arc;

/// One physrc variable over one FMI variable (FMI 3.0, arrays included) or
/// over `name[0]`…`name[n-1]` scalars (FMI 2.0).
pub struct ShimVar {
    pub desc: VarDesc,
    pub fmi_vrs: Vec<u32>,
    pub kind: Kind,
    /// An FMI 2.0 Int64 exported by physrc as two Integers per element
    /// (`physrc_abi::int64_pair`): `fmi_vrs` holds hi, lo for each element.
    pub int64_pair: bool,
    /// Whether the model description gives start values; without them the
    /// FMU calculates the value during initialization and the table's zeros
    /// are placeholders.
    pub declared_start: bool,
}

/// Everything instances of one imported FMU share.
pub struct Shared {
    pub file: String,
    pub md: ModelDescription,
    pub binary: Binary,
    /// `resourcePath` (FMI 3.0) or `fmuResourceLocation` URI (FMI 2.0).
    pub resources: CString,
    pub token: CString,
    pub vars: Vec<ShimVar>,
    pub(super) by_vr: HashMap<u32, usize>,
}

impl Shared {
    pub fn new(
        file: String,
        md: ModelDescription,
        binary: Binary,
        resources: CString,
        vars: Vec<ShimVar>,
    ) -> Shared {
        let by_vr = vars
            .iter()
            .enumerate()
            .map(|(i, v)| (v.desc.value_ref, i))
            .collect();
        Shared {
            token: CString::new(md.token.replace('\0', "")).expect("NULs removed"),
            file,
            md,
            binary,
            resources,
            vars,
            by_vr,
        }
    }
}

/// The function table handed to the host, with the FMU it reaches.
/// `table` comes first so the host's component pointer leads back here.
#[repr(C)]
pub struct ShimComponent {
    table: ffi::physrc_component_t,
    shared: Arc<Shared>,
    _descriptor: physrc_abi::c_descriptor::CDescriptor,
}

// SAFETY: the table is immutable after construction and its functions may
// be called from any thread (instances are serialized by the host); the FMU
// binary's functions are shared the same way.
unsafe impl Send for ShimComponent {}
unsafe impl Sync for ShimComponent {}

impl ShimComponent {
    pub fn new(shared: Arc<Shared>, desc: &crate::plugin::ComponentDesc) -> Box<ShimComponent> {
        let raw = super::table::raw_descriptor(desc);
        Box::new(ShimComponent {
            table: ffi::physrc_component_t {
                struct_size: size_of::<ffi::physrc_component_t>() as u32,
                descriptor: raw.descriptor(),
                instantiate: Some(instantiate),
                free_instance: Some(free_instance),
                set_f64: Some(set_f64),
                get_f64: Some(get_f64),
                set_i64: Some(set_i64),
                get_i64: Some(get_i64),
                enter_initialization: Some(enter_initialization),
                exit_initialization: Some(exit_initialization),
                do_step: Some(do_step),
                terminate: Some(terminate),
                reset: Some(reset),
                state_size: Some(state_size),
                get_state: Some(get_state),
                set_state: Some(set_state),
                last_error: Some(last_error),
                terminate_requested: Some(terminate_requested),
            },
            shared,
            _descriptor: raw,
        })
    }

    pub fn table(&self) -> *const ffi::physrc_component_t {
        &self.table
    }
}
