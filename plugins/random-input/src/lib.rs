//! `random-input`: the input generator of a trial. It emits the i.i.d.
//! stream u_0, u_1, ... uniform on [low, high) (the paper drives the arm with
//! u_k uniform on [0, 1]) that the host feeds to the body through the input
//! layer and to every task plugin.
//!
//! The stream is a pure function of `seed` (xoshiro256** seeded through
//! splitmix64, see `physrc-prng`), so a trial is reproducible from its seed
//! alone, whatever thread or process runs it.

use physrc_abi::{Causality, Component, ComponentInfo, Role, Values, Variable};
use physrc_prng::{Xoshiro256StarStar, STATE_WORDS};

const SEED: u32 = 0;
const LOW: u32 = 1;
const HIGH: u32 = 2;
const U: u32 = 3;

pub struct RandomInput {
    rng: Xoshiro256StarStar,
    low: f64,
    high: f64,
    /// The draw currently on the output.
    current: f64,
}

impl Component for RandomInput {
    fn info() -> ComponentInfo {
        ComponentInfo {
            id: "random-input".into(),
            name: "Uniform random input".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            description: "I.i.d. input stream uniform on [low, high), seeded. After \
                          exit_initialization u holds the first draw u_0; each do_step (whatever \
                          h is) advances to the next draw, so after the k-th step u = u_k. \
                          Generator: xoshiro256** seeded through splitmix64 of the seed; the same \
                          seed always gives the same stream, different seeds give independent \
                          streams."
                .into(),
            role: Role::Input,
            deterministic: true,
            variables: vec![
                Variable::i64("seed", SEED, Causality::Parameter, 1)
                    .describe("seed of the stream; any 64-bit value"),
                Variable::f64("low", LOW, Causality::Parameter, 0.0)
                    .describe("lower bound of the uniform distribution (inclusive)"),
                Variable::f64("high", HIGH, Causality::Parameter, 1.0)
                    .describe("upper bound of the uniform distribution (exclusive), > low"),
                Variable::f64("u", U, Causality::Output, 0.0)
                    .describe("the current draw u_k, uniform on [low, high)"),
            ],
        }
    }

    fn build(params: &Values, _start_time: f64) -> Result<Self, String> {
        let (low, high) = (params.f64(LOW), params.f64(HIGH));
        if !low.is_finite() {
            return Err(format!("parameter 'low' must be finite, got {low}"));
        }
        if !high.is_finite() {
            return Err(format!("parameter 'high' must be finite, got {high}"));
        }
        if low >= high {
            return Err(format!(
                "parameter 'high' ({high}) must be greater than parameter 'low' ({low})"
            ));
        }
        if !(high - low).is_finite() {
            return Err(format!(
                "parameters 'low' and 'high' span a range too wide for f64 ({low} to {high})"
            ));
        }
        let mut rng = Xoshiro256StarStar::seed_from_i64(params.i64(SEED));
        let current = rng.uniform(low, high);
        Ok(RandomInput {
            rng,
            low,
            high,
            current,
        })
    }

    fn step(&mut self, _vars: &Values, _t: f64, _h: f64) -> Result<(), String> {
        // One draw per step: the host's timestep, not simulated time, indexes
        // the stream (u_k is held over the whole step τ).
        self.current = self.rng.uniform(self.low, self.high);
        Ok(())
    }

    fn write_outputs(&self, vars: &mut Values) {
        vars.f64s_mut(U)[0] = self.current;
    }

    fn supports_state() -> bool {
        true
    }

    /// Layout: [current draw, 8 PRNG words].
    fn save_state(&self, out: &mut Vec<f64>) -> bool {
        out.push(self.current);
        self.rng.save(out);
        true
    }

    fn load_state(&mut self, state: &[f64]) -> Result<(), String> {
        if state.len() != 1 + STATE_WORDS {
            return Err(format!(
                "state has {} values, expected {}",
                state.len(),
                1 + STATE_WORDS
            ));
        }
        let current = state[0];
        if !(current >= self.low && current < self.high) {
            return Err(format!(
                "state holds u = {current}, outside [{}, {})",
                self.low, self.high
            ));
        }
        self.rng = Xoshiro256StarStar::load(&state[1..])?;
        self.current = current;
        Ok(())
    }
}

physrc_abi::export_components!(RandomInput);

#[cfg(test)]
mod tests {
    use super::*;
    use physrc_abi::Layout;
    use std::sync::Arc;

    fn params(seed: i64, low: f64, high: f64) -> Values {
        let layout = Arc::new(Layout::new(&RandomInput::info().variables));
        let mut v = layout.start_values();
        v.i64s_mut(SEED)[0] = seed;
        v.f64s_mut(LOW)[0] = low;
        v.f64s_mut(HIGH)[0] = high;
        v
    }

    /// u_0 .. u_{n-1} as the host sees them through the trait.
    fn stream(seed: i64, low: f64, high: f64, n: usize) -> Vec<f64> {
        let mut v = params(seed, low, high);
        let mut c = RandomInput::build(&v, 0.0).unwrap();
        let mut out = Vec::with_capacity(n);
        c.write_outputs(&mut v);
        for k in 0..n {
            out.push(v.f64(U));
            c.step(&v, k as f64 * 0.25, 0.25).unwrap();
            c.write_outputs(&mut v);
        }
        out
    }

    fn mean(x: &[f64]) -> f64 {
        x.iter().sum::<f64>() / x.len() as f64
    }

    fn correlation(a: &[f64], b: &[f64]) -> f64 {
        let (ma, mb) = (mean(a), mean(b));
        let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
        let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
        let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
        cov / (va * vb).sqrt()
    }

    const N: usize = 100_000;

    #[test]
    fn same_seed_same_stream() {
        assert_eq!(stream(1, 0.0, 1.0, 1000), stream(1, 0.0, 1.0, 1000));
    }

    #[test]
    fn moments_match_uniform() {
        let u = stream(1, 0.0, 1.0, N);
        assert!(u.iter().all(|x| (0.0..1.0).contains(x)));
        // Standard error of the mean is 0.289/sqrt(N) ≈ 0.0009.
        assert!((mean(&u) - 0.5).abs() < 0.005, "mean {}", mean(&u));
        let var = u.iter().map(|x| (x - 0.5).powi(2)).sum::<f64>() / N as f64;
        assert!((var - 1.0 / 12.0).abs() < 0.002, "variance {var}");
        // Serial independence: lag-1 autocorrelation ≈ 0 (s.e. 1/sqrt(N)).
        let lag1 = correlation(&u[..N - 1], &u[1..]);
        assert!(lag1.abs() < 0.016, "lag-1 autocorrelation {lag1}");
    }

    #[test]
    fn different_seeds_are_uncorrelated() {
        let a = stream(1, 0.0, 1.0, N);
        for seed in [2, 3, -1, i64::MAX] {
            let b = stream(seed, 0.0, 1.0, N);
            let r = correlation(&a, &b);
            assert!(r.abs() < 0.016, "seed 1 vs {seed}: correlation {r}");
        }
    }

    #[test]
    fn bounds_are_respected() {
        let u = stream(9, -2.0, 3.0, N);
        assert!(u.iter().all(|x| (-2.0..3.0).contains(x)));
        assert!((mean(&u) - 0.5).abs() < 0.03);
    }

    #[test]
    fn bad_parameters_name_the_parameter() {
        let err = |low, high| {
            RandomInput::build(&params(1, low, high), 0.0)
                .err()
                .unwrap()
        };
        assert!(err(1.0, 1.0).contains("'high'"));
        assert!(err(2.0, 1.0).contains("'low'"));
        assert!(err(f64::NAN, 1.0).contains("'low'"));
        assert!(err(0.0, f64::INFINITY).contains("'high'"));
        assert!(err(-f64::MAX, f64::MAX).contains("too wide"));
    }

    #[test]
    fn snapshot_round_trip() {
        let mut v = params(3, 0.0, 1.0);
        let mut a = RandomInput::build(&v, 0.0).unwrap();
        for _ in 0..10 {
            a.step(&v, 0.0, 1.0).unwrap();
        }
        let mut snap = Vec::new();
        assert!(a.save_state(&mut snap));
        let mut b = RandomInput::build(&v, 0.0).unwrap();
        b.load_state(&snap).unwrap();
        let mut w = v.clone();
        a.write_outputs(&mut v);
        b.write_outputs(&mut w);
        assert_eq!(v.f64(U), w.f64(U));
        for _ in 0..100 {
            a.step(&v, 0.0, 1.0).unwrap();
            b.step(&w, 0.0, 1.0).unwrap();
            a.write_outputs(&mut v);
            b.write_outputs(&mut w);
            assert_eq!(v.f64(U), w.f64(U));
        }
        assert!(b.load_state(&snap[..5]).is_err());
    }
}
