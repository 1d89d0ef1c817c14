//! `sized-shift`: a shift register whose length is a structural parameter
//! (`taps`, 1..=32): `x` holds the last `taps` inputs, so its linear memory
//! capacity is exactly `taps`. It exercises the FMI 3.0 `<Dimension
//! valueReference>` export and FMU state snapshots.

use physrc_abi::{Causality, Component, ComponentInfo, Role, Values, Variable};

const TAPS: u32 = 0;
const U: u32 = 1;
const X: u32 = 2;

struct SizedShift {
    x: Vec<f64>,
}

impl Component for SizedShift {
    fn info() -> ComponentInfo {
        ComponentInfo {
            id: "sized-shift".into(),
            name: "Shift register of structural length (test plugin)".into(),
            version: "0.1.0".into(),
            description: "x[i] = u_{k-i} for i < taps.".into(),
            role: Role::Model,
            deterministic: true,
            variables: vec![
                Variable::i64("taps", TAPS, Causality::Parameter, 8)
                    .structural(1, 32)
                    .describe("register length"),
                Variable::f64("u", U, Causality::Input, 0.0),
                Variable::f64s("x", X, Causality::Output, &[0.0])
                    .sized_by(TAPS)
                    .describe("the last taps inputs"),
            ],
        }
    }

    fn build(params: &Values, _: f64) -> Result<Self, String> {
        Ok(SizedShift {
            x: vec![0.0; params.i64(TAPS) as usize],
        })
    }

    fn step(&mut self, vars: &Values, _t: f64, _h: f64) -> Result<(), String> {
        self.x.rotate_right(1);
        self.x[0] = vars.f64(U);
        Ok(())
    }

    fn write_outputs(&self, vars: &mut Values) {
        vars.f64s_mut(X).copy_from_slice(&self.x);
    }

    fn save_state(&self, out: &mut Vec<f64>) -> bool {
        out.extend_from_slice(&self.x);
        true
    }

    fn load_state(&mut self, state: &[f64]) -> Result<(), String> {
        if state.len() != self.x.len() {
            return Err(format!("state of {} values, expected {}", state.len(), self.x.len()));
        }
        self.x.copy_from_slice(state);
        Ok(())
    }

    fn supports_state() -> bool {
        true
    }
}

physrc_abi::export_components!(SizedShift);
