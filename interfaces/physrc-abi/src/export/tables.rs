//! The static C tables of one exported component (descriptor, variable and
//! dimension tables, function table), built once from [`ComponentInfo`];
//! the descriptor's layout is `c_descriptor`'s, shared with the host's
//! FMU import shim.

use super::{access, calls, snapshot, Exported};
pub(super) use crate::c_descriptor::c_string;
use crate::c_descriptor::{CDescriptor, Entry, Header, Starts};
use crate::component::{ComponentInfo, Variable};
use crate::ffi;
use crate::types::VarType;
use crate::values::Layout;
use std::ffi::CString;
use std::sync::Arc;

/// The static tables of one exported component. Lives in a `OnceLock` in the
/// plugin crate (one per component type) for as long as the library is loaded.
pub struct Built {
    component: ffi::physrc_component_t,
    /// What `component.descriptor` points to.
    _tables: CDescriptor,
    /// The variable list as declared, to lay out other structural values.
    pub(super) variables: Vec<Variable>,
    /// The layout at the structural parameters' start values.
    pub(super) layout: Arc<Layout>,
    pub(super) id: CString,
}

// SAFETY: every pointer in `Built` points into heap data owned by `Built`
// itself (`_tables`, `id`), which is never mutated after construction.
unsafe impl Send for Built {}
unsafe impl Sync for Built {}

impl Built {
    pub fn new<C: Exported>() -> Built {
        let info: ComponentInfo = C::info();
        let layout = Arc::new(Layout::new(&info.variables));
        let mut capabilities = 0;
        if C::supports_state() {
            capabilities |= ffi::PHYSRC_CAP_STATE;
        }
        if info.deterministic {
            capabilities |= ffi::PHYSRC_CAP_DETERMINISTIC;
        }
        let entries = info
            .variables
            .iter()
            .zip(layout.slots())
            .map(|(v, slot)| Entry {
                name: &v.name,
                value_ref: v.value_ref,
                causality: v.causality,
                length: slot.len,
                start: match v.var_type {
                    VarType::F64 => Starts::F64(layout.start_f64(slot)),
                    VarType::I64 => Starts::I64(layout.start_i64(slot)),
                },
                unit: &v.unit,
                description: &v.description,
            });
        let header = Header {
            id: &info.id,
            name: &info.name,
            version: &info.version,
            description: &info.description,
            role: info.role,
            capabilities,
        };
        let tables = CDescriptor::new(header, entries, dimension_table(&info.variables));
        let state = C::supports_state();
        let component = ffi::physrc_component_t {
            struct_size: size_of::<ffi::physrc_component_t>() as u32,
            descriptor: tables.descriptor(),
            instantiate: Some(calls::instantiate::<C>),
            free_instance: Some(calls::free_instance::<C>),
            set_f64: Some(access::set::<C, f64>),
            get_f64: Some(access::get::<C, f64>),
            set_i64: Some(access::set::<C, i64>),
            get_i64: Some(access::get::<C, i64>),
            enter_initialization: Some(calls::enter_initialization::<C>),
            exit_initialization: Some(calls::exit_initialization::<C>),
            do_step: Some(calls::do_step::<C>),
            terminate: Some(calls::terminate::<C>),
            reset: Some(calls::reset::<C>),
            state_size: state.then_some(snapshot::state_size::<C> as _),
            get_state: state.then_some(snapshot::get_state::<C> as _),
            set_state: state.then_some(snapshot::set_state::<C> as _),
            last_error: Some(calls::last_error::<C>),
            terminate_requested: None,
        };
        Built {
            component,
            _tables: tables,
            id: c_string(&info.id),
            variables: info.variables,
            layout,
        }
    }

    pub fn component(&self) -> *const ffi::physrc_component_t {
        &self.component
    }
}

/// One dimension entry per sized array. A `sized_by` naming a parameter
/// that is not structural gets the range 0..=0, which the host's checker
/// reports as the plugin bug it is.
fn dimension_table(vars: &[Variable]) -> Vec<ffi::physrc_dimension_t> {
    vars.iter()
        .filter_map(|v| {
            let param = v.length_from?;
            let (min, max) = vars
                .iter()
                .find(|p| p.value_ref == param)
                .and_then(|p| p.range)
                .unwrap_or((0, 0));
            Some(ffi::physrc_dimension_t {
                value_ref: v.value_ref,
                length_ref: param,
                factor: v.len() as u32,
                reserved: 0,
                min,
                max,
            })
        })
        .collect()
}
