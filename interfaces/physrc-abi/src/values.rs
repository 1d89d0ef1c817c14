//! Storage for a component's variables, addressed by value reference.
//!
//! The export layer owns one [`Values`] per instance: the host's get/set
//! calls read and write it, and the plugin's [`crate::Component`] methods see
//! it, so a plugin never parses raw pointers.

use crate::types::{Causality, VarType};
use std::sync::Arc;

/// Where one variable lives in the flat buffers.
#[derive(Debug, Clone)]
pub struct Slot {
    pub name: String,
    pub value_ref: u32,
    pub var_type: VarType,
    pub causality: Causality,
    pub offset: usize,
    pub len: usize,
}

/// The variable table of a component, resolved to buffer offsets.
#[derive(Debug, Clone)]
pub struct Layout {
    slots: Vec<Slot>,
    /// (value_ref, slot index), sorted by value_ref for binary search.
    by_ref: Vec<(u32, usize)>,
    f64_start: Vec<f64>,
    i64_start: Vec<i64>,
}

impl Layout {
    /// Build from the plugin's variable list. Duplicate value references
    /// are kept out of the lookup (the first wins) so a malformed table
    /// still loads and the conformance checker can report it.
    pub fn new(vars: &[crate::Variable]) -> Layout {
        let mut slots = Vec::with_capacity(vars.len());
        let mut by_ref: Vec<(u32, usize)> = Vec::new();
        let (mut f64_start, mut i64_start) = (Vec::new(), Vec::new());
        for (index, v) in vars.iter().enumerate() {
            let (offset, len) = match v.var_type {
                VarType::F64 => {
                    let offset = f64_start.len();
                    f64_start.extend_from_slice(&v.start_f64);
                    (offset, v.start_f64.len())
                }
                VarType::I64 => {
                    let offset = i64_start.len();
                    i64_start.extend_from_slice(&v.start_i64);
                    (offset, v.start_i64.len())
                }
            };
            if !by_ref.iter().any(|&(r, _)| r == v.value_ref) {
                by_ref.push((v.value_ref, index));
            }
            slots.push(Slot {
                name: v.name.to_string(),
                value_ref: v.value_ref,
                var_type: v.var_type,
                causality: v.causality,
                offset,
                len,
            });
        }
        by_ref.sort_unstable();
        Layout {
            slots,
            by_ref,
            f64_start,
            i64_start,
        }
    }

    pub fn slots(&self) -> &[Slot] {
        &self.slots
    }

    pub fn slot(&self, value_ref: u32) -> Option<&Slot> {
        self.by_ref
            .binary_search_by_key(&value_ref, |&(r, _)| r)
            .ok()
            .map(|i| &self.slots[self.by_ref[i].1])
    }

    /// Fresh buffers holding every start value.
    pub fn start_values(self: &Arc<Self>) -> Values {
        Values {
            layout: Arc::clone(self),
            f64s: self.f64_start.clone(),
            i64s: self.i64_start.clone(),
        }
    }
}

/// Current values of every variable of one instance.
#[derive(Debug, Clone)]
pub struct Values {
    layout: Arc<Layout>,
    pub(crate) f64s: Vec<f64>,
    pub(crate) i64s: Vec<i64>,
}

impl Values {
    /// The values of an f64 variable. Panics on a value reference that is not
    /// an f64 variable of this component: that is a bug in the plugin, and
    /// the export layer turns the panic into a FATAL status.
    pub fn f64s(&self, value_ref: u32) -> &[f64] {
        let s = slot_of(&self.layout, value_ref, VarType::F64);
        &self.f64s[s.offset..s.offset + s.len]
    }

    pub fn f64s_mut(&mut self, value_ref: u32) -> &mut [f64] {
        let s = slot_of(&self.layout, value_ref, VarType::F64);
        &mut self.f64s[s.offset..s.offset + s.len]
    }

    pub fn f64(&self, value_ref: u32) -> f64 {
        self.f64s(value_ref)[0]
    }

    pub fn i64s(&self, value_ref: u32) -> &[i64] {
        let s = slot_of(&self.layout, value_ref, VarType::I64);
        &self.i64s[s.offset..s.offset + s.len]
    }

    pub fn i64s_mut(&mut self, value_ref: u32) -> &mut [i64] {
        let s = slot_of(&self.layout, value_ref, VarType::I64);
        &mut self.i64s[s.offset..s.offset + s.len]
    }

    pub fn i64(&self, value_ref: u32) -> i64 {
        self.i64s(value_ref)[0]
    }
}

impl Values {
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Raw buffers, in layout order (the export layer serializes these).
    pub(crate) fn raw_mut(&mut self) -> (&mut Vec<f64>, &mut Vec<i64>) {
        (&mut self.f64s, &mut self.i64s)
    }
}

fn slot_of(layout: &Layout, value_ref: u32, var_type: VarType) -> &Slot {
    match layout.slot(value_ref) {
        Some(s) if s.var_type == var_type => s,
        _ => panic!("plugin bug: value reference {value_ref} is not a {var_type} variable"),
    }
}
