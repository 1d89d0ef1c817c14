//! The deterministic workload the dynamic checks share: a fixed pseudo-random
//! drive of every f64 input, a fixed step, and traces of every output that
//! can be compared bit for bit, with the first difference named.

use super::child::mark;
use crate::plugin::{CallError, Component, ComponentDesc, Instance};
use physrc_abi::{Causality, VarType};
use std::ops::Range;

/// Steps per simulated second; the communication step is its inverse.
const STEPS_PER_SECOND: f64 = 100.0;
/// Communication step of every run (s).
pub const H: f64 = 1.0 / STEPS_PER_SECOND;
/// Length of a standard run, in steps.
pub const STEPS: usize = 50;
/// Seed of the standard input sequence; other seeds give other sequences.
pub const SEED: u64 = 0x5eed;

/// Time at the start of step `k`. Computed as k/100 rather than k·h so the
/// times in messages print as written (0.03, not 0.030000000000000002).
pub fn time(k: usize) -> f64 {
    k as f64 / STEPS_PER_SECOND
}

/// One variable the driver reads or writes.
#[derive(Debug, Clone)]
pub struct Port {
    pub name: String,
    pub value_ref: u32,
    pub len: usize,
    pub var_type: VarType,
    /// Start values (f64 variables only).
    pub start: Vec<f64>,
    pub unit: String,
}

impl Port {
    /// `name` for scalars, `name[i]` for array elements.
    pub fn element(&self, i: usize) -> String {
        if self.len == 1 {
            self.name.clone()
        } else {
            format!("{}[{i}]", self.name)
        }
    }
}

/// The variables a component is driven through.
#[derive(Debug, Clone)]
pub struct Io {
    /// f64 inputs, driven each step.
    pub inputs: Vec<Port>,
    /// Every output (f64 and i64), read each step.
    pub outputs: Vec<Port>,
}

/// Output values after one step, as bit patterns so comparison is exact.
pub type Row = Vec<u64>;

impl Io {
    pub fn of(desc: &ComponentDesc) -> Io {
        let port = |v: &crate::plugin::VarDesc| Port {
            name: v.name.clone(),
            value_ref: v.value_ref,
            len: v.length,
            var_type: v.var_type,
            start: match &v.start {
                crate::plugin::Start::F64(s) => s.clone(),
                crate::plugin::Start::I64(_) => Vec::new(),
            },
            unit: v.unit.clone(),
        };
        Io {
            inputs: desc
                .with_causality(Causality::Input)
                .filter(|v| v.var_type == VarType::F64)
                .map(port)
                .collect(),
            outputs: desc.with_causality(Causality::Output).map(port).collect(),
        }
    }

    /// The value of input `port` at step `k` of sequence `seed`: `u` is
    /// uniform on [0, 1) (the paper's input); a pressure (unit Pa) spans
    /// 200 kPa above its start, enough to drive a pneumatic actuator past
    /// its dead zone; anything else varies within half its magnitude above
    /// its start value, a range any plausible input (a force, a gain) tolerates.
    fn input_value(port: &Port, element: usize, seed: u64, k: usize, lane: usize) -> f64 {
        let r = unit(seed, k, lane);
        let start = port.start.get(element).copied().unwrap_or(0.0);
        if port.name == "u" {
            r
        } else if port.unit == "Pa" {
            start + 2e5 * r
        } else {
            start + 0.5 * (start.abs() + 1.0) * r
        }
    }

    /// The values of every f64 input (in `inputs` order) at step `k`.
    pub fn values_at(&self, seed: u64, k: usize) -> Vec<Vec<f64>> {
        let mut lane = 0;
        self.inputs
            .iter()
            .map(|port| {
                (0..port.len)
                    .map(|i| {
                        lane += 1;
                        Io::input_value(port, i, seed, k, lane)
                    })
                    .collect()
            })
            .collect()
    }

    /// Set every f64 input to its value at step `k`.
    pub fn set_inputs(&self, inst: &mut Instance, seed: u64, k: usize) -> Result<(), String> {
        for (port, values) in self.inputs.iter().zip(self.values_at(seed, k)) {
            inst.set_f64(&[port.value_ref], &values)
                .map_err(|e| failed(&format!("set_f64 of input '{}'", port.name), &e))?;
        }
        Ok(())
    }

    /// Read every output.
    pub fn read_outputs(&self, inst: &mut Instance) -> Result<Row, String> {
        let mut row = Vec::new();
        for port in &self.outputs {
            match port.var_type {
                VarType::F64 => {
                    let mut v = vec![0.0; port.len];
                    inst.get_f64(&[port.value_ref], &mut v)
                        .map_err(|e| failed(&format!("get_f64 of output '{}'", port.name), &e))?;
                    row.extend(v.iter().map(|x| x.to_bits()));
                }
                VarType::I64 => {
                    let mut v = vec![0; port.len];
                    inst.get_i64(&[port.value_ref], &mut v)
                        .map_err(|e| failed(&format!("get_i64 of output '{}'", port.name), &e))?;
                    row.extend(v.iter().map(|&x| x as u64));
                }
            }
        }
        Ok(row)
    }

    /// Name and value of element `index` of a row.
    fn describe(&self, row: &Row, index: usize) -> (String, String) {
        let mut at = 0;
        for port in &self.outputs {
            if index < at + port.len {
                let bits = row[index];
                let value = match port.var_type {
                    VarType::F64 => format!("{:e}", f64::from_bits(bits)),
                    VarType::I64 => (bits as i64).to_string(),
                };
                return (port.element(index - at), value);
            }
            at += port.len;
        }
        (format!("#{index}"), "?".into())
    }

    /// The first f64 output of `row` that is NaN or infinite, named.
    pub fn non_finite(&self, row: &Row) -> Option<String> {
        let mut at = 0;
        for port in &self.outputs {
            if port.var_type == VarType::F64 {
                for i in 0..port.len {
                    let v = f64::from_bits(row[at + i]);
                    if !v.is_finite() {
                        return Some(format!("output '{}' is {v}", port.element(i)));
                    }
                }
            }
            at += port.len;
        }
        None
    }

    /// Where two traces first differ, or None if they are identical.
    /// Row 0 is the state after `first` steps (for naming the time).
    pub fn difference(&self, a: &[Row], b: &[Row], first: usize) -> Option<String> {
        if a.len() != b.len() {
            return Some(format!("{} rows vs {}", a.len(), b.len()));
        }
        for (r, (ra, rb)) in a.iter().zip(b).enumerate() {
            if let Some(i) = ra.iter().zip(rb).position(|(x, y)| x != y) {
                let (name, va) = self.describe(ra, i);
                let (_, vb) = self.describe(rb, i);
                let k = first + r;
                return Some(format!(
                    "output '{name}' differs at t = {} ({va} vs {vb})",
                    time(k)
                ));
            }
        }
        None
    }
}

/// A uniform number in [0, 1) that depends only on (seed, k, lane):
/// splitmix64 of a mixed key, so any step can be regenerated on its own.
fn unit(seed: u64, k: usize, lane: usize) -> f64 {
    let key = seed
        ^ (k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
        ^ (lane as u64).wrapping_mul(0xd1b5_4a32_d192_ed03);
    physrc_prng::to_unit(physrc_prng::mix(key))
}

/// "`what` returned STATUS: message".
pub fn failed(what: &str, e: &CallError) -> String {
    if e.message.is_empty() {
        format!("{what} returned {} (with no message)", e.status)
    } else {
        format!("{what} returned {}: {}", e.status, e.message)
    }
}

pub fn instantiate(component: &Component, name: &str) -> Result<Instance, String> {
    mark("instantiate");
    Instance::new(component, name).map_err(|e| failed("instantiate", &e))
}

/// enter_initialization(0) + exit_initialization with the start parameters.
pub fn initialize(inst: &mut Instance) -> Result<(), String> {
    mark("enter_initialization");
    inst.enter_initialization(0.0)
        .map_err(|e| failed("enter_initialization", &e))?;
    mark("exit_initialization");
    inst.exit_initialization()
        .map_err(|e| failed("exit_initialization", &e))?;
    Ok(())
}

/// do_step from the start of step `k`.
pub fn step(inst: &mut Instance, k: usize) -> Result<(), String> {
    let what = format!("do_step at t = {}", time(k));
    mark(&what);
    inst.do_step(time(k), H)
        .map(|_| ())
        .map_err(|e| failed(&what, &e))
}

/// Drive steps `steps` with sequence `seed`; one row per step, read after it.
pub fn run(
    io: &Io,
    inst: &mut Instance,
    seed: u64,
    steps: Range<usize>,
) -> Result<Vec<Row>, String> {
    let mut rows = Vec::with_capacity(steps.len());
    for k in steps {
        io.set_inputs(inst, seed, k)?;
        step(inst, k)?;
        rows.push(io.read_outputs(inst)?);
    }
    Ok(rows)
}

/// A fresh instance, initialized: its row at the start, then `steps` rows.
pub fn fresh_run(
    component: &Component,
    io: &Io,
    seed: u64,
    steps: usize,
) -> Result<Vec<Row>, String> {
    let mut inst = instantiate(component, "check")?;
    initialize(&mut inst)?;
    let mut rows = vec![io.read_outputs(&mut inst)?];
    rows.extend(run(io, &mut inst, seed, 0..steps)?);
    Ok(rows)
}
