//! The slow modes' response through a hold, in closed form.
//!
//! Once the transient after an input jump has decayed, what a long hold
//! still carries is the arm's lightly damped pendulum pair (1.17 Hz with
//! the defaults, amplitude decay d/(2m) ≈ 0.64 s⁻¹: 8 % of it is left after
//! 4 s), swinging about the static pose q* under the held pressures. Its
//! linearization there, M* ẍ + D ẋ + K* x = 0 with K* = −∂g/∂q at (q*, 0),
//! is split into the undamped modes of (M*, K*); each mode keeps the
//! diagonal of the damping in that basis, so it is one damped oscillator
//! with a closed form. Only the modes that outlive a fraction of a second
//! are kept ([`SLOW_DECAY`]). The integrator steps the difference between
//! the arm and this response (see `integrator`), so the
//! steps follow only what the linear model misses.
//!
//! The response is an approximation of the arm and need not be exact: the
//! state kept between steps is always the arm's own, and the difference the
//! steps integrate is exact for any smooth x(t). A better model only makes
//! the difference smaller and the steps longer.

use crate::lift::{LiftPath, PATH_POINTS};
use crate::linalg::{cholesky, sym_eigen, Mat, Vect, ZERO_MAT};
use crate::params::MAX_DOF;
use crate::system::SecondOrderSystem;
use nalgebra::Complex;

/// A mode is followed when its amplitude decays slower than this (1/s):
/// the pendulum pair (0.64 s⁻¹ with the defaults, 1.6 with d = 250). The
/// next modes decay at ≥ 15 s⁻¹, gone within the first readout samples of
/// a long hold; following them too measured no better.
pub const SLOW_DECAY: f64 = 5.0;

/// Newton on g(q, 0) = 0 stops when its last correction is below this (m).
const POSE_TOLERANCE: f64 = 1e-12;
/// ... or gives up after this many corrections.
const POSE_ITERATIONS: usize = 40;
/// Forward-difference step for ∂g/∂q (m of PMA length).
const DIFF_STEP: f64 = 1e-7;

/// η(t) = Σ Re(c e^{λt}) of one mode: one complex term when it oscillates,
/// two real ones when it is overdamped.
#[derive(Clone, Copy, Debug, Default)]
struct Mode {
    terms: usize,
    c: [Complex<f64>; 2],
    lambda: [Complex<f64>; 2],
}

impl Mode {
    /// The free response of η̈ + c η̇ + ω² η = 0 from (η₀, η̇₀), or None if
    /// the mode decays fast, is near critical damping (where the two-term
    /// form loses its precision) or is not stable.
    fn new(omega2: f64, damping: f64, eta0: f64, etad0: f64) -> Option<Self> {
        if omega2.is_nan() || omega2 <= 0.0 {
            return None;
        }
        let a = 0.5 * damping;
        let disc = a * a - omega2;
        if disc.abs() < 1e-6 * omega2 {
            return None;
        }
        if disc < 0.0 {
            if a >= SLOW_DECAY {
                return None;
            }
            let b = (-disc).sqrt();
            let c = Complex::new(eta0, -(etad0 + a * eta0) / b);
            Some(Mode {
                terms: 1,
                c: [c, Complex::default()],
                lambda: [Complex::new(-a, b), Complex::default()],
            })
        } else {
            let r = disc.sqrt();
            // The slow root from the product of the roots: no cancellation.
            let (fast, slow) = (-(a + r), -omega2 / (a + r));
            if -slow >= SLOW_DECAY {
                return None;
            }
            let b_coef = (etad0 - slow * eta0) / (fast - slow);
            let a_coef = eta0 - b_coef;
            Some(Mode {
                terms: 2,
                c: [Complex::new(a_coef, 0.0), Complex::new(b_coef, 0.0)],
                lambda: [Complex::new(slow, 0.0), Complex::new(fast, 0.0)],
            })
        }
    }
}

/// e^{λ θ_j h} of every term for the last step length asked (hold steps
/// repeat their length far more often than not).
#[derive(Clone, Debug)]
struct Factors {
    key: (u64, usize),
    values: [[[Complex<f64>; PATH_POINTS]; 2]; MAX_DOF],
}

impl Default for Factors {
    fn default() -> Self {
        Self {
            key: (u64::MAX, 0),
            values: [[[Complex::default(); PATH_POINTS]; 2]; MAX_DOF],
        }
    }
}

/// The slow modes' free response about the static pose, from the state at
/// `s0` (time since the last input change).
#[derive(Clone, Debug)]
pub struct HoldLift {
    n: usize,
    used: usize,
    /// Where it was built: all a snapshot needs to rebuild it.
    s0: f64,
    q0: Vect,
    v0: Vect,
    /// Mode shapes (columns, M*-orthonormal), packed to the front.
    phi: Mat,
    modes: [Mode; MAX_DOF],
    factors: Factors,
}

/// ∂g/∂q at (q, 0) by forward differences (n + 1 evaluations); also returns
/// g(q, 0) and M(q).
fn pose_jacobian<S: SecondOrderSystem>(
    sys: &mut S,
    n: usize,
    q: &Vect,
    evals: &mut u64,
) -> (Mat, Vect, Mat) {
    let zero = [0.0; MAX_DOF];
    let (mut mass, mut scratch) = (ZERO_MAT, ZERO_MAT);
    let mut g = [0.0; MAX_DOF];
    sys.eval(q, &zero, &mut mass, &mut g);
    let mut jac = ZERO_MAT;
    for j in 0..n {
        let mut qp = *q;
        qp[j] += DIFF_STEP;
        let mut gp = [0.0; MAX_DOF];
        sys.eval(&qp, &zero, &mut scratch, &mut gp);
        for i in 0..n {
            jac[i][j] = (gp[i] - g[i]) / DIFF_STEP;
        }
    }
    *evals += n as u64 + 1;
    (jac, g, mass)
}

/// −(J + Jᵀ)/2: the stiffness of a potential, symmetric up to the
/// differences' error.
fn stiffness_of(jac: &Mat, n: usize) -> Mat {
    let mut k = ZERO_MAT;
    for i in 0..n {
        for j in 0..n {
            k[i][j] = -0.5 * (jac[i][j] + jac[j][i]);
        }
    }
    k
}

/// Solves L y = b in place (`l` from [`cholesky`]: 1/L_ii on the diagonal).
fn lower_solve(l: &Mat, n: usize, b: &mut Vect) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * b[k];
        }
        b[i] = s * l[i][i];
    }
}

/// Solves Lᵀ y = b in place.
fn upper_solve(l: &Mat, n: usize, b: &mut Vect) {
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k][i] * b[k];
        }
        b[i] = s * l[i][i];
    }
}

impl HoldLift {
    /// The response from the state (q0, v0) at `s0` under the forcing the
    /// system holds: 2(n + 1) evaluations and a few for Newton, counted in
    /// `evals`. None if the static pose is not found or not stable, or no
    /// mode is slow.
    pub fn new<S: SecondOrderSystem>(
        sys: &mut S,
        n: usize,
        s0: f64,
        q0: &Vect,
        v0: &Vect,
        evals: &mut u64,
    ) -> Option<Self> {
        // The static pose: chord Newton with ∂g/∂q at the start.
        let (jac, mut g, _) = pose_jacobian(sys, n, q0, evals);
        let mut chord = ZERO_MAT;
        cholesky(&stiffness_of(&jac, n), n, &mut chord).ok()?;
        let zero = [0.0; MAX_DOF];
        let mut scratch = ZERO_MAT;
        let mut pose = *q0;
        let mut converged = false;
        for _ in 0..POSE_ITERATIONS {
            // K dx = g: the correction towards g = 0 (K = −∂g/∂q).
            let mut dx = g;
            lower_solve(&chord, n, &mut dx);
            upper_solve(&chord, n, &mut dx);
            let mut size: f64 = 0.0;
            for i in 0..n {
                pose[i] += dx[i];
                size = size.max(dx[i].abs());
            }
            if !size.is_finite() {
                return None;
            }
            sys.eval(&pose, &zero, &mut scratch, &mut g);
            *evals += 1;
            if size < POSE_TOLERANCE {
                converged = true;
                break;
            }
        }
        if !converged {
            return None;
        }
        // Modes of (M*, K*): K* = L C Lᵀ with M* = L Lᵀ, C = Ψ diag(ω²) Ψᵀ,
        // φ = L⁻ᵀ ψ (M*-orthonormal).
        let (jac, _, mass) = pose_jacobian(sys, n, &pose, evals);
        let k = stiffness_of(&jac, n);
        let mut l = ZERO_MAT;
        cholesky(&mass, n, &mut l).ok()?;
        // yt = (L⁻¹K)ᵀ, row j holding column j of L⁻¹K; then C = L⁻¹ yt
        // (= L⁻¹ K L⁻ᵀ, K being symmetric), column by column.
        let mut yt = ZERO_MAT;
        for j in 0..n {
            let mut col = [0.0; MAX_DOF];
            for i in 0..n {
                col[i] = k[i][j];
            }
            lower_solve(&l, n, &mut col);
            yt[j] = col;
        }
        let mut c = ZERO_MAT;
        for j in 0..n {
            let mut col = [0.0; MAX_DOF];
            for i in 0..n {
                col[i] = yt[i][j];
            }
            lower_solve(&l, n, &mut col);
            for i in 0..n {
                c[i][j] = col[i];
            }
        }
        for i in 0..n {
            for j in 0..i {
                let s = 0.5 * (c[i][j] + c[j][i]);
                c[i][j] = s;
                c[j][i] = s;
            }
        }
        let (mut omega2, mut psi) = ([0.0; MAX_DOF], ZERO_MAT);
        sym_eigen(&c, n, &mut omega2, &mut psi);
        let mut d = [0.0; MAX_DOF];
        sys.damping(&mut d);
        // M* (q0 − q*) and M* v0, projected on each mode below.
        let (mut mdq, mut mv) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        for i in 0..n {
            for j in 0..n {
                mdq[i] += mass[i][j] * (q0[j] - pose[j]);
                mv[i] += mass[i][j] * v0[j];
            }
        }
        let mut lift = HoldLift {
            n,
            used: 0,
            s0,
            q0: *q0,
            v0: *v0,
            phi: ZERO_MAT,
            modes: [Mode::default(); MAX_DOF],
            factors: Factors::default(),
        };
        for m in 0..n {
            let mut phi = [0.0; MAX_DOF];
            for i in 0..n {
                phi[i] = psi[i][m];
            }
            upper_solve(&l, n, &mut phi);
            let damping: f64 = (0..n).map(|i| d[i] * phi[i] * phi[i]).sum();
            let eta0: f64 = (0..n).map(|i| phi[i] * mdq[i]).sum();
            let etad0: f64 = (0..n).map(|i| phi[i] * mv[i]).sum();
            let Some(mode) = Mode::new(omega2[m], damping, eta0, etad0) else {
                continue;
            };
            let u = lift.used;
            lift.modes[u] = mode;
            for i in 0..n {
                lift.phi[i][u] = phi[i];
            }
            lift.used += 1;
        }
        (lift.used > 0).then_some(lift)
    }

    /// When it was built (time since the last input change) and the state
    /// there.
    pub fn origin(&self) -> (f64, &Vect, &Vect) {
        (self.s0, &self.q0, &self.v0)
    }

    /// Number of modes followed.
    pub fn modes(&self) -> usize {
        self.used
    }

    /// The response at the times s + θ_j h, j < `theta.len()`, into `out`
    /// (s the time since the last input change).
    pub fn path(&mut self, s: f64, h: f64, theta: &[f64], out: &mut LiftPath) {
        let (n, used, points) = (self.n, self.used, theta.len());
        let key = (h.to_bits(), points);
        if self.factors.key != key {
            for i in 0..used {
                let md = &self.modes[i];
                for t in 0..md.terms {
                    for j in 0..points {
                        self.factors.values[i][t][j] = (md.lambda[t] * (theta[j] * h)).exp();
                    }
                }
            }
            self.factors.key = key;
        }
        let since = s - self.s0;
        let mut eta = [[0.0; MAX_DOF]; PATH_POINTS];
        let mut etad = [[0.0; MAX_DOF]; PATH_POINTS];
        let mut etadd = [[0.0; MAX_DOF]; PATH_POINTS];
        for i in 0..used {
            let md = &self.modes[i];
            for t in 0..md.terms {
                let (lambda, start) = (md.lambda[t], md.c[t] * (md.lambda[t] * since).exp());
                for j in 0..points {
                    let z = start * self.factors.values[i][t][j];
                    let zd = lambda * z;
                    eta[j][i] += z.re;
                    etad[j][i] += zd.re;
                    etadd[j][i] += (lambda * zd).re;
                }
            }
        }
        out.set_from_modes(&self.phi, n, used, points, [&eta, &etad, &etadd]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// M = m·I, D = d·I, K symmetric: the undamped modes decouple the damping
    /// too, so the modal response is the exact free motion about q* = K⁻¹F.
    struct Linear {
        m: f64,
        d: f64,
        k: [[f64; 2]; 2],
        f: [f64; 2],
    }

    impl SecondOrderSystem for Linear {
        fn dim(&self) -> usize {
            2
        }
        fn eval(&mut self, q: &Vect, v: &Vect, mass: &mut Mat, g: &mut Vect) {
            for i in 0..2 {
                for j in 0..2 {
                    mass[i][j] = if i == j { self.m } else { 0.0 };
                }
                g[i] = self.f[i] - self.d * v[i] - self.k[i][0] * q[0] - self.k[i][1] * q[1];
            }
        }
        fn damping(&self, out: &mut Vect) {
            out[..2].fill(self.d);
        }
        fn stiffness(&self, _q: &Vect, out: &mut Vect) {
            out[0] = self.k[0][0];
            out[1] = self.k[1][1];
        }
    }

    fn start() -> (Vect, Vect) {
        let (mut q, mut v) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        q[..2].copy_from_slice(&[0.3, -0.2]);
        v[..2].copy_from_slice(&[0.5, 1.0]);
        (q, v)
    }

    /// The free motion by RK4 with tiny steps, from (q, v) over `t`.
    fn reference(sys: &mut Linear, q: &Vect, v: &Vect, t: f64) -> [f64; 4] {
        let f = |sys: &mut Linear, y: [f64; 4]| {
            let (mut m, mut g) = (ZERO_MAT, [0.0; MAX_DOF]);
            let (mut q, mut v) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
            q[..2].copy_from_slice(&y[..2]);
            v[..2].copy_from_slice(&y[2..]);
            sys.eval(&q, &v, &mut m, &mut g);
            [y[2], y[3], g[0] / m[0][0], g[1] / m[1][1]]
        };
        let mut y = [q[0], q[1], v[0], v[1]];
        let steps = 20_000;
        let h = t / steps as f64;
        let add = |y: [f64; 4], k: [f64; 4], s: f64| std::array::from_fn(|i| y[i] + s * k[i]);
        for _ in 0..steps {
            let k1 = f(sys, y);
            let k2 = f(sys, add(y, k1, h / 2.0));
            let k3 = f(sys, add(y, k2, h / 2.0));
            let k4 = f(sys, add(y, k3, h));
            y = std::array::from_fn(|i| {
                y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        y
    }

    fn check_free_motion(mut sys: Linear, kinds: usize) {
        let (q0, v0) = start();
        let mut evals = 0;
        let mut lift = HoldLift::new(&mut sys, 2, 0.3, &q0, &v0, &mut evals).expect("slow modes");
        assert_eq!(lift.modes(), 2);
        assert!(lift.modes[..2].iter().all(|m| m.terms == kinds));
        assert!(evals >= 6, "two difference Jacobians and Newton: {evals}");
        // q* = K⁻¹ F.
        let det = sys.k[0][0] * sys.k[1][1] - sys.k[0][1] * sys.k[1][0];
        let pose = [
            (sys.k[1][1] * sys.f[0] - sys.k[0][1] * sys.f[1]) / det,
            (sys.k[0][0] * sys.f[1] - sys.k[1][0] * sys.f[0]) / det,
        ];
        let mut path = LiftPath::default();
        let theta = [0.0, 0.5, 1.0];
        lift.path(0.3, 1.7, &theta, &mut path);
        for i in 0..2 {
            // At its start the response is the state's offset from q*.
            assert!(
                (path.x[0][i] - (q0[i] - pose[i])).abs() < 1e-7,
                "{:?}",
                path.x[0]
            );
            assert!((path.xd[0][i] - v0[i]).abs() < 1e-7, "{:?}", path.xd[0]);
            // And it is a free motion: m ẍ + d ẋ + K x = 0 at every point.
            for j in 0..3 {
                let force = sys.m * path.xdd[j][i]
                    + sys.d * path.xd[j][i]
                    + sys.k[i][0] * path.x[j][0]
                    + sys.k[i][1] * path.x[j][1];
                assert!(force.abs() < 1e-5, "point {j}: residual {force:e}");
            }
        }
        let exact = reference(&mut sys, &q0, &v0, 1.7);
        for i in 0..2 {
            assert!(
                (path.x[2][i] + pose[i] - exact[i]).abs() < 1e-7,
                "{:?} {exact:?}",
                path.x[2]
            );
            assert!(
                (path.xd[2][i] - exact[2 + i]).abs() < 1e-7,
                "{:?} {exact:?}",
                path.xd[2]
            );
        }
    }

    #[test]
    fn a_swing_is_followed_exactly() {
        check_free_motion(
            Linear {
                m: 1.0,
                d: 1.0,
                k: [[30.0, 10.0], [10.0, 30.0]],
                f: [2.0, -1.0],
            },
            1,
        );
    }

    #[test]
    fn a_slow_overdamped_mode_is_followed_exactly() {
        check_free_motion(
            Linear {
                m: 1.0,
                d: 6.0,
                k: [[1.5, 0.5], [0.5, 1.5]],
                f: [2.0, -1.0],
            },
            2,
        );
    }

    #[test]
    fn fast_modes_are_left_to_the_steps() {
        let mut sys = Linear {
            m: 1.0,
            d: 2.0 * SLOW_DECAY + 1.0,
            k: [[300.0, 10.0], [10.0, 300.0]],
            f: [2.0, -1.0],
        };
        let (q0, v0) = start();
        let mut evals = 0;
        assert!(HoldLift::new(&mut sys, 2, 0.0, &q0, &v0, &mut evals).is_none());
    }
}
