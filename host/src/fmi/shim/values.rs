//! Get and set on an imported FMU: value references and lengths checked
//! against the physrc table, FMI 2.0 scalars expanded (an Int64 of a
//! physrc FMU into its two Integers, `physrc_abi::int64_pair`), values set before
//! initialization remembered (FMI forbids reading them back then).

use super::super::binary::Api;
use super::instance::{error, Outcome, Phase, ShimInstance};
use crate::plugin::Start;
use physrc_abi::{int64_pair, Causality, VarType};

impl ShimInstance {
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
                    Causality::Parameter => {
                        matches!(self.phase, Phase::Instantiated | Phase::Initialization)
                    }
                    Causality::Input => matches!(
                        self.phase,
                        Phase::Instantiated | Phase::Initialization | Phase::Step
                    ),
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
        self.require(
            &[Phase::Instantiated, Phase::Initialization, Phase::Step],
            "set_f64",
        )?;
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
        self.require(
            &[
                Phase::Instantiated,
                Phase::Initialization,
                Phase::Step,
                Phase::Terminated,
            ],
            "get_f64",
        )?;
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
        self.require(
            &[Phase::Instantiated, Phase::Initialization, Phase::Step],
            "set_i64",
        )?;
        let indices = self.lookup(vrs, values.len(), VarType::I64, true)?;
        self.expand(&indices);
        let (fmu, n) = (self.fmu, self.scratch_vrs.len());
        let code = match &self.shared.binary.api {
            // SAFETY: n references; one value per scalar (FMI 2.0) or per element (FMI 3.0).
            Api::V3(a) => unsafe {
                (a.set_i64)(
                    fmu,
                    self.scratch_vrs.as_ptr(),
                    n,
                    values.as_ptr(),
                    values.len(),
                )
            },
            Api::V2(a) => {
                self.scratch_i32.clear();
                let mut at = 0;
                for &i in &indices {
                    let var = &self.shared.vars[i];
                    for v in &values[at..at + var.desc.length] {
                        if var.int64_pair {
                            self.scratch_i32.push(int64_pair::hi(*v));
                            self.scratch_i32.push(int64_pair::lo(*v));
                        } else {
                            let Ok(x) = i32::try_from(*v) else {
                                return error(format!(
                                    "'{}': {v} does not fit an FMI 2.0 Integer (32 bits)",
                                    var.desc.name
                                ));
                            };
                            self.scratch_i32.push(x);
                        }
                    }
                    at += var.desc.length;
                }
                unsafe {
                    (a.set_integer)(fmu, self.scratch_vrs.as_ptr(), n, self.scratch_i32.as_ptr())
                }
            }
        };
        self.fmi("set Int64", code)?;
        self.remember(&indices, values, i64s_mut);
        Ok(())
    }

    pub(super) fn get_i64(&mut self, vrs: &[u32], values: &mut [i64]) -> Outcome {
        self.require(
            &[
                Phase::Instantiated,
                Phase::Initialization,
                Phase::Step,
                Phase::Terminated,
            ],
            "get_i64",
        )?;
        let indices = self.lookup(vrs, values.len(), VarType::I64, false)?;
        if self.phase == Phase::Instantiated {
            self.recall(&indices, values, i64s);
            return Ok(());
        }
        self.expand(&indices);
        let (fmu, n) = (self.fmu, self.scratch_vrs.len());
        let code = match &self.shared.binary.api {
            // SAFETY: n references; one value per scalar (FMI 2.0) or per element (FMI 3.0).
            Api::V3(a) => unsafe {
                (a.get_i64)(
                    fmu,
                    self.scratch_vrs.as_ptr(),
                    n,
                    values.as_mut_ptr(),
                    values.len(),
                )
            },
            Api::V2(a) => {
                self.scratch_i32.resize(n, 0);
                let code = unsafe {
                    (a.get_integer)(
                        fmu,
                        self.scratch_vrs.as_ptr(),
                        n,
                        self.scratch_i32.as_mut_ptr(),
                    )
                };
                let (mut at, mut word) = (0, 0);
                for &i in &indices {
                    let var = &self.shared.vars[i];
                    for out in &mut values[at..at + var.desc.length] {
                        let w = &self.scratch_i32;
                        *out = if var.int64_pair {
                            word += 2;
                            int64_pair::join(w[word - 2], w[word - 1])
                        } else {
                            word += 1;
                            i64::from(w[word - 1])
                        };
                    }
                    at += var.desc.length;
                }
                code
            }
        };
        self.fmi("get Int64", code)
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
