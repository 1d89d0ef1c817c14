//! A component's descriptor laid out as the header's C tables
//! (`physrc_descriptor_t`, its variable and dimension tables and every
//! string and start value they point to), owned in one value. Two programs
//! hand such tables to a host: the export layer (a Rust plugin's tables,
//! built once per component type) and the host's FMU import shim (built at
//! run time from a model description), and both build them here, so the
//! layout rules (`struct_size`, NUL-free strings, one start array per
//! variable of its type, NULL for an empty dimension table) are written once.

use crate::ffi;
use crate::types::{Causality, Role, VarType};
use std::ffi::{c_char, CString};
use std::ptr;

/// The descriptor's own fields.
pub struct Header<'a> {
    pub id: &'a str,
    pub name: &'a str,
    pub version: &'a str,
    pub description: &'a str,
    pub role: Role,
    pub capabilities: u64,
}

/// One variable's row; `start` holds `length` values of its type.
pub struct Entry<'a> {
    pub name: &'a str,
    pub value_ref: u32,
    pub causality: Causality,
    pub length: usize,
    pub start: Starts<'a>,
    pub unit: &'a str,
    pub description: &'a str,
}

/// Start values, typed: the variable's type is the type of its starts.
pub enum Starts<'a> {
    F64(&'a [f64]),
    I64(&'a [i64]),
}

/// The tables and the memory their pointers reach; never mutated after
/// [`CDescriptor::new`], so the pointers stay valid as long as it lives
/// (moving it moves no heap data the pointers reach).
pub struct CDescriptor {
    descriptor: Box<ffi::physrc_descriptor_t>,
    _variables: Vec<ffi::physrc_variable_t>,
    _dimensions: Vec<ffi::physrc_dimension_t>,
    _strings: Vec<CString>,
    _starts_f64: Vec<Vec<f64>>,
    _starts_i64: Vec<Vec<i64>>,
}

// SAFETY: every pointer in the tables points into heap data the value owns
// and never mutates.
unsafe impl Send for CDescriptor {}
unsafe impl Sync for CDescriptor {}

/// A C string with any NUL replaced, so a component's text can never fail
/// to convert.
pub fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).expect("NULs were replaced")
}

impl CDescriptor {
    pub fn new<'a>(
        header: Header<'_>,
        entries: impl IntoIterator<Item = Entry<'a>>,
        dimensions: Vec<ffi::physrc_dimension_t>,
    ) -> CDescriptor {
        let mut strings = Vec::new();
        let mut text = |s: &str| -> *const c_char {
            let c = c_string(s);
            let p = c.as_ptr();
            strings.push(c);
            p
        };
        let (mut starts_f64, mut starts_i64) = (Vec::new(), Vec::new());
        let mut variables = Vec::new();
        for e in entries {
            let (var_type, start_f64, start_i64) = match e.start {
                // A Vec's buffer stays where it is when the Vec moves.
                Starts::F64(s) => {
                    let v = s.to_vec();
                    let p = v.as_ptr();
                    starts_f64.push(v);
                    (VarType::F64, p, ptr::null())
                }
                Starts::I64(s) => {
                    let v = s.to_vec();
                    let p = v.as_ptr();
                    starts_i64.push(v);
                    (VarType::I64, ptr::null(), p)
                }
            };
            variables.push(ffi::physrc_variable_t {
                struct_size: size_of::<ffi::physrc_variable_t>() as u32,
                name: text(e.name),
                value_ref: e.value_ref,
                type_: var_type.code(),
                causality: e.causality.code(),
                length: e.length as u32,
                start_f64,
                start_i64,
                unit: text(e.unit),
                description: text(e.description),
            });
        }
        let descriptor = Box::new(ffi::physrc_descriptor_t {
            struct_size: size_of::<ffi::physrc_descriptor_t>() as u32,
            id: text(header.id),
            name: text(header.name),
            version: text(header.version),
            description: text(header.description),
            role: header.role.code(),
            capabilities: header.capabilities,
            variable_count: variables.len() as u32,
            variables: variables.as_ptr(),
            dimension_count: dimensions.len() as u32,
            dimensions: if dimensions.is_empty() {
                ptr::null()
            } else {
                dimensions.as_ptr()
            },
        });
        CDescriptor {
            descriptor,
            _variables: variables,
            _dimensions: dimensions,
            _strings: strings,
            _starts_f64: starts_f64,
            _starts_i64: starts_i64,
        }
    }

    /// The descriptor, valid as long as `self`.
    pub fn descriptor(&self) -> &ffi::physrc_descriptor_t {
        &self.descriptor
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CStr;

    #[test]
    fn the_tables_hold_what_they_were_given() {
        let header = Header {
            id: "toy",
            name: "a\0b",
            version: "1",
            description: "",
            role: Role::Model,
            capabilities: ffi::PHYSRC_CAP_STATE,
        };
        let entries = [
            Entry {
                name: "gain",
                value_ref: 7,
                causality: Causality::Parameter,
                length: 2,
                start: Starts::F64(&[0.5, 1.5]),
                unit: "m",
                description: "",
            },
            Entry {
                name: "n",
                value_ref: 9,
                causality: Causality::Input,
                length: 1,
                start: Starts::I64(&[3]),
                unit: "",
                description: "count",
            },
        ];
        let t = CDescriptor::new(header, entries, Vec::new());
        let d = t.descriptor();
        let text = |p: *const c_char| unsafe { CStr::from_ptr(p) }.to_str().unwrap();
        assert_eq!(
            d.struct_size as usize,
            size_of::<ffi::physrc_descriptor_t>()
        );
        assert_eq!((text(d.id), text(d.name)), ("toy", "a b"));
        assert_eq!(
            (d.role, d.capabilities),
            (Role::Model.code(), ffi::PHYSRC_CAP_STATE)
        );
        assert!(d.dimensions.is_null() && d.dimension_count == 0);
        // SAFETY: the table's own count, memory owned by `t`.
        let vars = unsafe { std::slice::from_raw_parts(d.variables, d.variable_count as usize) };
        assert_eq!(vars.len(), 2);
        assert_eq!((text(vars[0].name), vars[0].value_ref), ("gain", 7));
        assert_eq!(vars[0].type_, VarType::F64.code());
        assert!(vars[0].start_i64.is_null());
        assert_eq!(
            unsafe { std::slice::from_raw_parts(vars[0].start_f64, 2) },
            [0.5, 1.5]
        );
        assert_eq!(
            (vars[1].type_, vars[1].causality),
            (VarType::I64.code(), Causality::Input.code())
        );
        assert!(vars[1].start_f64.is_null());
        assert_eq!(unsafe { *vars[1].start_i64 }, 3);
        assert_eq!(text(vars[1].description), "count");
    }
}
