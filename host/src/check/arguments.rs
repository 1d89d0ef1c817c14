//! Checks of bad arguments: unknown value references, wrong counts and
//! types, NULL arrays, non-finite inputs and bad step sizes must each return
//! ERROR with a reason, set nothing, and leave the run undisturbed.

use super::calls::{differs, from_code, perturbed, read, rejected, Problems};
use super::drive::{failed, fresh_run, initialize, instantiate, run, time, Io, Row, H, SEED};
use super::CheckResult;
use crate::plugin::{Component, Instance, Start, VarDesc};
use physrc_abi::{Causality, VarType};

/// Steps run before the bad calls, and after them to compare.
const BEFORE: usize = 3;
const AFTER: usize = 3;

/// A running instance `BEFORE` steps in, its rows so far, and the reference
/// trace of an undisturbed run (None if the component is not deterministic).
struct Bench {
    io: Io,
    inst: Instance,
    rows: Vec<Row>,
    reference: Option<Vec<Row>>,
}

impl Bench {
    fn new(component: &Component) -> Result<Bench, String> {
        let io = Io::of(component.desc());
        let reference = if component.desc().deterministic() {
            Some(fresh_run(component, &io, SEED, BEFORE + AFTER)?)
        } else {
            None
        };
        let mut inst = instantiate(component, "check")?;
        initialize(&mut inst)?;
        let mut rows = vec![io.read_outputs(&mut inst)?];
        rows.extend(run(&io, &mut inst, SEED, 0..BEFORE)?);
        Ok(Bench {
            io,
            inst,
            rows,
            reference,
        })
    }

    /// Continue the run; the rejected calls must have changed nothing.
    fn finish(mut self, mut p: Problems, note: impl FnOnce(usize) -> String) -> CheckResult {
        self.rows
            .extend(run(&self.io, &mut self.inst, SEED, BEFORE..BEFORE + AFTER)?);
        if let Some(reference) = &self.reference {
            if let Some(d) = self.io.difference(&self.rows, reference, 0) {
                p.push(format!(
                    "after the rejected calls the run differs from an undisturbed one: {d}"
                ));
            }
        }
        p.finish(note)
    }
}

/// The write through `write` is rejected and `var` reads as before.
fn rejected_write(
    p: &mut Problems,
    inst: &mut Instance,
    var: &VarDesc,
    what: &str,
    write: impl FnOnce(&mut Instance) -> crate::plugin::CallResult,
) -> Result<(), String> {
    let before = read(inst, var).map_err(|e| failed(&format!("reading '{}'", var.name), &e))?;
    let verdict = rejected(inst, what, write);
    let after = read(inst, var).map_err(|e| failed(&format!("reading '{}'", var.name), &e))?;
    if let Some(d) = differs(var, &after, &before) {
        p.push(super::calls::took_effect(what, &verdict, &d));
    }
    p.note(verdict);
    Ok(())
}

pub fn unknown_value_reference(component: &Component) -> CheckResult {
    let desc = component.desc();
    let mut b = Bench::new(component)?;
    let mut p = Problems::default();
    let max = desc
        .variables
        .iter()
        .map(|v| v.value_ref)
        .max()
        .unwrap_or(0);
    let mut unknown = vec![u32::MAX];
    if max < u32::MAX - 1 {
        unknown.insert(0, max + 1);
    }
    for &vr in &unknown {
        let inst = &mut b.inst;
        p.note(rejected(
            inst,
            &format!("get_f64 of unknown value reference {vr}"),
            |i| i.get_f64(&[vr], &mut [0.0]),
        ));
        p.note(rejected(
            inst,
            &format!("set_f64 of unknown value reference {vr}"),
            |i| i.set_f64(&[vr], &[0.5]),
        ));
        p.note(rejected(
            inst,
            &format!("get_i64 of unknown value reference {vr}"),
            |i| i.get_i64(&[vr], &mut [0]),
        ));
        p.note(rejected(
            inst,
            &format!("set_i64 of unknown value reference {vr}"),
            |i| i.set_i64(&[vr], &[1]),
        ));
    }
    // One good reference and one unknown: nothing may be set.
    if let Some(input) = first_f64_input(component) {
        let before = read(&mut b.inst, input)
            .map_err(|e| failed(&format!("reading '{}'", input.name), &e))?;
        let Start::F64(mut values) = perturbed(&before) else {
            unreachable!("f64 input")
        };
        values.push(0.5);
        let what = format!(
            "set_f64 of input '{}' together with unknown value reference {}",
            input.name, unknown[0]
        );
        let vrs = [input.value_ref, unknown[0]];
        rejected_write(&mut p, &mut b.inst, input, &what, |i| {
            i.set_f64(&vrs, &values)
        })?;
    }
    b.finish(p, |n| format!("{n} calls rejected"))
}

fn first_f64_input(component: &Component) -> Option<&VarDesc> {
    component
        .desc()
        .with_causality(Causality::Input)
        .find(|v| v.var_type == VarType::F64)
}

pub fn wrong_length(component: &Component) -> CheckResult {
    let desc = component.desc();
    let mut b = Bench::new(component)?;
    let mut p = Problems::default();
    for v in &desc.variables {
        for n in [v.length + 1, v.length - 1] {
            let what = format!(
                "reading '{}' (length {}) with nvalues = {n}",
                v.name, v.length
            );
            p.note(rejected(&mut b.inst, &what, |i| match v.var_type {
                VarType::F64 => i.get_f64(&[v.value_ref], &mut vec![0.0; n]),
                VarType::I64 => i.get_i64(&[v.value_ref], &mut vec![0; n]),
            }));
        }
    }
    for v in desc.with_causality(Causality::Input) {
        for n in [v.length + 1, v.length - 1] {
            let what = format!(
                "setting input '{}' (length {}) with nvalues = {n}",
                v.name, v.length
            );
            let start = v.start.clone();
            rejected_write(&mut p, &mut b.inst, v, &what, |i| match &start {
                Start::F64(s) => i.set_f64(&[v.value_ref], &resized(s, n)),
                Start::I64(s) => i.set_i64(&[v.value_ref], &resized(s, n)),
            })?;
        }
    }
    // Two references whose lengths sum to one more than given.
    let f64s: Vec<&VarDesc> = desc
        .variables
        .iter()
        .filter(|v| v.var_type == VarType::F64)
        .take(2)
        .collect();
    if let [a, c] = f64s[..] {
        let n = a.length + c.length - 1;
        let what = format!(
            "reading '{}' and '{}' (lengths {} + {}) with nvalues = {n}",
            a.name, c.name, a.length, c.length
        );
        p.note(rejected(&mut b.inst, &what, |i| {
            i.get_f64(&[a.value_ref, c.value_ref], &mut vec![0.0; n])
        }));
    }
    b.finish(p, |n| format!("{n} calls rejected"))
}

fn resized<T: Copy + Default>(values: &[T], n: usize) -> Vec<T> {
    let mut v = values.to_vec();
    v.resize(n, values.first().copied().unwrap_or_default());
    v
}

/// Reading or writing a variable through the functions of the other type.
pub fn wrong_type(component: &Component) -> CheckResult {
    let desc = component.desc();
    let mut b = Bench::new(component)?;
    let mut p = Problems::default();
    for v in &desc.variables {
        let n = v.length;
        match v.var_type {
            VarType::F64 => {
                let what = format!("get_i64 of f64 variable '{}'", v.name);
                p.note(rejected(&mut b.inst, &what, |i| {
                    i.get_i64(&[v.value_ref], &mut vec![0; n])
                }));
                if v.causality == Causality::Input {
                    let what = format!("set_i64 of f64 input '{}'", v.name);
                    rejected_write(&mut p, &mut b.inst, v, &what, |i| {
                        i.set_i64(&[v.value_ref], &vec![1; n])
                    })?;
                }
            }
            VarType::I64 => {
                let what = format!("get_f64 of i64 variable '{}'", v.name);
                p.note(rejected(&mut b.inst, &what, |i| {
                    i.get_f64(&[v.value_ref], &mut vec![0.0; n])
                }));
                if v.causality == Causality::Input {
                    let what = format!("set_f64 of i64 input '{}'", v.name);
                    rejected_write(&mut p, &mut b.inst, v, &what, |i| {
                        i.set_f64(&[v.value_ref], &vec![1.0; n])
                    })?;
                }
            }
        }
    }
    b.finish(p, |n| format!("{n} calls rejected"))
}

/// NULL value or reference arrays with non-zero counts, through the raw table.
pub fn null_arguments(component: &Component) -> CheckResult {
    let desc = component.desc();
    let mut b = Bench::new(component)?;
    let mut p = Problems::default();
    let raw = component.raw();
    let (get_f64, set_f64) = (raw.get_f64.expect("loaded"), raw.set_f64.expect("loaded"));
    let (get_i64, set_i64) = (raw.get_i64.expect("loaded"), raw.set_i64.expect("loaded"));
    let (no_f64, no_i64) = (std::ptr::null_mut::<f64>(), std::ptr::null_mut::<i64>());
    let no_vrs = std::ptr::null::<u32>();
    // SAFETY (every raw call below): the instance is live and each pointer
    // is either NULL, which the plugin must reject, or valid for `n` values.
    for v in &desc.variables {
        let (vr, n) = (v.value_ref, v.length);
        let ty = v.var_type;
        let what = format!("get_{ty} of '{}' with values = NULL", v.name);
        p.note(rejected(&mut b.inst, &what, |i| {
            let code = match ty {
                VarType::F64 => unsafe { get_f64(i.raw(), &vr, 1, no_f64, n) },
                VarType::I64 => unsafe { get_i64(i.raw(), &vr, 1, no_i64, n) },
            };
            from_code(i, "get", code)
        }));
        let what = format!(
            "get_{ty} with vrs = NULL, nvr = 1 (nvalues for '{}')",
            v.name
        );
        p.note(rejected(&mut b.inst, &what, |i| {
            let (mut f, mut k) = (vec![0.0; n], vec![0i64; n]);
            let code = match ty {
                VarType::F64 => unsafe { get_f64(i.raw(), no_vrs, 1, f.as_mut_ptr(), n) },
                VarType::I64 => unsafe { get_i64(i.raw(), no_vrs, 1, k.as_mut_ptr(), n) },
            };
            from_code(i, "get", code)
        }));
        if v.causality == Causality::Input {
            let what = format!("set_{ty} of input '{}' with values = NULL", v.name);
            rejected_write(&mut p, &mut b.inst, v, &what, |i| {
                let code = match ty {
                    VarType::F64 => unsafe { set_f64(i.raw(), &vr, 1, no_f64, n) },
                    VarType::I64 => unsafe { set_i64(i.raw(), &vr, 1, no_i64, n) },
                };
                from_code(i, "set", code)
            })?;
        }
    }
    b.finish(p, |n| format!("{n} calls rejected"))
}

pub fn non_finite_input(component: &Component) -> CheckResult {
    let desc = component.desc();
    let inputs: Vec<&VarDesc> = desc
        .with_causality(Causality::Input)
        .filter(|v| v.var_type == VarType::F64)
        .collect();
    if inputs.is_empty() {
        return super::not_applicable("no f64 inputs");
    }
    let mut b = Bench::new(component)?;
    let mut p = Problems::default();
    for v in inputs {
        let Start::F64(current) =
            read(&mut b.inst, v).map_err(|e| failed(&format!("reading '{}'", v.name), &e))?
        else {
            unreachable!("f64 input")
        };
        for element in 0..v.length {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut values = current.clone();
                values[element] = bad;
                let name = if v.length > 1 {
                    format!("{}[{element}]", v.name)
                } else {
                    v.name.clone()
                };
                let what = format!("setting input '{name}' to {bad}");
                rejected_write(&mut p, &mut b.inst, v, &what, |i| {
                    i.set_f64(&[v.value_ref], &values)
                })?;
            }
        }
    }
    b.finish(p, |n| format!("{n} non-finite values rejected"))
}

pub fn step_size(component: &Component) -> CheckResult {
    let mut b = Bench::new(component)?;
    let mut p = Problems::default();
    let t = time(BEFORE);
    for h in [0.0, -0.0, -H, f64::NAN, f64::INFINITY] {
        let what = format!("do_step with h = {h}");
        p.note(rejected(&mut b.inst, &what, |i| i.do_step(t, h)));
    }
    b.finish(p, |n| format!("{n} step sizes rejected"))
}
