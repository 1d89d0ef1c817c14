//! ABI 1.1 through the export layer: an array sized by a structural
//! parameter follows it, out-of-range values and wrong counts are refused
//! without effect, and reset brings the start length back.

use physrc_abi::ffi::{self, physrc_instance_t};
use physrc_abi::{Causality, Component, ComponentInfo, Role, Values, Variable};
use std::ptr;

const N: u32 = 0;
const GAIN: u32 = 1;
const U: u32 = 2;
const Y: u32 = 3;
const W: u32 = 4;

/// `y[2k] = gain·u·k`, `y[2k+1] = -1` for k < n: two outputs per unit of `n`.
struct Ladder {
    n: usize,
}

impl Component for Ladder {
    fn info() -> ComponentInfo {
        ComponentInfo {
            id: "ladder".into(),
            name: "ladder".into(),
            version: "1.0.0".into(),
            description: "test component with a structural parameter".into(),
            role: Role::Model,
            deterministic: true,
            variables: vec![
                Variable::i64("n", N, Causality::Parameter, 3).structural(1, 5),
                Variable::f64("gain", GAIN, Causality::Parameter, 1.0),
                Variable::f64("u", U, Causality::Input, 0.0),
                Variable::f64s("y", Y, Causality::Output, &[0.5, -1.0]).sized_by(N),
                Variable::i64s("w", W, Causality::Input, &[7]).sized_by(N),
            ],
        }
    }
    fn build(params: &Values, _start_time: f64) -> Result<Self, String> {
        Ok(Ladder {
            n: params.i64(N) as usize,
        })
    }
    fn step(&mut self, _vars: &Values, _t: f64, _h: f64) -> Result<(), String> {
        Ok(())
    }
    fn write_outputs(&self, vars: &mut Values) {
        let (gain, u) = (vars.f64(GAIN), vars.f64(U));
        let y = vars.f64s_mut(Y);
        assert_eq!(
            y.len(),
            2 * self.n,
            "the component sees the resolved length"
        );
        for k in 0..self.n {
            y[2 * k] = gain * u * k as f64;
            y[2 * k + 1] = -1.0;
        }
    }
}

physrc_abi::export_components!(Ladder);

struct Handle {
    table: &'static ffi::physrc_component_t,
    raw: *mut physrc_instance_t,
}

impl Handle {
    fn new() -> Handle {
        let entry = unsafe { &*physrc_get_entry() };
        // Structural lengths date from ABI 1.1; later minor versions keep them.
        assert!(entry.abi_version.minor >= 1, "{:?}", entry.abi_version);
        let table = unsafe { &*(entry.component.unwrap())(0) };
        let raw = unsafe { (table.instantiate.unwrap())(table, ptr::null(), c"t".as_ptr()) };
        assert!(!raw.is_null());
        Handle { table, raw }
    }
    fn set_n(&self, n: i64) -> i32 {
        unsafe { (self.table.set_i64.unwrap())(self.raw, &N, 1, &n, 1) }
    }
    fn get_y(&self, len: usize) -> (i32, Vec<f64>) {
        let mut y = vec![f64::NAN; len];
        let s = unsafe { (self.table.get_f64.unwrap())(self.raw, &Y, 1, y.as_mut_ptr(), len) };
        (s, y)
    }
}

impl Drop for Handle {
    fn drop(&mut self) {
        unsafe { (self.table.free_instance.unwrap())(self.raw) }
    }
}

#[test]
fn the_descriptor_publishes_the_dimension_and_start_length() {
    let h = Handle::new();
    let d = unsafe { &*h.table.descriptor };
    assert_eq!(
        d.struct_size as usize,
        size_of::<ffi::physrc_descriptor_t>()
    );
    assert_eq!(d.dimension_count, 2, "y and w");
    let dim = unsafe { *d.dimensions };
    assert_eq!(
        dim,
        ffi::physrc_dimension_t {
            value_ref: Y,
            length_ref: N,
            factor: 2,
            reserved: 0,
            min: 1,
            max: 5
        }
    );
    let y = unsafe { &*d.variables.add(3) };
    assert_eq!(y.length, 6, "factor 2 × start value 3");
    let start = unsafe { std::slice::from_raw_parts(y.start_f64, 6) };
    assert_eq!(start, &[0.5, -1.0, 0.5, -1.0, 0.5, -1.0]);
}

#[test]
fn lengths_follow_the_parameter_and_wrong_counts_are_refused() {
    let h = Handle::new();
    assert_eq!(h.get_y(6).0, ffi::PHYSRC_OK);
    assert_eq!(h.set_n(5), ffi::PHYSRC_OK);
    assert_eq!(h.get_y(6).0, ffi::PHYSRC_ERROR, "the old length is refused");
    let (s, y) = h.get_y(10);
    assert_eq!(s, ffi::PHYSRC_OK);
    assert_eq!(
        y,
        [0.5, -1.0].repeat(5),
        "start values repeat with the factor"
    );
    unsafe {
        assert_eq!(
            (h.table.set_f64.unwrap())(h.raw, &U, 1, &2.0, 1),
            ffi::PHYSRC_OK
        );
        assert_eq!(
            (h.table.enter_initialization.unwrap())(h.raw, 0.0),
            ffi::PHYSRC_OK
        );
        assert_eq!(
            h.set_n(2),
            ffi::PHYSRC_ERROR,
            "structural only in INSTANTIATED"
        );
        assert_eq!(
            (h.table.exit_initialization.unwrap())(h.raw),
            ffi::PHYSRC_OK
        );
    }
    let (s, y) = h.get_y(10);
    assert_eq!(s, ffi::PHYSRC_OK);
    assert_eq!(y, [0.0, -1.0, 2.0, -1.0, 4.0, -1.0, 6.0, -1.0, 8.0, -1.0]);
    unsafe { assert_eq!((h.table.reset.unwrap())(h.raw), ffi::PHYSRC_OK) };
    assert_eq!(
        h.get_y(6).0,
        ffi::PHYSRC_OK,
        "reset restores the start length"
    );
}

#[test]
fn out_of_range_values_are_refused_without_effect() {
    let h = Handle::new();
    for bad in [0, -1, 6, i64::MAX] {
        assert_eq!(h.set_n(bad), ffi::PHYSRC_ERROR, "n = {bad}");
        assert_eq!(
            h.get_y(6).0,
            ffi::PHYSRC_OK,
            "n = {bad} left the length alone"
        );
    }
    let message = unsafe { std::ffi::CStr::from_ptr((h.table.last_error.unwrap())(h.raw)) };
    assert!(
        message.to_string_lossy().contains("must be in 1..=5"),
        "{message:?}"
    );
}

#[test]
fn a_structural_parameter_and_an_array_it_sizes_are_not_set_together() {
    let h = Handle::new();
    let vrs = [N, W];
    // Counted at the old length (3) and at the new one (4): both refused.
    for values in [vec![4i64, 1, 1, 1], vec![4i64, 1, 1, 1, 1]] {
        let s = unsafe {
            (h.table.set_i64.unwrap())(h.raw, vrs.as_ptr(), 2, values.as_ptr(), values.len())
        };
        assert_eq!(s, ffi::PHYSRC_ERROR);
        assert_eq!(h.get_y(6).0, ffi::PHYSRC_OK, "nothing changed");
    }
    let message = unsafe { std::ffi::CStr::from_ptr((h.table.last_error.unwrap())(h.raw)) };
    assert!(
        message.to_string_lossy().contains("need 4 values"),
        "{message:?}"
    );
    let values = [3i64, 1, 1, 1];
    let s = unsafe { (h.table.set_i64.unwrap())(h.raw, vrs.as_ptr(), 2, values.as_ptr(), 4) };
    assert_eq!(s, ffi::PHYSRC_ERROR, "even at an unchanged value");
    let message = unsafe { std::ffi::CStr::from_ptr((h.table.last_error.unwrap())(h.raw)) };
    assert!(
        message.to_string_lossy().contains("same call"),
        "{message:?}"
    );
    let mut w = [0i64; 3];
    let s = unsafe { (h.table.get_i64.unwrap())(h.raw, &W, 1, w.as_mut_ptr(), 3) };
    assert_eq!((s, w), (ffi::PHYSRC_OK, [7, 7, 7]));
}
