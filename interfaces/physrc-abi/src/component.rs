//! The safe Rust face of a plugin component: describe the variables once,
//! implement physics in [`Component`], export with
//! [`export_components!`](crate::export_components).

use crate::types::{Causality, Role, VarType};
use crate::values::Values;

/// One entry of the variable table, as the plugin declares it.
#[derive(Debug, Clone)]
pub struct Variable {
    pub name: String,
    pub value_ref: u32,
    pub var_type: VarType,
    pub causality: Causality,
    /// Start values; the one matching `var_type` holds `length` values,
    /// or, for an array sized by a structural parameter, one block of
    /// `factor` values that repeats once per unit of the parameter.
    pub start_f64: Vec<f64>,
    pub start_i64: Vec<i64>,
    pub unit: String,
    pub description: String,
    /// ABI 1.1: the value reference of the structural parameter whose value
    /// times the block length is this array's length.
    pub length_from: Option<u32>,
    /// ABI 1.1: marks a scalar i64 parameter as structural, with its legal
    /// range (inclusive).
    pub range: Option<(i64, i64)>,
}

impl Variable {
    fn new(name: &str, value_ref: u32, causality: Causality, var_type: VarType) -> Variable {
        Variable {
            name: name.to_string(),
            value_ref,
            var_type,
            causality,
            start_f64: Vec::new(),
            start_i64: Vec::new(),
            unit: String::new(),
            description: String::new(),
            length_from: None,
            range: None,
        }
    }

    /// An f64 variable whose start values are `start` (its length is the array length).
    pub fn f64s(name: &str, value_ref: u32, causality: Causality, start: &[f64]) -> Variable {
        let mut v = Variable::new(name, value_ref, causality, VarType::F64);
        v.start_f64 = start.to_vec();
        v
    }

    /// A scalar f64 variable.
    pub fn f64(name: &str, value_ref: u32, causality: Causality, start: f64) -> Variable {
        Variable::f64s(name, value_ref, causality, &[start])
    }

    /// An i64 variable whose start values are `start`.
    pub fn i64s(name: &str, value_ref: u32, causality: Causality, start: &[i64]) -> Variable {
        let mut v = Variable::new(name, value_ref, causality, VarType::I64);
        v.start_i64 = start.to_vec();
        v
    }

    /// A scalar i64 variable.
    pub fn i64(name: &str, value_ref: u32, causality: Causality, start: i64) -> Variable {
        Variable::i64s(name, value_ref, causality, &[start])
    }

    pub fn unit(mut self, unit: &str) -> Variable {
        self.unit = unit.to_string();
        self
    }

    /// Make this scalar i64 parameter structural: it may size arrays and is
    /// settable only before initialization, within `min..=max`.
    pub fn structural(mut self, min: i64, max: i64) -> Variable {
        self.range = Some((min, max));
        self
    }

    /// Size this array by the structural parameter `param`: the start
    /// values given are one block, repeated once per unit of the parameter.
    pub fn sized_by(mut self, param: u32) -> Variable {
        self.length_from = Some(param);
        self
    }

    pub fn describe(mut self, description: &str) -> Variable {
        self.description = description.to_string();
        self
    }

    /// Number of start values given: the length of a fixed array, the
    /// block length (the dimension's factor) of a sized one.
    pub fn len(&self) -> usize {
        match self.var_type {
            VarType::F64 => self.start_f64.len(),
            VarType::I64 => self.start_i64.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Everything the descriptor says about a component.
#[derive(Debug, Clone)]
pub struct ComponentInfo {
    /// Stable machine name, `[a-z0-9-]+`.
    pub id: String,
    pub name: String,
    pub version: String,
    pub description: String,
    pub role: Role,
    /// Same parameters and inputs give bit-identical outputs.
    pub deterministic: bool,
    pub variables: Vec<Variable>,
}

/// A component written in safe Rust.
///
/// The export layer handles the lifecycle state machine, checks every value
/// reference, array length and causality, rejects non-finite inputs and
/// `h <= 0`, and turns a panic into FATAL. By the time a method here runs,
/// its arguments are valid.
pub trait Component: Sized + Send + 'static {
    /// The descriptor. Called once per library load.
    fn info() -> ComponentInfo;

    /// Build the running component from the parameter values, at
    /// `exit_initialization`. An `Err` names the offending parameter and
    /// why; it becomes an ERROR status and the instance stays in
    /// initialization.
    fn build(params: &Values, start_time: f64) -> Result<Self, String>;

    /// Advance from `t` to `t + h` with the current inputs in `vars`.
    /// An `Err` becomes DISCARD: the step did not complete.
    fn step(&mut self, vars: &Values, t: f64, h: f64) -> Result<(), String>;

    /// Write the outputs at the current time into `vars`. Called after
    /// `build`, after every successful `step` and after a state restore.
    fn write_outputs(&self, vars: &mut Values);

    /// Append the complete dynamic state (a snapshot that, restored into a
    /// component built with the same parameters, continues identically).
    /// Return `false` if snapshots are not supported; then the descriptor
    /// does not advertise the state capability.
    fn save_state(&self, _out: &mut Vec<f64>) -> bool {
        false
    }

    /// Restore a snapshot written by `save_state`.
    fn load_state(&mut self, _state: &[f64]) -> Result<(), String> {
        Err("this component does not support state snapshots".into())
    }

    /// Whether `save_state` is implemented; decides the capability bit.
    fn supports_state() -> bool {
        false
    }
}
