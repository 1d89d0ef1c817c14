//! Storage for a component's variables, addressed by value reference.
//!
//! The export layer owns one [`Values`] per instance: the host's get/set
//! calls read and write it, and the plugin's [`crate::Component`] methods see
//! it, so a plugin never parses raw pointers.

use crate::dimension;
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
    /// The resolved length (for a sized array: factor × parameter value).
    pub len: usize,
    /// For a sized array, the structural parameter that sizes it.
    pub length_from: Option<u32>,
    /// For a structural parameter, its legal range.
    pub range: Option<(i64, i64)>,
}

/// Largest value reference for which [`Layout`] keeps a lookup table
/// (a table of 4 bytes per reference up to it; sparser tables are searched).
const DENSE_LIMIT: u32 = 1 << 16;
/// Marks a value reference without a variable in the table.
const NO_SLOT: u32 = u32::MAX;

/// Values of the structural parameters: (value reference, value).
pub type Structure = Vec<(u32, i64)>;

/// The variable table of a component, resolved to buffer offsets for one
/// set of structural parameter values.
#[derive(Debug, Clone)]
pub struct Layout {
    slots: Vec<Slot>,
    /// (value_ref, slot index), sorted by value_ref for binary search.
    by_ref: Vec<(u32, usize)>,
    /// Slot index by value reference (`NO_SLOT` where none), when the
    /// references are small enough for a table: a plugin looks its variables
    /// up every communication step, and the search was ~1.5 % of the arm's time.
    dense: Vec<u32>,
    f64_start: Vec<f64>,
    i64_start: Vec<i64>,
    structure: Structure,
}

impl Layout {
    /// The start values of every structural parameter of `vars`.
    pub fn start_structure(vars: &[crate::Variable]) -> Structure {
        vars.iter()
            .filter(|v| v.range.is_some() && v.var_type == VarType::I64 && v.len() == 1)
            .map(|v| (v.value_ref, v.start_i64[0]))
            .collect()
    }

    /// The layout at the start values of the structural parameters.
    pub fn new(vars: &[crate::Variable]) -> Layout {
        Layout::with_structure(vars, Layout::start_structure(vars))
    }

    /// Build from the plugin's variable list with the structural parameters
    /// at `structure`: each sized array repeats its start block once per
    /// unit of its parameter. Duplicate value references are kept out of
    /// the lookup (the first wins) so a malformed table still loads and the
    /// conformance checker can report it.
    pub fn with_structure(vars: &[crate::Variable], structure: Structure) -> Layout {
        let mut slots = Vec::with_capacity(vars.len());
        let mut by_ref: Vec<(u32, usize)> = Vec::new();
        let (mut f64_start, mut i64_start) = (Vec::new(), Vec::new());
        for (index, v) in vars.iter().enumerate() {
            let value = v
                .length_from
                .and_then(|p| structure.iter().find(|&&(r, _)| r == p).map(|&(_, n)| n));
            let len = value.map_or(v.len(), |n| dimension::length(v.len(), n));
            let (offset, len) = match v.var_type {
                VarType::F64 => {
                    let offset = f64_start.len();
                    f64_start.extend(dimension::repeat(&v.start_f64, v.len(), len));
                    (offset, len)
                }
                VarType::I64 => {
                    let offset = i64_start.len();
                    i64_start.extend(dimension::repeat(&v.start_i64, v.len(), len));
                    (offset, len)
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
                length_from: v.length_from,
                range: v.range,
            });
        }
        by_ref.sort_unstable();
        let mut dense = Vec::new();
        if let Some(&(max, _)) = by_ref.last() {
            if max < DENSE_LIMIT {
                dense = vec![NO_SLOT; max as usize + 1];
                for &(r, i) in &by_ref {
                    dense[r as usize] = i as u32;
                }
            }
        }
        Layout {
            slots,
            by_ref,
            dense,
            f64_start,
            i64_start,
            structure,
        }
    }

    pub fn slots(&self) -> &[Slot] {
        &self.slots
    }

    /// The slot of `value_ref` (the first variable with it), if any.
    pub fn slot(&self, value_ref: u32) -> Option<&Slot> {
        if !self.dense.is_empty() {
            return match self.dense.get(value_ref as usize) {
                Some(&i) if i != NO_SLOT => Some(&self.slots[i as usize]),
                _ => None,
            };
        }
        self.by_ref
            .binary_search_by_key(&value_ref, |&(r, _)| r)
            .ok()
            .map(|i| &self.slots[self.by_ref[i].1])
    }

    /// The structural parameter values this layout was resolved for.
    pub fn structure(&self) -> &Structure {
        &self.structure
    }

    /// Fresh buffers holding every start value.
    pub fn start_values(self: &Arc<Self>) -> Values {
        Values {
            layout: Arc::clone(self),
            f64s: self.f64_start.clone(),
            i64s: self.i64_start.clone(),
        }
    }

    /// The start values of one variable at this layout's lengths.
    pub fn start_f64(&self, slot: &Slot) -> &[f64] {
        &self.f64_start[slot.offset..slot.offset + slot.len]
    }

    pub fn start_i64(&self, slot: &Slot) -> &[i64] {
        &self.i64_start[slot.offset..slot.offset + slot.len]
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

    /// These values laid out again for the structural parameter values they
    /// now hold, as the export layer does when the host sets one (for a
    /// plugin's unit tests, which write parameters directly).
    pub fn restructured(&self, vars: &[crate::Variable]) -> Values {
        let structure = self
            .layout
            .structure()
            .iter()
            .map(|&(vr, _)| (vr, self.i64(vr)))
            .collect();
        self.relaid(Arc::new(Layout::with_structure(vars, structure)))
    }

    /// The same variables at a new layout's lengths: each variable whose
    /// length did not change keeps its value, a resized one starts afresh.
    pub(crate) fn relaid(&self, layout: Arc<Layout>) -> Values {
        let mut next = layout.start_values();
        for new in layout.slots() {
            let Some(old) = self.layout.slot(new.value_ref) else {
                continue;
            };
            if old.len != new.len || old.var_type != new.var_type {
                continue;
            }
            let (from, to) = (old.offset..old.offset + old.len, new.offset);
            match new.var_type {
                VarType::F64 => next.f64s[to..to + new.len].copy_from_slice(&self.f64s[from]),
                VarType::I64 => next.i64s[to..to + new.len].copy_from_slice(&self.i64s[from]),
            }
        }
        next
    }
}

/// The two value types of the ABI, so get/set are written once.
pub trait Scalar: Copy + std::fmt::Display + 'static {
    const TYPE: VarType;
    /// Whether a value may be given to an input or parameter (f64: finite).
    fn acceptable(self) -> bool;
    /// The value as a structural parameter (only i64 variables are ones).
    fn to_i64(self) -> i64;
    fn buffer(values: &Values) -> &[Self];
    fn buffer_mut(values: &mut Values) -> &mut [Self];
}

impl Scalar for f64 {
    const TYPE: VarType = VarType::F64;
    fn acceptable(self) -> bool {
        self.is_finite()
    }
    fn to_i64(self) -> i64 {
        self as i64
    }
    fn buffer(values: &Values) -> &[f64] {
        &values.f64s
    }
    fn buffer_mut(values: &mut Values) -> &mut [f64] {
        &mut values.f64s
    }
}

impl Scalar for i64 {
    const TYPE: VarType = VarType::I64;
    fn acceptable(self) -> bool {
        true
    }
    fn to_i64(self) -> i64 {
        self
    }
    fn buffer(values: &Values) -> &[i64] {
        &values.i64s
    }
    fn buffer_mut(values: &mut Values) -> &mut [i64] {
        &mut values.i64s
    }
}

fn slot_of(layout: &Layout, value_ref: u32, var_type: VarType) -> &Slot {
    match layout.slot(value_ref) {
        Some(s) if s.var_type == var_type => s,
        _ => panic!("plugin bug: value reference {value_ref} is not a {var_type} variable"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Variable;

    fn layout(refs: &[u32]) -> Layout {
        let vars: Vec<Variable> = refs
            .iter()
            .map(|&r| Variable::f64(&format!("v{r}"), r, Causality::Output, r as f64))
            .collect();
        Layout::new(&vars)
    }

    /// The table and the search find the same slot, the first of duplicates,
    /// and nothing for references without a variable.
    #[test]
    fn lookup_by_table_and_by_search_agree() {
        let refs = [7, 0, 3, 12, 3];
        let sparse = [7, 0, 3, DENSE_LIMIT + 5, 3];
        for (refs, table) in [(&refs, true), (&sparse, false)] {
            let l = layout(refs);
            assert_eq!(!l.dense.is_empty(), table);
            for probe in [0, 1, 3, 7, 12, DENSE_LIMIT + 5, u32::MAX] {
                let found = l.slot(probe).map(|s| s.offset);
                let first = refs.iter().position(|&r| r == probe);
                assert_eq!(found, first, "reference {probe}, table {table}");
            }
        }
    }
}
