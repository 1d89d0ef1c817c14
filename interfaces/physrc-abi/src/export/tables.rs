//! The static C tables of one exported component (descriptor, variable and
//! dimension tables, function table), built once from [`ComponentInfo`].

use super::{access, calls, snapshot, Exported};
use crate::component::{ComponentInfo, Variable};
use crate::ffi;
use crate::types::VarType;
use crate::values::Layout;
use std::ffi::{c_char, CString};
use std::ptr;
use std::sync::Arc;

/// The static tables of one exported component. Lives in a `OnceLock` in the
/// plugin crate (one per component type) for as long as the library is loaded.
pub struct Built {
    component: ffi::physrc_component_t,
    _descriptor: Box<ffi::physrc_descriptor_t>,
    _variables: Vec<ffi::physrc_variable_t>,
    _dimensions: Vec<ffi::physrc_dimension_t>,
    _strings: Vec<CString>,
    _starts_f64: Vec<Vec<f64>>,
    _starts_i64: Vec<Vec<i64>>,
    /// The variable list as declared, to lay out other structural values.
    pub(super) variables: Vec<Variable>,
    /// The layout at the structural parameters' start values.
    pub(super) layout: Arc<Layout>,
    pub(super) id: CString,
}

// SAFETY: every pointer in `Built` points into heap data owned by `Built`
// itself, which is never mutated after construction.
unsafe impl Send for Built {}
unsafe impl Sync for Built {}

/// A C string with any NUL replaced, so a plugin's text can never fail to convert.
pub(super) fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).expect("NULs were replaced")
}

impl Built {
    pub fn new<C: Exported>() -> Built {
        let info: ComponentInfo = C::info();
        let layout = Arc::new(Layout::new(&info.variables));
        let mut strings = Vec::new();
        let mut cstr = |s: &str| -> *const c_char {
            let c = c_string(s);
            let p = c.as_ptr();
            strings.push(c);
            p
        };
        let mut starts_f64 = Vec::new();
        let mut starts_i64 = Vec::new();
        let mut variables = Vec::with_capacity(info.variables.len());
        for (v, slot) in info.variables.iter().zip(layout.slots()) {
            let (start_f64, start_i64) = match v.var_type {
                VarType::F64 => {
                    starts_f64.push(layout.start_f64(slot).to_vec());
                    (starts_f64.last().unwrap().as_ptr(), ptr::null())
                }
                VarType::I64 => {
                    starts_i64.push(layout.start_i64(slot).to_vec());
                    (ptr::null(), starts_i64.last().unwrap().as_ptr())
                }
            };
            variables.push(ffi::physrc_variable_t {
                struct_size: size_of::<ffi::physrc_variable_t>() as u32,
                name: cstr(&v.name),
                value_ref: v.value_ref,
                type_: v.var_type.code(),
                causality: v.causality.code(),
                length: slot.len as u32,
                start_f64,
                start_i64,
                unit: cstr(&v.unit),
                description: cstr(&v.description),
            });
        }
        let dimensions = dimension_table(&info.variables);
        let mut capabilities = 0;
        if C::supports_state() {
            capabilities |= ffi::PHYSRC_CAP_STATE;
        }
        if info.deterministic {
            capabilities |= ffi::PHYSRC_CAP_DETERMINISTIC;
        }
        let descriptor = Box::new(ffi::physrc_descriptor_t {
            struct_size: size_of::<ffi::physrc_descriptor_t>() as u32,
            id: cstr(&info.id),
            name: cstr(&info.name),
            version: cstr(&info.version),
            description: cstr(&info.description),
            role: info.role.code(),
            capabilities,
            variable_count: variables.len() as u32,
            variables: variables.as_ptr(),
            dimension_count: dimensions.len() as u32,
            dimensions: if dimensions.is_empty() {
                ptr::null()
            } else {
                dimensions.as_ptr()
            },
        });
        let state = C::supports_state();
        let component = ffi::physrc_component_t {
            struct_size: size_of::<ffi::physrc_component_t>() as u32,
            descriptor: &*descriptor,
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
            _descriptor: descriptor,
            _variables: variables,
            _dimensions: dimensions,
            _strings: strings,
            _starts_f64: starts_f64,
            _starts_i64: starts_i64,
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
