//! `delay-line`: a reservoir whose nodes are the last K inputs,
//! x = [u_k, u_{k-1}, ..., u_{k-K+1}]. Its memory capacities are known
//! exactly (C_1 = min(K, 51), higher degrees ≈ 0), which makes it the
//! ground truth for the readout and metrics pipeline.

use physrc_abi::{Causality, Component, ComponentInfo, Role, Values, Variable};

/// The largest supported K; the output array has this length and entries
/// beyond `taps` stay zero.
const MAX_TAPS: usize = 64;

const TAPS: u32 = 0;
const U: u32 = 1;
const Y: u32 = 2;

pub struct DelayLine {
    taps: usize,
    /// Ring buffer of the last `taps` inputs; `head` is the newest.
    history: Vec<f64>,
    head: usize,
}

impl Component for DelayLine {
    fn info() -> ComponentInfo {
        ComponentInfo {
            id: "delay-line".into(),
            name: "Delay line".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            description: "Outputs the last K inputs: y[0] = u_k, y[1] = u_{k-1}, ... Each do_step \
                          shifts once, whatever h is."
                .into(),
            role: Role::Model,
            deterministic: true,
            variables: vec![
                Variable::i64("taps", TAPS, Causality::Parameter, 51)
                    .structural(1, MAX_TAPS as i64)
                    .describe(&format!(
                        "number of delays K, 1..={MAX_TAPS}; y has K values"
                    )),
                Variable::f64("u", U, Causality::Input, 0.0).describe("input sample u_k"),
                Variable::f64s("y", Y, Causality::Output, &[0.0])
                    .sized_by(TAPS)
                    .describe("y[i] = u_{k-i}"),
            ],
        }
    }

    fn build(params: &Values, _start_time: f64) -> Result<Self, String> {
        let taps = params.i64(TAPS);
        if !(1..=MAX_TAPS as i64).contains(&taps) {
            return Err(format!(
                "parameter 'taps' must be in 1..={MAX_TAPS}, got {taps}"
            ));
        }
        Ok(DelayLine {
            taps: taps as usize,
            history: vec![0.0; taps as usize],
            head: 0,
        })
    }

    fn step(&mut self, vars: &Values, _t: f64, _h: f64) -> Result<(), String> {
        self.head = (self.head + 1) % self.taps;
        self.history[self.head] = vars.f64(U);
        Ok(())
    }

    fn write_outputs(&self, vars: &mut Values) {
        let y = vars.f64s_mut(Y);
        for (i, out) in y.iter_mut().enumerate() {
            *out = self.history[(self.head + self.taps - i) % self.taps];
        }
    }

    fn supports_state() -> bool {
        true
    }

    fn save_state(&self, out: &mut Vec<f64>) -> bool {
        out.push(self.head as f64);
        out.extend_from_slice(&self.history);
        true
    }

    fn load_state(&mut self, state: &[f64]) -> Result<(), String> {
        if state.len() != 1 + self.taps {
            return Err(format!(
                "state has {} values, expected {}",
                state.len(),
                1 + self.taps
            ));
        }
        self.head = state[0] as usize % self.taps;
        self.history.copy_from_slice(&state[1..]);
        Ok(())
    }
}

physrc_abi::export_components!(DelayLine);
