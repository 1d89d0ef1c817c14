//! The C descriptor of an imported FMU: the physrc variable table laid out
//! as `physrc_descriptor_t`, so the shim is a complete physrc component
//! (the conformance checker reads the raw table too).

use crate::plugin::{ComponentDesc, Start};
use physrc_abi::ffi;
use std::ffi::CString;

/// The descriptor and the memory its pointers reach; never mutated after `new`.
pub struct RawDescriptor {
    _strings: Vec<CString>,
    _starts_f64: Vec<Vec<f64>>,
    _starts_i64: Vec<Vec<i64>>,
    _variables: Vec<ffi::physrc_variable_t>,
    pub descriptor: ffi::physrc_descriptor_t,
}

fn text(strings: &mut Vec<CString>, s: &str) -> *const std::ffi::c_char {
    let c = CString::new(s.replace('\0', " ")).expect("NULs replaced");
    let p = c.as_ptr();
    strings.push(c);
    p
}

impl RawDescriptor {
    pub fn new(desc: &ComponentDesc) -> Box<RawDescriptor> {
        let mut strings = Vec::new();
        let (mut starts_f64, mut starts_i64) = (Vec::new(), Vec::new());
        let mut variables = Vec::with_capacity(desc.variables.len());
        for v in &desc.variables {
            let (start_f64, start_i64) = match &v.start {
                Start::F64(s) => {
                    starts_f64.push(s.clone());
                    (
                        starts_f64.last().expect("pushed").as_ptr(),
                        std::ptr::null(),
                    )
                }
                Start::I64(s) => {
                    starts_i64.push(s.clone());
                    (
                        std::ptr::null(),
                        starts_i64.last().expect("pushed").as_ptr(),
                    )
                }
            };
            variables.push(ffi::physrc_variable_t {
                struct_size: size_of::<ffi::physrc_variable_t>() as u32,
                name: text(&mut strings, &v.name),
                value_ref: v.value_ref,
                type_: v.var_type.code(),
                causality: v.causality.code(),
                length: v.length as u32,
                start_f64,
                start_i64,
                unit: text(&mut strings, &v.unit),
                description: text(&mut strings, &v.description),
            });
        }
        let descriptor = ffi::physrc_descriptor_t {
            struct_size: size_of::<ffi::physrc_descriptor_t>() as u32,
            id: text(&mut strings, &desc.id),
            name: text(&mut strings, &desc.name),
            version: text(&mut strings, &desc.version),
            description: text(&mut strings, &desc.description),
            role: desc.role.code(),
            capabilities: desc.capabilities,
            variable_count: variables.len() as u32,
            variables: variables.as_ptr(),
            dimension_count: 0,
            dimensions: std::ptr::null(),
        };
        Box::new(RawDescriptor {
            _strings: strings,
            _starts_f64: starts_f64,
            _starts_i64: starts_i64,
            _variables: variables,
            descriptor,
        })
    }
}
