//! `esn`: a leaky-integrator echo state network, the standard software
//! reservoir against which the arm's information processing is compared
//! (same host, same input stream, same readout and metrics).
//!
//! Update (Jaeger 2007; Lukoševičius 2012, "A practical guide to applying
//! echo state networks"), with the state after consuming u_k:
//!
//!   x_k = (1 − a) x_{k−1} + a · tanh(W x_{k−1} + w_in u_k + b),  x_{−1} = 0
//!
//! so x_k already depends on u_k (delay 0 is in the readout's reach, as for
//! the delay line). W is n×n with a `density` fraction of nonzero entries
//! drawn uniform on [−1, 1), then rescaled so its spectral radius (largest
//! |eigenvalue| of the nonsymmetric matrix) equals `spectral_radius`;
//! w_in = input_scaling · U[−1, 1)^n; b = bias_scaling · U[−1, 1)^n.

use nalgebra::{DMatrix, DVector, Schur};
use physrc_abi::{Causality, Component, ComponentInfo, Role, Values, Variable};
use physrc_prng::Xoshiro256StarStar;

const N: u32 = 0;
const SPECTRAL_RADIUS: u32 = 1;
const INPUT_SCALING: u32 = 2;
const LEAK: u32 = 3;
const DENSITY: u32 = 4;
const SEED: u32 = 5;
const BIAS_SCALING: u32 = 6;
const U: u32 = 7;
const X: u32 = 8;

/// Largest network; the output array has this length and entries ≥ n stay 0.
pub const MAX_NODES: usize = 400;

/// Spectral radius of a square matrix: the largest modulus of its complex
/// eigenvalues (real Schur form; complex pairs come from its 2×2 blocks).
pub fn spectral_radius(m: &DMatrix<f64>) -> Result<f64, String> {
    let n = m.nrows();
    // Bounded iteration count so a pathological matrix fails cleanly instead
    // of looping; random matrices converge in a few iterations per eigenvalue.
    let schur = Schur::try_new(m.clone(), f64::EPSILON, 1000 * n.max(1))
        .ok_or_else(|| format!("eigenvalue iteration did not converge for the {n}×{n} matrix"))?;
    Ok(schur
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max))
}

pub struct Esn {
    n: usize,
    leak: f64,
    w: DMatrix<f64>,
    w_in: DVector<f64>,
    bias: DVector<f64>,
    x: DVector<f64>,
}

impl Esn {
    /// The recurrent matrix (for tests and diagnostics).
    pub fn weights(&self) -> &DMatrix<f64> {
        &self.w
    }
}

fn check(name: &str, value: f64, ok: bool, want: &str) -> Result<f64, String> {
    if value.is_finite() && ok {
        Ok(value)
    } else {
        Err(format!("parameter '{name}' must be {want}, got {value}"))
    }
}

impl Component for Esn {
    fn info() -> ComponentInfo {
        ComponentInfo {
            id: "esn".into(),
            name: "Echo state network".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            description: "Leaky tanh echo state network, x_k = (1 - leak) x_{k-1} + leak * \
                          tanh(W x_{k-1} + w_in u_k + b), x_{-1} = 0. W has a `density` fraction \
                          of nonzero U[-1, 1) entries, rescaled to the given spectral radius; \
                          w_in = input_scaling * U[-1, 1)^n; b = bias_scaling * U[-1, 1)^n; all \
                          drawn from xoshiro256** seeded by `seed` (draw order: w_in, b, then W \
                          row by row, two draws per entry: keep-test, value). Each do_step is one \
                          network update consuming u_k, whatever h is; afterwards x holds x_k."
                .into(),
            role: Role::Model,
            deterministic: true,
            variables: vec![
                Variable::i64("n", N, Causality::Parameter, 100)
                    .structural(1, MAX_NODES as i64)
                    .describe(&format!("number of nodes, 1..={MAX_NODES}; x has n values")),
                Variable::f64(
                    "spectral_radius",
                    SPECTRAL_RADIUS,
                    Causality::Parameter,
                    0.9,
                )
                .describe("spectral radius of W after rescaling, >= 0"),
                Variable::f64("input_scaling", INPUT_SCALING, Causality::Parameter, 1.0)
                    .describe("input weights are uniform on [-input_scaling, input_scaling), >= 0"),
                Variable::f64("leak", LEAK, Causality::Parameter, 1.0)
                    .describe("leak rate a in (0, 1]; 1 is a non-leaky network"),
                Variable::f64("density", DENSITY, Causality::Parameter, 1.0).describe(
                    "fraction of nonzero entries of W in (0, 1]; dense by default (sparsity \
                     only speeds up large networks, and small sparse W can be nilpotent)",
                ),
                Variable::i64("seed", SEED, Causality::Parameter, 1)
                    .describe("seed of W, w_in and b"),
                Variable::f64("bias_scaling", BIAS_SCALING, Causality::Parameter, 0.0).describe(
                    "bias weights are uniform on [-bias_scaling, bias_scaling), >= 0; 0 = no bias \
                     (u in [0, 1] already has a nonzero mean)",
                ),
                Variable::f64("u", U, Causality::Input, 0.0).describe("input sample u_k"),
                Variable::f64s("x", X, Causality::Output, &[0.0])
                    .sized_by(N)
                    .describe("node states x_k[i] in (-1, 1)"),
            ],
        }
    }

    fn build(params: &Values, _start_time: f64) -> Result<Self, String> {
        let n = params.i64(N);
        if !(1..=MAX_NODES as i64).contains(&n) {
            return Err(format!("parameter 'n' must be in 1..={MAX_NODES}, got {n}"));
        }
        let n = n as usize;
        let rho = params.f64(SPECTRAL_RADIUS);
        let rho = check("spectral_radius", rho, rho >= 0.0, "finite and >= 0")?;
        let s_in = params.f64(INPUT_SCALING);
        let s_in = check("input_scaling", s_in, s_in >= 0.0, "finite and >= 0")?;
        let leak = params.f64(LEAK);
        let leak = check("leak", leak, leak > 0.0 && leak <= 1.0, "in (0, 1]")?;
        let density = params.f64(DENSITY);
        let density = check(
            "density",
            density,
            density > 0.0 && density <= 1.0,
            "in (0, 1]",
        )?;
        let s_b = params.f64(BIAS_SCALING);
        let s_b = check("bias_scaling", s_b, s_b >= 0.0, "finite and >= 0")?;

        let mut rng = Xoshiro256StarStar::seed_from_i64(params.i64(SEED));
        let w_in = DVector::from_fn(n, |_, _| s_in * rng.uniform(-1.0, 1.0));
        let bias = DVector::from_fn(n, |_, _| s_b * rng.uniform(-1.0, 1.0));
        let mut w = DMatrix::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                // Two draws per entry whatever the density, so entries keep
                // their position in the stream when `density` changes.
                let keep = rng.next_f64() < density;
                let value = rng.uniform(-1.0, 1.0);
                if keep {
                    w[(i, j)] = value;
                }
            }
        }
        let raw = spectral_radius(&w)?;
        if rho > 0.0 {
            // A raw radius this small means W is (numerically) nilpotent:
            // rescaling would only amplify rounding noise.
            if raw < 1e-8 {
                return Err(format!(
                    "W drawn with 'density' {density} and 'seed' {} has spectral radius {raw:e}, \
                     too small to rescale; increase 'density' or 'n'",
                    params.i64(SEED)
                ));
            }
            w *= rho / raw;
        } else {
            w.fill(0.0);
        }
        Ok(Esn {
            n,
            leak,
            w,
            w_in,
            bias,
            x: DVector::zeros(n),
        })
    }

    fn step(&mut self, vars: &Values, _t: f64, _h: f64) -> Result<(), String> {
        let u = vars.f64(U);
        let mut pre = &self.w * &self.x;
        pre.axpy(u, &self.w_in, 1.0);
        pre += &self.bias;
        let a = self.leak;
        self.x
            .zip_apply(&pre, |x, p| *x = (1.0 - a) * *x + a * p.tanh());
        Ok(())
    }

    fn write_outputs(&self, vars: &mut Values) {
        vars.f64s_mut(X).copy_from_slice(self.x.as_slice());
    }

    fn supports_state() -> bool {
        true
    }

    /// Layout: x_k (n values); W, w_in and b are rebuilt from the parameters.
    fn save_state(&self, out: &mut Vec<f64>) -> bool {
        out.extend_from_slice(self.x.as_slice());
        true
    }

    fn load_state(&mut self, state: &[f64]) -> Result<(), String> {
        if state.len() != self.n {
            return Err(format!(
                "state has {} values, expected n = {}",
                state.len(),
                self.n
            ));
        }
        if state.iter().any(|v| !v.is_finite()) {
            return Err("state holds non-finite node values".into());
        }
        self.x.copy_from_slice(state);
        Ok(())
    }
}

physrc_abi::export_components!(Esn);

#[cfg(test)]
mod tests {
    use super::*;
    use physrc_abi::Layout;
    use std::sync::Arc;

    fn values(set: impl FnOnce(&mut Values)) -> Values {
        let mut v = Arc::new(Layout::new(&Esn::info().variables)).start_values();
        set(&mut v);
        // `x` follows `n`, as it would when the host sets it.
        v.restructured(&Esn::info().variables)
    }

    fn drive(c: &mut Esn, v: &mut Values, u: &[f64]) -> Vec<Vec<f64>> {
        u.iter()
            .map(|&uk| {
                v.f64s_mut(U)[0] = uk;
                c.step(v, 0.0, 1.0).unwrap();
                c.write_outputs(v);
                v.f64s(X).to_vec()
            })
            .collect()
    }

    fn inputs(n: usize, seed: u64) -> Vec<f64> {
        let mut r = Xoshiro256StarStar::seed_from_u64(seed);
        (0..n).map(|_| r.next_f64()).collect()
    }

    #[test]
    fn spectral_radius_of_known_matrices() {
        // Rotation-scaling block: eigenvalues ±2i, real part 0.
        let m = DMatrix::from_row_slice(2, 2, &[0.0, -2.0, 2.0, 0.0]);
        assert!((spectral_radius(&m).unwrap() - 2.0).abs() < 1e-12);
        // Companion-like 3×3 with eigenvalues 0.5 and 1 ± i (|1 ± i| = √2).
        let (a, b, c) = (0.5, 1.0, 1.0);
        let m = DMatrix::from_row_slice(3, 3, &[a, 0.0, 0.0, 0.0, b, -c, 0.0, c, b]);
        let q = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0]);
        let similar = &q * m * q.try_inverse().unwrap();
        assert!((spectral_radius(&similar).unwrap() - 2f64.sqrt()).abs() < 1e-10);
    }

    #[test]
    fn spectral_radius_is_the_parameter() {
        for (n, density, rho) in [
            (100, 1.0, 0.9),
            (400, 1.0, 0.95),
            (200, 0.1, 1.2),
            (1, 1.0, 0.5),
        ] {
            let v = values(|v| {
                v.i64s_mut(N)[0] = n;
                v.f64s_mut(DENSITY)[0] = density;
                v.f64s_mut(SPECTRAL_RADIUS)[0] = rho;
            });
            let c = Esn::build(&v, 0.0).unwrap();
            let got = spectral_radius(c.weights()).unwrap();
            assert!((got - rho).abs() < 1e-9, "n = {n}: {got} vs {rho}");
            // Independent check (Gelfand): ||W^k||^(1/k) → ρ from above, so
            // no eigenvalue larger than ρ was missed.
            let mut p = DMatrix::<f64>::identity(n as usize, n as usize);
            let k = 400;
            for _ in 0..k {
                p = c.weights() * p / rho;
            }
            let g = p.norm().powf(1.0 / k as f64) * rho;
            assert!(
                g >= rho * (1.0 - 1e-9) && g < rho * 1.05,
                "n = {n}: Gelfand {g}"
            );
        }
    }

    #[test]
    fn density_sets_the_fill() {
        let v = values(|v| {
            v.i64s_mut(N)[0] = 200;
            v.f64s_mut(DENSITY)[0] = 0.1;
        });
        let c = Esn::build(&v, 0.0).unwrap();
        let nonzero = c.weights().iter().filter(|&&w| w != 0.0).count() as f64;
        let fill = nonzero / (200.0 * 200.0);
        assert!((fill - 0.1).abs() < 0.01, "fill {fill}");
    }

    #[test]
    fn deterministic_and_seed_dependent() {
        let u = inputs(50, 3);
        let run = |seed: i64| {
            let mut v = values(|v| v.i64s_mut(SEED)[0] = seed);
            let mut c = Esn::build(&v, 0.0).unwrap();
            drive(&mut c, &mut v, &u)
        };
        let a = run(1);
        assert_eq!(a, run(1));
        assert_ne!(a, run(2));
        let last = a.last().unwrap();
        assert!(last[..100].iter().all(|x| x.abs() < 1.0));
        assert!(last[..100].iter().any(|&x| x != 0.0));
        assert!(last[100..].iter().all(|&x| x == 0.0), "entries >= n stay 0");
    }

    #[test]
    fn update_matches_the_formula() {
        let mut v = values(|v| {
            v.i64s_mut(N)[0] = 5;
            v.f64s_mut(LEAK)[0] = 0.3;
            v.f64s_mut(BIAS_SCALING)[0] = 0.2;
        });
        let mut c = Esn::build(&v, 0.0).unwrap();
        let (w, w_in, b) = (c.w.clone(), c.w_in.clone(), c.bias.clone());
        let mut x = [0.0; 5];
        for out in drive(&mut c, &mut v, &[0.4, 0.9, 0.1])
            .iter()
            .zip([0.4, 0.9, 0.1])
        {
            let (got, u) = out;
            let mut next = [0.0; 5];
            for i in 0..5 {
                let s: f64 = (0..5).map(|j| w[(i, j)] * x[j]).sum::<f64>() + w_in[i] * u + b[i];
                next[i] = 0.7 * x[i] + 0.3 * s.tanh();
            }
            x = next;
            for i in 0..5 {
                assert!((got[i] - x[i]).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn echo_state_property() {
        // Two different states driven by the same input converge (ρ < 1).
        let u = inputs(300, 5);
        let mut v = values(|_| {});
        let mut a = Esn::build(&v, 0.0).unwrap();
        let mut b = Esn::build(&v, 0.0).unwrap();
        b.load_state(&vec![0.8; 100]).unwrap();
        let mut w = v.clone();
        let xa = drive(&mut a, &mut v, &u);
        let xb = drive(&mut b, &mut w, &u);
        let dist = |k: usize| -> f64 {
            xa[k]
                .iter()
                .zip(&xb[k])
                .map(|(p, q)| (p - q).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        assert!(dist(299) < 1e-6 * dist(0), "{} vs {}", dist(299), dist(0));
    }

    #[test]
    fn snapshot_round_trip() {
        let u = inputs(100, 9);
        let mut v = values(|v| v.f64s_mut(LEAK)[0] = 0.5);
        let mut a = Esn::build(&v, 0.0).unwrap();
        drive(&mut a, &mut v, &u[..50]);
        let mut snap = Vec::new();
        assert!(a.save_state(&mut snap));
        let mut b = Esn::build(&v, 0.0).unwrap();
        b.load_state(&snap).unwrap();
        let mut w = v.clone();
        assert_eq!(
            drive(&mut a, &mut v, &u[50..]),
            drive(&mut b, &mut w, &u[50..])
        );
        assert!(b.load_state(&snap[1..]).is_err());
    }

    #[test]
    fn bad_parameters_name_the_parameter() {
        let err = |set: fn(&mut Values)| Esn::build(&values(set), 0.0).err().unwrap();
        assert!(err(|v| v.i64s_mut(N)[0] = 401).contains("'n'"));
        assert!(err(|v| v.i64s_mut(N)[0] = 0).contains("'n'"));
        assert!(err(|v| v.f64s_mut(LEAK)[0] = 0.0).contains("'leak'"));
        assert!(err(|v| v.f64s_mut(LEAK)[0] = 1.5).contains("'leak'"));
        assert!(err(|v| v.f64s_mut(DENSITY)[0] = 0.0).contains("'density'"));
        assert!(err(|v| v.f64s_mut(SPECTRAL_RADIUS)[0] = -1.0).contains("'spectral_radius'"));
        assert!(err(|v| v.f64s_mut(INPUT_SCALING)[0] = f64::NAN).contains("'input_scaling'"));
        assert!(err(|v| v.f64s_mut(BIAS_SCALING)[0] = f64::INFINITY).contains("'bias_scaling'"));
        // A 1-node network with density ~0 has W = 0: nothing to rescale.
        assert!(err(|v| {
            v.i64s_mut(N)[0] = 1;
            v.f64s_mut(DENSITY)[0] = 1e-9;
        })
        .contains("'density'"));
    }
}
