//! Get and set on an imported FMU: value references and lengths checked
//! against the physrc table, FMI 2.0 scalars expanded, values set before
//! initialization remembered (FMI forbids reading them back then).

use super::super::binary::Api;
use super::super::model::Kind;
use super::instance::{error, Outcome, Phase, ShimInstance};
use super::Shared;
use crate::plugin::Start;
use physrc_abi::int64_pair;
use physrc_abi::{Causality, VarType};
use std::ffi::c_void;

impl ShimInstance {
    /// Refuse a set in a state where nothing may be set (the rule per
    /// variable is in `lookup`).
    fn settable(&self, what: &str) -> Outcome {
        self.usable(what)?;
        if self.phase.may_set(Causality::Input, false) {
            Ok(())
        } else {
            error(format!("{what} is illegal in state {:?}", self.phase))
        }
    }

    /// Check a get/set request and return the variable indices.
    pub(super) fn lookup(
        &self,
        vrs: &[u32],
        nvalues: usize,
        ty: VarType,
        set: bool,
    ) -> Outcome<Vec<usize>> {
        let mut total = 0usize;
        let mut out = Vec::with_capacity(vrs.len());
        for vr in vrs {
            let Some(&i) = self.shared.by_vr.get(vr) else {
                return error(format!("unknown value reference {vr}"));
            };
            let var = &self.shared.vars[i].desc;
            if var.var_type != ty {
                return error(format!(
                    "'{}' is of type {}, not {ty}",
                    var.name, var.var_type
                ));
            }
            if set {
                let legal = match var.causality {
                    Causality::Parameter | Causality::Input => {
                        self.phase.may_set(var.causality, false)
                    }
                    _ => {
                        return error(format!(
                            "'{}' is an {} and cannot be set",
                            var.name, var.causality
                        ))
                    }
                };
                if !legal {
                    return error(format!(
                        "setting {} '{}' is illegal in state {:?}",
                        var.causality, var.name, self.phase
                    ));
                }
            }
            total += var.length;
            out.push(i);
        }
        if total != nvalues {
            return error(format!(
                "{nvalues} values given, the variables hold {total}"
            ));
        }
        Ok(out)
    }

    /// The FMI value references of the variables, element by element.
    pub(super) fn expand(&mut self, indices: &[usize]) {
        self.scratch_vrs.clear();
        for &i in indices {
            self.scratch_vrs
                .extend_from_slice(&self.shared.vars[i].fmi_vrs);
        }
    }

    pub(super) fn remember<T: Copy>(
        &mut self,
        indices: &[usize],
        values: &[T],
        pick: fn(&mut Start) -> Option<&mut Vec<T>>,
    ) {
        let mut at = 0;
        for &i in indices {
            if let Some(store) = pick(&mut self.values[i]) {
                let n = store.len();
                store.copy_from_slice(&values[at..at + n]);
                at += n;
            }
        }
    }

    pub(super) fn recall<T: Copy>(
        &self,
        indices: &[usize],
        out: &mut [T],
        pick: fn(&Start) -> Option<&Vec<T>>,
    ) {
        let mut at = 0;
        for &i in indices {
            if let Some(store) = pick(&self.values[i]) {
                out[at..at + store.len()].copy_from_slice(store);
                at += store.len();
            }
        }
    }

    pub(super) fn set_f64(&mut self, vrs: &[u32], values: &[f64]) -> Outcome {
        self.settable("set_f64")?;
        let indices = self.lookup(vrs, values.len(), VarType::F64, true)?;
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return error(format!("non-finite value {v}"));
        }
        self.expand(&indices);
        let (fmu, n) = (self.fmu, self.scratch_vrs.len());
        let code = match &self.shared.binary.api {
            // SAFETY: n references; one value per scalar (FMI 2.0) or per element (FMI 3.0).
            Api::V3(a) => unsafe {
                (a.set_f64)(
                    fmu,
                    self.scratch_vrs.as_ptr(),
                    n,
                    values.as_ptr(),
                    values.len(),
                )
            },
            Api::V2(a) => unsafe {
                (a.set_real)(fmu, self.scratch_vrs.as_ptr(), n, values.as_ptr())
            },
        };
        self.fmi("set Float64", code)?;
        self.remember(&indices, values, f64s_mut);
        Ok(())
    }

    pub(super) fn get_f64(&mut self, vrs: &[u32], values: &mut [f64]) -> Outcome {
        self.usable("get_f64")?;
        let indices = self.lookup(vrs, values.len(), VarType::F64, false)?;
        if self.phase == Phase::Instantiated {
            self.recall(&indices, values, f64s);
            return Ok(());
        }
        self.expand(&indices);
        let (fmu, n) = (self.fmu, self.scratch_vrs.len());
        let code = match &self.shared.binary.api {
            // SAFETY: n references; one value per scalar (FMI 2.0) or per element (FMI 3.0).
            Api::V3(a) => unsafe {
                (a.get_f64)(
                    fmu,
                    self.scratch_vrs.as_ptr(),
                    n,
                    values.as_mut_ptr(),
                    values.len(),
                )
            },
            Api::V2(a) => unsafe {
                (a.get_real)(fmu, self.scratch_vrs.as_ptr(), n, values.as_mut_ptr())
            },
        };
        self.fmi("get Float64", code)
    }

    pub(super) fn set_i64(&mut self, vrs: &[u32], values: &[i64]) -> Outcome {
        self.settable("set_i64")?;
        let indices = self.lookup(vrs, values.len(), VarType::I64, true)?;
        // Every value must fit its FMU type before any is set.
        let v3 = matches!(self.shared.binary.api, Api::V3(_));
        let mut at = 0;
        for &i in &indices {
            let var = &self.shared.vars[i];
            let (min, max) = if var.int64_pair {
                Kind::Int64.range()
            } else {
                range(var.kind, v3)
            };
            for (e, &v) in values[at..at + var.desc.length].iter().enumerate() {
                if i128::from(v) < min || i128::from(v) > max {
                    let element = if var.desc.length > 1 {
                        format!("{}[{e}]", var.desc.name)
                    } else {
                        var.desc.name.clone()
                    };
                    return error(format!(
                        "{}: '{element}': {v} does not fit {}{} ({min}..={max})",
                        self.shared.file,
                        if v3 { "FMI 3.0 " } else { "an FMI 2.0 " },
                        type_name(var.kind, v3)
                    ));
                }
            }
            at += var.desc.length;
        }
        for ((kind, pair), positions) in by_kind(&self.shared, &indices) {
            self.expand(&positions.iter().map(|p| p.0).collect::<Vec<_>>());
            // The halves of an Int64 pair are FMI 2.0 Integers (C ints).
            let slot = if pair { Slot::I32 } else { Slot::of(kind, v3) };
            let mut buffer = vec![0u64; 2 * values.len()];
            let mut n = 0;
            for &(_, start, len) in &positions {
                for &v in &values[start..start + len] {
                    // SAFETY: `buffer` holds 2·values.len() ≥ n + 2 u64
                    // slots, wide and aligned enough for every element type.
                    unsafe {
                        if pair {
                            // An Int64 of a physrc FMU 2.0: its two Integers.
                            slot.store(buffer.as_mut_ptr().cast(), n, int64_pair::hi(v).into());
                            slot.store(buffer.as_mut_ptr().cast(), n + 1, int64_pair::lo(v).into());
                            n += 2;
                        } else {
                            slot.store(buffer.as_mut_ptr().cast(), n, v);
                            n += 1;
                        }
                    }
                }
            }
            let code = self.int_call(kind, false, buffer.as_mut_ptr().cast(), n);
            self.fmi(&format!("set {}", type_name(kind, v3)), code)?;
        }
        self.remember(&indices, values, i64s_mut);
        Ok(())
    }

    pub(super) fn get_i64(&mut self, vrs: &[u32], values: &mut [i64]) -> Outcome {
        self.usable("get_i64")?;
        let indices = self.lookup(vrs, values.len(), VarType::I64, false)?;
        if self.phase == Phase::Instantiated {
            self.recall(&indices, values, i64s);
            return Ok(());
        }
        let v3 = matches!(self.shared.binary.api, Api::V3(_));
        for ((kind, pair), positions) in by_kind(&self.shared, &indices) {
            self.expand(&positions.iter().map(|p| p.0).collect::<Vec<_>>());
            // The halves of an Int64 pair are FMI 2.0 Integers (C ints).
            let slot = if pair { Slot::I32 } else { Slot::of(kind, v3) };
            let words = if pair { 2 } else { 1 };
            let total: usize = words * positions.iter().map(|p| p.2).sum::<usize>();
            let mut buffer = vec![0u64; total];
            let code = self.int_call(kind, true, buffer.as_mut_ptr().cast(), total);
            self.fmi(&format!("get {}", type_name(kind, v3)), code)?;
            let mut n = 0;
            for &(i, start, len) in &positions {
                for out in &mut values[start..start + len] {
                    // SAFETY: as in set_i64; the FMU filled `total` elements.
                    let v = unsafe {
                        if pair {
                            let word = |k| slot.load(buffer.as_ptr().cast(), k) as i32;
                            i128::from(int64_pair::join(word(n), word(n + 1)))
                        } else {
                            slot.load(buffer.as_ptr().cast(), n)
                        }
                    };
                    n += words;
                    *out = i64::try_from(v).map_err(|_| {
                        (
                            physrc_abi::ffi::PHYSRC_ERROR,
                            format!(
                                "{}: '{}': the FMU's value {v} does not fit physrc's i64",
                                self.shared.file, self.shared.vars[i].desc.name
                            ),
                        )
                    })?;
                }
            }
        }
        Ok(())
    }

    /// One FMI get (`get`) or set of `n` elements of `kind` at the value
    /// references in `scratch_vrs`, through `buffer` laid out as [`Slot`] says.
    fn int_call(&mut self, kind: Kind, get: bool, buffer: *mut c_void, n: usize) -> i32 {
        let (fmu, vrs, nvr) = (self.fmu, self.scratch_vrs.as_ptr(), self.scratch_vrs.len());
        let missing = physrc_abi::ffi::PHYSRC_ERROR;
        // SAFETY: `nvr` references and `n` elements of the function's type.
        unsafe {
            match &self.shared.binary.api {
                Api::V3(a) => match a.ints.of(kind) {
                    Some((g, _)) if get => g(fmu, vrs, nvr, buffer, n),
                    Some((_, s)) => s(fmu, vrs, nvr, buffer, n),
                    None => missing,
                },
                Api::V2(a) => match kind {
                    Kind::Boolean => match a.boolean {
                        Some((g, _)) if get => g(fmu, vrs, nvr, buffer.cast()),
                        Some((_, s)) => s(fmu, vrs, nvr, buffer.cast()),
                        None => missing,
                    },
                    _ if get => (a.get_integer)(fmu, vrs, nvr, buffer.cast()),
                    _ => (a.set_integer)(fmu, vrs, nvr, buffer.cast()),
                },
            }
        }
    }
}

/// One variable of a get/set call: (variable index, offset in the value
/// array, length).
type Place = (usize, usize, usize);

/// The i64 variables among `indices` grouped by their FMU type (and
/// whether each element is an Int64 pair of Integers), in table order.
fn by_kind(shared: &Shared, indices: &[usize]) -> Vec<((Kind, bool), Vec<Place>)> {
    let mut groups: Vec<((Kind, bool), Vec<Place>)> = Vec::new();
    let mut at = 0;
    for &i in indices {
        let var = &shared.vars[i];
        let entry = (i, at, var.desc.length);
        let key = (var.kind, var.int64_pair);
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, list)) => list.push(entry),
            None => groups.push((key, vec![entry])),
        }
        at += var.desc.length;
    }
    groups
}

/// The values a variable of `kind` holds; an FMI 2.0 enumeration is an Integer.
fn range(kind: Kind, v3: bool) -> (i128, i128) {
    if !v3 && kind == Kind::Enumeration {
        Kind::Int32.range()
    } else {
        kind.range()
    }
}

fn type_name(kind: Kind, v3: bool) -> &'static str {
    match (kind, v3) {
        (Kind::Int32, false) => "Integer",
        (k, _) => k.name(),
    }
}

/// How one element of a kind sits in the value array an FMI function takes.
#[derive(Clone, Copy)]
enum Slot {
    I8,
    I16,
    I32,
    I64,
    U8,
    U16,
    U32,
    U64,
    /// FMI 3.0 `fmi3Boolean`, a C `bool`.
    Bool8,
}

impl Slot {
    fn of(kind: Kind, v3: bool) -> Slot {
        match kind {
            Kind::Int8 => Slot::I8,
            Kind::Int16 => Slot::I16,
            Kind::Int64 => Slot::I64,
            Kind::UInt8 => Slot::U8,
            Kind::UInt16 => Slot::U16,
            Kind::UInt32 => Slot::U32,
            Kind::UInt64 => Slot::U64,
            Kind::Boolean if v3 => Slot::Bool8,
            Kind::Enumeration if v3 => Slot::I64,
            // FMI 2.0 Integer, enumeration and fmi2Boolean are C ints.
            Kind::Int32 | Kind::Boolean | Kind::Enumeration | Kind::Float64 => Slot::I32,
        }
    }

    /// # Safety
    /// `p` is aligned for u64 and holds at least `i + 1` u64 slots.
    unsafe fn store(self, p: *mut c_void, i: usize, v: i64) {
        // The range was checked: each cast keeps the value.
        match self {
            Slot::I8 => *p.cast::<i8>().add(i) = v as i8,
            Slot::I16 => *p.cast::<i16>().add(i) = v as i16,
            Slot::I32 => *p.cast::<i32>().add(i) = v as i32,
            Slot::I64 => *p.cast::<i64>().add(i) = v,
            Slot::U8 => *p.cast::<u8>().add(i) = v as u8,
            Slot::U16 => *p.cast::<u16>().add(i) = v as u16,
            Slot::U32 => *p.cast::<u32>().add(i) = v as u32,
            Slot::U64 => *p.cast::<u64>().add(i) = v as u64,
            Slot::Bool8 => *p.cast::<u8>().add(i) = u8::from(v != 0),
        }
    }

    /// # Safety
    /// As [`Slot::store`].
    unsafe fn load(self, p: *const c_void, i: usize) -> i128 {
        match self {
            Slot::I8 => (*p.cast::<i8>().add(i)).into(),
            Slot::I16 => (*p.cast::<i16>().add(i)).into(),
            Slot::I32 => (*p.cast::<i32>().add(i)).into(),
            Slot::I64 => (*p.cast::<i64>().add(i)).into(),
            Slot::U8 => (*p.cast::<u8>().add(i)).into(),
            Slot::U16 => (*p.cast::<u16>().add(i)).into(),
            Slot::U32 => (*p.cast::<u32>().add(i)).into(),
            Slot::U64 => (*p.cast::<u64>().add(i)).into(),
            Slot::Bool8 => i128::from(*p.cast::<u8>().add(i) != 0),
        }
    }
}

fn f64s(s: &Start) -> Option<&Vec<f64>> {
    match s {
        Start::F64(v) => Some(v),
        Start::I64(_) => None,
    }
}
fn f64s_mut(s: &mut Start) -> Option<&mut Vec<f64>> {
    match s {
        Start::F64(v) => Some(v),
        Start::I64(_) => None,
    }
}
fn i64s(s: &Start) -> Option<&Vec<i64>> {
    match s {
        Start::I64(v) => Some(v),
        Start::F64(_) => None,
    }
}
fn i64s_mut(s: &mut Start) -> Option<&mut Vec<i64>> {
    match s {
        Start::I64(v) => Some(v),
        Start::F64(_) => None,
    }
}
