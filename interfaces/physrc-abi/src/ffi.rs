//! The `#[repr(C)]` mirror of `interfaces/include/physrc.h`. Field order and
//! types follow the header exactly; see the header for the contract of each
//! function (threading, ownership, legal states).
#![allow(non_camel_case_types)]

use std::ffi::{c_char, c_void};

pub const PHYSRC_ABI_MAJOR: u32 = 1;
pub const PHYSRC_ABI_MINOR: u32 = 2;
pub const PHYSRC_ABI_PATCH: u32 = 0;
pub const PHYSRC_ENTRY_SYMBOL: &[u8] = b"physrc_get_entry\0";

pub type physrc_status_t = i32;
pub const PHYSRC_OK: i32 = 0;
pub const PHYSRC_WARNING: i32 = 1;
pub const PHYSRC_DISCARD: i32 = 2;
pub const PHYSRC_ERROR: i32 = 3;
pub const PHYSRC_FATAL: i32 = 4;

pub const PHYSRC_ROLE_MODEL: i32 = 0;
pub const PHYSRC_ROLE_INPUT: i32 = 1;
pub const PHYSRC_ROLE_TASK: i32 = 2;

pub const PHYSRC_TYPE_F64: i32 = 0;
pub const PHYSRC_TYPE_I64: i32 = 1;

pub const PHYSRC_CAUSALITY_PARAMETER: i32 = 0;
pub const PHYSRC_CAUSALITY_INPUT: i32 = 1;
pub const PHYSRC_CAUSALITY_OUTPUT: i32 = 2;
pub const PHYSRC_CAUSALITY_LOCAL: i32 = 3;

pub const PHYSRC_CAP_STATE: u64 = 1 << 0;
pub const PHYSRC_CAP_DETERMINISTIC: u64 = 1 << 1;

#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct physrc_version_t {
    pub major: u32,
    pub minor: u32,
    pub patch: u32,
}

pub type physrc_log_fn = unsafe extern "C" fn(
    host_data: *mut c_void,
    status: i32,
    category: *const c_char,
    message: *const c_char,
);

#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct physrc_host_t {
    pub struct_size: u32,
    pub host_data: *mut c_void,
    pub log: Option<physrc_log_fn>,
}

#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct physrc_variable_t {
    pub struct_size: u32,
    pub name: *const c_char,
    pub value_ref: u32,
    pub type_: i32,
    pub causality: i32,
    pub length: u32,
    pub start_f64: *const f64,
    pub start_i64: *const i64,
    pub unit: *const c_char,
    pub description: *const c_char,
}

#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct physrc_descriptor_t {
    pub struct_size: u32,
    pub id: *const c_char,
    pub name: *const c_char,
    pub version: *const c_char,
    pub description: *const c_char,
    pub role: i32,
    pub capabilities: u64,
    pub variable_count: u32,
    pub variables: *const physrc_variable_t,
    /// ABI 1.1: read only when `struct_size` covers them.
    pub dimension_count: u32,
    pub dimensions: *const physrc_dimension_t,
}

/// Size of a 1.0 descriptor: everything before the 1.1 dimension table.
pub const PHYSRC_DESCRIPTOR_SIZE_1_0: usize =
    std::mem::offset_of!(physrc_descriptor_t, dimension_count);

/// ABI 1.1: an array whose length follows a structural parameter
/// (`length = factor * value of length_ref`); see the header for the rules.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct physrc_dimension_t {
    pub value_ref: u32,
    pub length_ref: u32,
    pub factor: u32,
    pub reserved: u32,
    pub min: i64,
    pub max: i64,
}

/// Opaque instance handle.
#[repr(C)]
pub struct physrc_instance_t {
    _private: [u8; 0],
}

pub type SetF64 =
    unsafe extern "C" fn(*mut physrc_instance_t, *const u32, usize, *const f64, usize) -> i32;
pub type GetF64 =
    unsafe extern "C" fn(*mut physrc_instance_t, *const u32, usize, *mut f64, usize) -> i32;
pub type SetI64 =
    unsafe extern "C" fn(*mut physrc_instance_t, *const u32, usize, *const i64, usize) -> i32;
pub type GetI64 =
    unsafe extern "C" fn(*mut physrc_instance_t, *const u32, usize, *mut i64, usize) -> i32;

#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct physrc_component_t {
    pub struct_size: u32,
    pub descriptor: *const physrc_descriptor_t,
    pub instantiate: Option<
        unsafe extern "C" fn(
            *const physrc_component_t,
            *const physrc_host_t,
            *const c_char,
        ) -> *mut physrc_instance_t,
    >,
    pub free_instance: Option<unsafe extern "C" fn(*mut physrc_instance_t)>,
    pub set_f64: Option<SetF64>,
    pub get_f64: Option<GetF64>,
    pub set_i64: Option<SetI64>,
    pub get_i64: Option<GetI64>,
    pub enter_initialization: Option<unsafe extern "C" fn(*mut physrc_instance_t, f64) -> i32>,
    pub exit_initialization: Option<unsafe extern "C" fn(*mut physrc_instance_t) -> i32>,
    pub do_step: Option<unsafe extern "C" fn(*mut physrc_instance_t, f64, f64) -> i32>,
    pub terminate: Option<unsafe extern "C" fn(*mut physrc_instance_t) -> i32>,
    pub reset: Option<unsafe extern "C" fn(*mut physrc_instance_t) -> i32>,
    pub state_size: Option<unsafe extern "C" fn(*mut physrc_instance_t, *mut usize) -> i32>,
    pub get_state: Option<unsafe extern "C" fn(*mut physrc_instance_t, *mut u8, usize) -> i32>,
    pub set_state: Option<unsafe extern "C" fn(*mut physrc_instance_t, *const u8, usize) -> i32>,
    pub last_error: Option<unsafe extern "C" fn(*mut physrc_instance_t) -> *const c_char>,
    /// ABI 1.2; absent from tables whose `struct_size` ends before it.
    pub terminate_requested:
        Option<unsafe extern "C" fn(*mut physrc_instance_t, *mut i32, *mut f64) -> i32>,
}

/// Size of a 1.0/1.1 component table: everything before `terminate_requested`.
pub const PHYSRC_COMPONENT_SIZE_1_0: usize =
    std::mem::offset_of!(physrc_component_t, terminate_requested);

#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct physrc_entry_t {
    pub struct_size: u32,
    pub abi_version: physrc_version_t,
    pub component_count: Option<extern "C" fn() -> u32>,
    pub component: Option<extern "C" fn(u32) -> *const physrc_component_t>,
}

/// Signature of the exported `physrc_get_entry` symbol.
pub type physrc_get_entry_fn = unsafe extern "C" fn() -> *const physrc_entry_t;
