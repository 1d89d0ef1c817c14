//! A bank of `n` first-order low-pass filters, dy_i/dt = gain (u_i - y_i),
//! solved exactly over each step with the inputs held: a complete physrc
//! model plugin in safe Rust (docs/plugins.md, "In Rust"). `u` and `y` are
//! arrays whose length follows the structural parameter `n`.

use physrc_abi::{Causality, Component, ComponentInfo, Role, Values, Variable};

// Value references: the handles the host uses to set and get variables.
const N: u32 = 0;
const GAIN: u32 = 1;
const U: u32 = 2;
const Y: u32 = 3;

pub struct LowPassBank {
    gain: f64,
    y: Vec<f64>,
}

impl Component for LowPassBank {
    fn info() -> ComponentInfo {
        ComponentInfo {
            id: "low-pass-bank".into(),
            name: "Bank of first-order low-pass filters".into(),
            version: "0.1.0".into(),
            description: "dy_i/dt = gain (u_i - y_i), i = 0..n".into(),
            role: Role::Model,
            deterministic: true,
            variables: vec![
                // A structural parameter: set before initialization, it sizes `u` and `y`.
                Variable::i64("n", N, Causality::Parameter, 2).structural(1, 64),
                Variable::f64("gain", GAIN, Causality::Parameter, 1.0).unit("1/s"),
                // Arrays: one block of start values (here one element), repeated n times.
                Variable::f64s("u", U, Causality::Input, &[0.0]).sized_by(N),
                Variable::f64s("y", Y, Causality::Output, &[0.0]).sized_by(N),
            ],
        }
    }

    fn build(params: &Values, _start_time: f64) -> Result<Self, String> {
        let gain = params.f64(GAIN);
        if gain <= 0.0 {
            return Err(format!("parameter 'gain' must be > 0, got {gain}"));
        }
        // Within 1..=64: the export layer refuses any other value of `n`.
        let y = vec![0.0; params.i64(N) as usize];
        Ok(LowPassBank { gain, y })
    }

    fn step(&mut self, vars: &Values, _t: f64, h: f64) -> Result<(), String> {
        let a = (-self.gain * h).exp();
        for (y, u) in self.y.iter_mut().zip(vars.f64s(U)) {
            *y = a * *y + (1.0 - a) * u;
        }
        Ok(())
    }

    fn write_outputs(&self, vars: &mut Values) {
        vars.f64s_mut(Y).copy_from_slice(&self.y);
    }
}

physrc_abi::export_components!(LowPassBank);
