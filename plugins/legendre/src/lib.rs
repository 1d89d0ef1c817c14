//! `legendre`: the memory-capacity targets of the paper (Torres, Nakajima &
//! Godage 2018; Dambre et al. 2012). For degree n = 1..10 and delay
//! d = 0..50 it outputs P_n(2 u_{k−d} − 1), the Legendre polynomial of the
//! delayed input mapped from [0, 1] to [−1, 1]. Legendre polynomials are
//! orthogonal under the uniform input distribution, so the memory functions
//! MF_{n,d} of different (n, d) measure non-overlapping capacities and sum
//! to C_n.
//!
//! Inputs before the first step count as u = 0, as the history of NARMA and
//! of every reservoir does (zero history); they affect the first 50 steps.

use physrc_abi::{Causality, Component, ComponentInfo, Role, Values, Variable};

const U: u32 = 0;
const P: u32 = 1;

/// Highest polynomial degree.
const DEGREES: usize = 10;
/// Largest delay d; delays are 0..=MAX_DELAY.
const MAX_DELAY: usize = 50;
const DELAYS: usize = MAX_DELAY + 1;
/// The input assumed before the first step.
const PRE_INPUT: f64 = 0.0;

/// P_1(x) ..= P_DEGREES(x) by Bonnet's recurrence
/// (n+1) P_{n+1} = (2n+1) x P_n − n P_{n−1}, which is stable on [−1, 1]
/// (unlike expanding the monomial form, whose coefficients reach 10⁵ at n = 10).
pub fn legendre_all(x: f64) -> [f64; DEGREES] {
    let mut out = [0.0; DEGREES];
    let (mut prev, mut cur) = (1.0, x); // P_0, P_1
    out[0] = cur;
    for (n, slot) in out.iter_mut().enumerate().skip(1) {
        let nf = n as f64;
        let next = ((2.0 * nf + 1.0) * x * cur - nf * prev) / (nf + 1.0);
        prev = cur;
        cur = next;
        *slot = cur;
    }
    out
}

pub struct Legendre {
    /// Ring buffer of the last DELAYS inputs; `head` is u_k.
    history: [f64; DELAYS],
    head: usize,
}

impl Component for Legendre {
    fn info() -> ComponentInfo {
        ComponentInfo {
            id: "legendre".into(),
            name: "Legendre memory targets".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            description: "Memory-capacity targets p[(n-1)*51 + d] = P_n(2 u_{k-d} - 1) for degree \
                          n = 1..10 and delay d = 0..50 (510 values), Legendre polynomials by the \
                          three-term recurrence. Alignment: each do_step consumes the current \
                          input u_k, and afterwards p holds the targets for timestep k (d = 0 is \
                          u_k itself). One do_step is one timestep whatever h is. Inputs before \
                          the first step count as u = 0 (zero history, as NARMA and the models); \
                          they affect the first 50 steps."
                .into(),
            role: Role::Task,
            deterministic: true,
            variables: vec![
                Variable::f64("u", U, Causality::Input, PRE_INPUT)
                    .describe("input sample u_k, expected in [0, 1]"),
                Variable::f64s("p", P, Causality::Output, &start_outputs())
                    .describe("p[(n-1)*51 + d] = P_n(2 u_{k-d} - 1), n = 1..10, d = 0..50"),
            ],
        }
    }

    fn build(_params: &Values, _start_time: f64) -> Result<Self, String> {
        Ok(Legendre {
            history: [PRE_INPUT; DELAYS],
            head: 0,
        })
    }

    fn step(&mut self, vars: &Values, _t: f64, _h: f64) -> Result<(), String> {
        self.head = (self.head + 1) % DELAYS;
        self.history[self.head] = vars.f64(U);
        Ok(())
    }

    fn write_outputs(&self, vars: &mut Values) {
        let p = vars.f64s_mut(P);
        for d in 0..DELAYS {
            let u = self.history[(self.head + DELAYS - d) % DELAYS];
            for (n, value) in legendre_all(2.0 * u - 1.0).into_iter().enumerate() {
                p[n * DELAYS + d] = value;
            }
        }
    }

    fn supports_state() -> bool {
        true
    }

    /// Layout: the inputs u_{k−d} for d = 0..=50 (newest first).
    fn save_state(&self, out: &mut Vec<f64>) -> bool {
        out.extend((0..DELAYS).map(|d| self.history[(self.head + DELAYS - d) % DELAYS]));
        true
    }

    fn load_state(&mut self, state: &[f64]) -> Result<(), String> {
        if state.len() != DELAYS {
            return Err(format!(
                "state has {} values, expected {DELAYS}",
                state.len()
            ));
        }
        if state.iter().any(|v| !v.is_finite()) {
            return Err("state holds non-finite inputs".into());
        }
        self.head = 0;
        for (d, &u) in state.iter().enumerate() {
            self.history[(DELAYS - d) % DELAYS] = u;
        }
        Ok(())
    }
}

/// Start values of `p`: every delay holds the pre-input 0, as after `build`.
fn start_outputs() -> Vec<f64> {
    let per_degree = legendre_all(2.0 * PRE_INPUT - 1.0);
    per_degree
        .iter()
        .flat_map(|&v| std::iter::repeat_n(v, DELAYS))
        .collect()
}

physrc_abi::export_components!(Legendre);

#[cfg(test)]
mod tests {
    use super::*;
    use physrc_abi::Layout;
    use std::sync::Arc;

    /// Explicit form P_n(x) = 2^n Σ_m C(n, m) C((n+m−1)/2, n) x^m with the
    /// generalized binomial coefficient, as written in the paper.
    fn explicit(n: usize, x: f64) -> f64 {
        let binom =
            |a: f64, k: usize| (0..k).fold(1.0, |acc, i| acc * (a - i as f64) / (i + 1) as f64);
        let sum: f64 = (0..=n)
            .map(|m| binom(n as f64, m) * binom((n + m) as f64 / 2.0 - 0.5, n) * x.powi(m as i32))
            .sum();
        2f64.powi(n as i32) * sum
    }

    #[test]
    fn known_values() {
        let at1 = legendre_all(1.0);
        let atm1 = legendre_all(-1.0);
        for n in 1..=DEGREES {
            assert!((at1[n - 1] - 1.0).abs() < 1e-14, "P_{n}(1)");
            let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
            assert!((atm1[n - 1] - sign).abs() < 1e-14, "P_{n}(-1)");
        }
        let at0 = legendre_all(0.0);
        assert_eq!(at0[1], -0.5);
        assert_eq!(at0[3], 0.375);
        assert!(at0.iter().step_by(2).all(|&v| v == 0.0), "odd P_n(0) = 0");
        // P_3(0.5) = (5/8 − 3/2)/2, P_4(x) = (35x⁴ − 30x² + 3)/8.
        assert!((legendre_all(0.5)[2] + 0.4375).abs() < 1e-15);
        let x: f64 = 0.3;
        let p4 = (35.0 * x.powi(4) - 30.0 * x * x + 3.0) / 8.0;
        assert!((legendre_all(x)[3] - p4).abs() < 1e-15);
    }

    #[test]
    fn recurrence_matches_explicit_form() {
        for i in 0..=40 {
            let x = -1.0 + i as f64 / 20.0;
            let p = legendre_all(x);
            for n in 1..=DEGREES {
                let e = explicit(n, x);
                assert!(
                    (p[n - 1] - e).abs() < 1e-9,
                    "P_{n}({x}): {} vs {e}",
                    p[n - 1]
                );
            }
        }
    }

    fn values() -> Values {
        Arc::new(Layout::new(&Legendre::info().variables)).start_values()
    }

    #[test]
    fn outputs_follow_the_delayed_inputs() {
        let mut v = values();
        let mut c = Legendre::build(&v, 0.0).unwrap();
        let start = v.f64s(P).to_vec();
        c.write_outputs(&mut v);
        assert_eq!(v.f64s(P), &start[..], "start values match the built state");
        let u: Vec<f64> = (0..80).map(|k| (k as f64 * 0.37).fract()).collect();
        for (k, &uk) in u.iter().enumerate() {
            v.f64s_mut(U)[0] = uk;
            c.step(&v, 0.0, 1.0).unwrap();
            c.write_outputs(&mut v);
            let p = v.f64s(P);
            for d in 0..DELAYS {
                let ud = if d <= k { u[k - d] } else { PRE_INPUT };
                let want = legendre_all(2.0 * ud - 1.0);
                for n in 0..DEGREES {
                    assert_eq!(
                        p[n * DELAYS + d],
                        want[n],
                        "k = {k}, n = {}, d = {d}",
                        n + 1
                    );
                }
            }
            assert_eq!(p[0], 2.0 * uk - 1.0, "P_1 at d = 0 is the mapped input");
        }
    }

    #[test]
    fn snapshot_round_trip() {
        let mut v = values();
        let mut a = Legendre::build(&v, 0.0).unwrap();
        for k in 0..70 {
            v.f64s_mut(U)[0] = (k as f64 * 0.61).fract();
            a.step(&v, 0.0, 1.0).unwrap();
        }
        let mut snap = Vec::new();
        assert!(a.save_state(&mut snap));
        let mut b = Legendre::build(&v, 0.0).unwrap();
        b.load_state(&snap).unwrap();
        let mut w = v.clone();
        for k in 0..60 {
            let uk = (k as f64 * 0.29).fract();
            v.f64s_mut(U)[0] = uk;
            w.f64s_mut(U)[0] = uk;
            a.step(&v, 0.0, 1.0).unwrap();
            b.step(&w, 0.0, 1.0).unwrap();
            a.write_outputs(&mut v);
            b.write_outputs(&mut w);
            assert_eq!(v.f64s(P), w.f64s(P));
        }
        assert!(b.load_state(&snap[..50]).is_err());
    }
}
