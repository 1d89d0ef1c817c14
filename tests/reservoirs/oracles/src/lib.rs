//! Test reservoirs in one library (which also exercises a factory with
//! several components):
//!
//! * `narma2-regressors`: its nodes are exactly the regressors of NARMA2,
//!   [y_{k−1}, y_{k−1}·y_{k−2}, ν_k³], so a correct pipeline fits NARMA2 to
//!   rounding error — and any off-by-one between nodes and targets shows.
//! * `noise`: nodes of seeded uniform noise independent of the input, so
//!   every capacity must vanish.
//! * `flaky`: a 3-tap delay line that fails on purpose (NaN or infinite
//!   outputs, a step error, a failed initialisation, a panic, an abort or a
//!   segfault), optionally only on trials whose first input exceeds a
//!   threshold, so a sweep has some failing trials deterministically.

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
            description: "After the step consuming u_k: x = [y_{k-1}, y_{k-1} y_{k-2}, nu_k^3]."
                .into(),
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
        Ok(Narma2Regressors {
            scale: params.f64(SCALE),
            y1: 0.0,
            y2: 0.0,
            nodes: [0.0; 3],
        })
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
    /// splitmix64 (physrc's one): plenty for test noise.
    fn next(&mut self) -> f64 {
        physrc_prng::to_unit(physrc_prng::splitmix64(&mut self.state))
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
        Ok(Noise {
            state: params.i64(SEED) as u64,
            nodes: [0.0; NOISE_NODES],
        })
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

const FAIL_MODE: u32 = 0;
const FAIL_AFTER: u32 = 1;
const FAIL_ABOVE: u32 = 2;
const FLAKY_U: u32 = 3;
const FLAKY_X: u32 = 4;

/// What `flaky` does when it fails.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum FailMode {
    Never,
    /// Outputs become NaN (the export layer answers DISCARD).
    Nan,
    /// `step` panics (the export layer answers FATAL and poisons the instance).
    Panic,
    /// The process aborts (SIGABRT).
    Abort,
    /// The process reads unmapped memory (SIGSEGV).
    Segfault,
    /// `step` returns an error (DISCARD).
    StepError,
    /// Outputs grow by 1e100 per step until they overflow to infinity.
    Diverge,
    /// `build` refuses the parameters (ERROR at exit_initialization).
    InitError,
    /// `step` never returns.
    Hang,
}

impl FailMode {
    fn from_code(code: i64) -> Option<FailMode> {
        use FailMode::*;
        [
            Never, Nan, Panic, Abort, Segfault, StepError, Diverge, InitError, Hang,
        ]
        .get(usize::try_from(code).ok()?)
        .copied()
    }
}

pub struct Flaky {
    mode: FailMode,
    fail_after: i64,
    fail_above: f64,
    /// The first input seen, if any.
    first: Option<f64>,
    steps: i64,
    /// Overflow factor once diverging.
    growth: f64,
    nodes: [f64; 3],
}

impl Component for Flaky {
    fn info() -> ComponentInfo {
        ComponentInfo {
            id: "flaky".into(),
            name: "A delay line that fails on purpose (test oracle)".into(),
            version: "0.1.0".into(),
            description: "x = [u_k, u_{k-1}, u_{k-2}] until it fails as fail_mode says.".into(),
            role: Role::Model,
            deterministic: true,
            variables: vec![
                Variable::i64("fail_mode", FAIL_MODE, Causality::Parameter, 0).describe(
                    "0 never, 1 NaN output, 2 panic, 3 abort, 4 segfault, 5 step error, 6 diverge to inf, 7 init error, 8 hang",
                ),
                Variable::i64("fail_after", FAIL_AFTER, Causality::Parameter, 0)
                    .describe("steps that succeed before the failure"),
                Variable::f64("fail_above", FAIL_ABOVE, Causality::Parameter, f64::MIN)
                    .describe("fail only if the first input is greater than this"),
                Variable::f64("u", FLAKY_U, Causality::Input, 0.0),
                Variable::f64s("x", FLAKY_X, Causality::Output, &[0.0; 3]),
            ],
        }
    }

    fn build(params: &Values, _: f64) -> Result<Self, String> {
        let code = params.i64(FAIL_MODE);
        let mode = FailMode::from_code(code)
            .ok_or_else(|| format!("parameter 'fail_mode' must be in 0..=8, got {code}"))?;
        if mode == FailMode::InitError {
            return Err("fail_mode = 7: refusing to initialise, as asked".into());
        }
        Ok(Flaky {
            mode,
            fail_after: params.i64(FAIL_AFTER),
            fail_above: params.f64(FAIL_ABOVE),
            first: None,
            steps: 0,
            growth: 1.0,
            nodes: [0.0; 3],
        })
    }

    fn step(&mut self, vars: &Values, _: f64, _: f64) -> Result<(), String> {
        let u = vars.f64(FLAKY_U);
        let first = *self.first.get_or_insert(u);
        self.nodes = [u, self.nodes[0], self.nodes[1]];
        self.steps += 1;
        if self.steps <= self.fail_after || first <= self.fail_above {
            return Ok(());
        }
        match self.mode {
            FailMode::Never | FailMode::InitError => {}
            FailMode::Nan => self.nodes[0] = f64::NAN,
            FailMode::Panic => panic!("flaky: panicking at step {}, as asked", self.steps),
            FailMode::Abort => std::process::abort(),
            FailMode::Segfault => {
                // A real invalid access (not raise()), so the default action
                // runs whatever handlers the host installed. Non-null and
                // aligned: no debug precondition check turns it into an abort.
                let bad = 8usize as *const u64;
                // SAFETY: none: crashing is the point of this mode.
                let _ = unsafe { std::ptr::read_volatile(bad) };
            }
            FailMode::StepError => {
                return Err(format!("flaky: step {} fails, as asked", self.steps))
            }
            FailMode::Hang => loop {
                std::thread::sleep(std::time::Duration::from_secs(3600));
            },
            FailMode::Diverge => {
                self.growth *= 1e100;
                self.nodes = self.nodes.map(|x| (x + 1.0) * self.growth);
            }
        }
        Ok(())
    }

    fn write_outputs(&self, vars: &mut Values) {
        vars.f64s_mut(FLAKY_X).copy_from_slice(&self.nodes);
    }
}

physrc_abi::export_components!(Narma2Regressors, Noise, Flaky);
