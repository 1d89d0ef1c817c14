//! Two test reservoirs in one library (which also exercises a factory with
//! several components):
//!
//! * `narma2-regressors`: its nodes are exactly the regressors of NARMA2,
//!   [y_{k−1}, y_{k−1}·y_{k−2}, ν_k³], so a correct pipeline fits NARMA2 to
//!   rounding error — and any off-by-one between nodes and targets shows.
//! * `noise`: nodes of seeded uniform noise independent of the input, so
//!   every capacity must vanish.

use physrc_abi::{Causality, Component, ComponentInfo, Role, Values, Variable};

const SCALE: u32 = 0;
const U: u32 = 1;
const X: u32 = 2;

pub struct Narma2Regressors {
    scale: f64,
    /// y_{k−1}, y_{k−2} of the NARMA2 system driven so far.
    y1: f64,
    y2: f64,
    nodes: [f64; 3],
}

impl Component for Narma2Regressors {
    fn info() -> ComponentInfo {
        ComponentInfo {
            id: "narma2-regressors".into(),
            name: "NARMA2 regressors (test oracle)".into(),
            version: "0.1.0".into(),
            description: "After the step consuming u_k: x = [y_{k-1}, y_{k-1} y_{k-2}, nu_k^3].".into(),
            role: Role::Model,
            deterministic: true,
            variables: vec![
                Variable::f64("scale", SCALE, Causality::Parameter, 0.2),
                Variable::f64("u", U, Causality::Input, 0.0),
                Variable::f64s("x", X, Causality::Output, &[0.0; 3]),
            ],
        }
    }

    fn build(params: &Values, _: f64) -> Result<Self, String> {
        Ok(Narma2Regressors { scale: params.f64(SCALE), y1: 0.0, y2: 0.0, nodes: [0.0; 3] })
    }

    fn step(&mut self, vars: &Values, _: f64, _: f64) -> Result<(), String> {
        let nu = self.scale * vars.f64(U);
        self.nodes = [self.y1, self.y1 * self.y2, nu * nu * nu];
        let y = 0.4 * self.y1 + 0.4 * self.y1 * self.y2 + 0.6 * nu * nu * nu + 0.1;
        self.y2 = self.y1;
        self.y1 = y;
        Ok(())
    }

    fn write_outputs(&self, vars: &mut Values) {
        vars.f64s_mut(X).copy_from_slice(&self.nodes);
    }
}

const SEED: u32 = 0;
const NOISE_U: u32 = 1;
const NOISE_X: u32 = 2;
const NOISE_NODES: usize = 20;

pub struct Noise {
    state: u64,
    nodes: [f64; NOISE_NODES],
}

impl Noise {
    /// splitmix64: plenty for test noise.
    fn next(&mut self) -> f64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

impl Component for Noise {
    fn info() -> ComponentInfo {
        ComponentInfo {
            id: "noise".into(),
            name: "Input-independent noise (test oracle)".into(),
            version: "0.1.0".into(),
            description: "20 nodes of i.i.d. uniform noise that ignore the input.".into(),
            role: Role::Model,
            deterministic: true,
            variables: vec![
                Variable::i64("seed", SEED, Causality::Parameter, 99),
                Variable::f64("u", NOISE_U, Causality::Input, 0.0),
                Variable::f64s("x", NOISE_X, Causality::Output, &[0.0; NOISE_NODES]),
            ],
        }
    }

    fn build(params: &Values, _: f64) -> Result<Self, String> {
        Ok(Noise { state: params.i64(SEED) as u64, nodes: [0.0; NOISE_NODES] })
    }

    fn step(&mut self, _: &Values, _: f64, _: f64) -> Result<(), String> {
        for i in 0..NOISE_NODES {
            self.nodes[i] = self.next();
        }
        Ok(())
    }

    fn write_outputs(&self, vars: &mut Values) {
        vars.f64s_mut(NOISE_X).copy_from_slice(&self.nodes);
    }
}

physrc_abi::export_components!(Narma2Regressors, Noise);
