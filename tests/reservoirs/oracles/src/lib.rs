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
//! * `cross-term`: one node, exactly (2u_{k−1} − 1)(2u_{k−2} − 1): its only
//!   information processing capacity is 1 for that cross term.
//! * `linear`: diagonal linear filters x_i,k = a_i x_i,k−1 + u_k with
//!   distinct poles: a linear reservoir, all capacity at degree 1.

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
    /// `step` takes a second once, then the trial goes on normally.
    Slow,
    /// Code 20: prints `.` to stdout without a newline, once, and goes on
    /// (a plugin's stray output must not spoil an isolated worker's result).
    PrintDot,
    /// Code 21: prints a forged worker record line to stdout, once, and goes on.
    PrintForged,
}

impl FailMode {
    fn from_code(code: i64) -> Option<FailMode> {
        use FailMode::*;
        match code {
            20 => return Some(PrintDot),
            21 => return Some(PrintForged),
            _ => {}
        }
        [
            Never, Nan, Panic, Abort, Segfault, StepError, Diverge, InitError, Hang, Slow,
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
                    "0 never, 1 NaN output, 2 panic, 3 abort, 4 segfault, 5 step error, 6 diverge to inf, 7 init error, 8 hang, 9 one slow step (1 s), 20 print a stray '.', 21 print a forged worker record",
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
            .ok_or_else(|| format!("parameter 'fail_mode' must be in 0..=9, 20 or 21, got {code}"))?;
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
            FailMode::Slow if self.steps == self.fail_after + 1 => {
                std::thread::sleep(std::time::Duration::from_secs(1));
            }
            FailMode::Slow => {}
            FailMode::PrintDot | FailMode::PrintForged if self.steps == self.fail_after + 1 => {
                use std::io::Write;
                let text = if self.mode == FailMode::PrintDot {
                    ".".to_string()
                } else {
                    "physrc-record {\"scenario\":\"forged\",\"trial\":0}\n".to_string()
                };
                let mut out = std::io::stdout();
                let _ = out.write_all(text.as_bytes());
                let _ = out.flush();
            }
            FailMode::PrintDot | FailMode::PrintForged => {}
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

const CROSS_U: u32 = 0;
const CROSS_X: u32 = 1;

pub struct CrossTerm {
    /// u_{k−1}, u_{k−2} seen so far.
    history: [f64; 2],
    node: f64,
}

impl Component for CrossTerm {
    fn info() -> ComponentInfo {
        ComponentInfo {
            id: "cross-term".into(),
            name: "One cross-term node (test oracle)".into(),
            version: "0.1.0".into(),
            description: "After the step consuming u_k: x = (2u_{k-1} - 1)(2u_{k-2} - 1).".into(),
            role: Role::Model,
            deterministic: true,
            variables: vec![
                Variable::f64("u", CROSS_U, Causality::Input, 0.0),
                Variable::f64s("x", CROSS_X, Causality::Output, &[0.0]),
            ],
        }
    }

    fn build(_: &Values, _: f64) -> Result<Self, String> {
        Ok(CrossTerm {
            history: [0.5; 2],
            node: 0.0,
        })
    }

    fn step(&mut self, vars: &Values, _: f64, _: f64) -> Result<(), String> {
        let [u1, u2] = self.history;
        self.node = (2.0 * u1 - 1.0) * (2.0 * u2 - 1.0);
        self.history = [vars.f64(CROSS_U), u1];
        Ok(())
    }

    fn write_outputs(&self, vars: &mut Values) {
        vars.f64s_mut(CROSS_X)[0] = self.node;
    }
}

const LINEAR_U: u32 = 0;
const LINEAR_X: u32 = 1;
/// Distinct poles: the filters' impulse responses are independent, so the
/// node matrix has full rank 8 and fading memory.
const POLES: [f64; 8] = [-0.6, -0.4, -0.2, 0.0, 0.2, 0.4, 0.6, 0.7];

pub struct Linear {
    x: [f64; 8],
}

impl Component for Linear {
    fn info() -> ComponentInfo {
        ComponentInfo {
            id: "linear".into(),
            name: "Diagonal linear reservoir (test oracle)".into(),
            version: "0.1.0".into(),
            description: "x_i,k = a_i x_i,k-1 + u_k, a = -0.6, -0.4, -0.2, 0, 0.2, 0.4, 0.6, 0.7."
                .into(),
            role: Role::Model,
            deterministic: true,
            variables: vec![
                Variable::f64("u", LINEAR_U, Causality::Input, 0.0),
                Variable::f64s("x", LINEAR_X, Causality::Output, &[0.0; 8]),
            ],
        }
    }

    fn build(_: &Values, _: f64) -> Result<Self, String> {
        Ok(Linear { x: [0.0; 8] })
    }

    fn step(&mut self, vars: &Values, _: f64, _: f64) -> Result<(), String> {
        let u = vars.f64(LINEAR_U);
        for (x, a) in self.x.iter_mut().zip(POLES) {
            *x = a * *x + u;
        }
        Ok(())
    }

    fn write_outputs(&self, vars: &mut Values) {
        vars.f64s_mut(LINEAR_X).copy_from_slice(&self.x);
    }
}

physrc_abi::export_components!(Narma2Regressors, Noise, Flaky, CrossTerm, Linear);
