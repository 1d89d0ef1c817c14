//! The exact response of the stiff linear part to an input jump.
//!
//! Off the walls the springs and dampers are K = k·I and D = d·I, so with
//! the mass matrix frozen at the jump, M₀ = Φ diag(m) Φᵀ, the linear part
//! M₀ ẍ + d ẋ + k x = ΔF decouples into one damped oscillator per
//! eigenvector of M₀ with a closed-form step response. The integrator steps
//! the difference between the arm and this response (see `integrator.rs`,
//! "The lift"), so the boundary layer and the spring-and-damper transient
//! after a jump are carried by the formula, not by the steps.

use crate::linalg::{sym_eigen, Mat, Vect, ZERO_MAT};
use crate::params::MAX_DOF;

/// A mode is lifted when its fast root is at least this many times its
/// slow one: the overdamped directions, whose fast decay a step of the
/// readout's length cannot follow. Near-critical and oscillating modes
/// (the bending) are smooth on that scale and left to the method.
const SEPARATION: f64 = 4.0;

/// Beyond this exponent a decaying term is taken as gone (e⁻⁴⁰ ≈ 4·10⁻¹⁸).
const GONE: f64 = -40.0;

/// Step response of one overdamped mode m η̈ + d η̇ + k η = p from rest,
/// roots r_f < r_s < 0:
/// η = p/k · (1 + (r_s e^{r_f s} − r_f e^{r_s s}) / (r_f − r_s)).
#[derive(Clone, Copy, Debug, Default)]
struct Mode {
    inv_m: f64,
    p: f64,
    p_over_k: f64,
    p_over_m: f64,
    r_fast: f64,
    r_slow: f64,
    inv_diff: f64,
}

impl Mode {
    /// The mode, or None if it is not overdamped with separated roots.
    fn new(m: f64, d: f64, k: f64, p: f64) -> Option<Self> {
        let alpha = d / (2.0 * m);
        let disc = alpha * alpha - k / m;
        if disc <= 0.0 {
            return None;
        }
        let sum = alpha + disc.sqrt();
        // The slow root from the product of the roots (k/m): no cancellation.
        let (r_fast, r_slow) = (-sum, -(k / m) / sum);
        if r_fast > SEPARATION * r_slow {
            return None;
        }
        Some(Mode {
            inv_m: 1.0 / m,
            p,
            p_over_k: p / k,
            p_over_m: p / m,
            r_fast,
            r_slow,
            inv_diff: 1.0 / (r_fast - r_slow),
        })
    }

    /// η(s) and η̇(s).
    #[inline]
    fn at(&self, s: f64) -> (f64, f64) {
        let fast = self.r_fast * s;
        let ef = if fast > GONE { fast.exp() } else { 0.0 };
        let es = (self.r_slow * s).exp();
        let resp = 1.0 + (self.r_slow * ef - self.r_fast * es) * self.inv_diff;
        (self.p_over_k * resp, self.p_over_m * (ef - es) * self.inv_diff)
    }
}

/// The linear response x(s) to the last input jump, s the time since it.
#[derive(Clone, Debug)]
pub struct Lift {
    n: usize,
    used: usize,
    phi: Mat,
    modes: [Mode; MAX_DOF],
    damping: f64,
    stiffness: f64,
}

impl Default for Lift {
    fn default() -> Self {
        Self {
            n: 0,
            used: 0,
            phi: ZERO_MAT,
            modes: [Mode::default(); MAX_DOF],
            damping: 0.0,
            stiffness: 0.0,
        }
    }
}

impl Lift {
    /// The response to the force change `df` with the mass matrix `mass`
    /// (both triangles), damping d·I and stiffness k·I.
    pub fn new(mass: &Mat, n: usize, damping: f64, stiffness: f64, df: &Vect) -> Self {
        let mut lift = Lift {
            n,
            damping,
            stiffness,
            ..Lift::default()
        };
        let mut m = [0.0; MAX_DOF];
        sym_eigen(mass, n, &mut m, &mut lift.phi);
        // The lifted modes, packed to the front.
        let mut used = 0;
        let phi = lift.phi;
        for i in 0..n {
            let p: f64 = (0..n).map(|k| phi[k][i] * df[k]).sum();
            let Some(mode) = Mode::new(m[i], damping, stiffness, p) else {
                continue;
            };
            lift.modes[used] = mode;
            for k in 0..n {
                lift.phi[k][used] = phi[k][i];
            }
            used += 1;
        }
        lift.used = used;
        lift
    }

    /// The spring stiffness k the response assumes.
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// x, ẋ and ẍ at time s after the jump.
    #[inline]
    pub fn at(&self, s: f64, x: &mut Vect, xd: &mut Vect, xdd: &mut Vect) {
        let (n, used) = (self.n, self.used);
        let (mut eta, mut etad, mut etadd) = ([0.0; MAX_DOF], [0.0; MAX_DOF], [0.0; MAX_DOF]);
        for i in 0..used {
            let md = &self.modes[i];
            let (e, ed) = md.at(s);
            eta[i] = e;
            etad[i] = ed;
            etadd[i] = (md.p - self.damping * ed - self.stiffness * e) * md.inv_m;
        }
        for k in 0..n {
            let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
            for i in 0..used {
                a += self.phi[k][i] * eta[i];
                b += self.phi[k][i] * etad[i];
                c += self.phi[k][i] * etadd[i];
            }
            x[k] = a;
            xd[k] = b;
            xdd[k] = c;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed form against the mode's own equation by finite differences.
    #[test]
    fn each_mode_solves_its_equation_from_rest() {
        let (d, k) = (100.0, 1550.0);
        // 4.4 g (the fastest), 0.089 and 0.15 kg (the slowest lifted).
        for m in [4.4e-3, 8.9e-2, 0.154] {
            let mode = Mode::new(m, d, k, 2.0).expect("overdamped");
            assert_eq!(mode.at(0.0), (0.0, 0.0));
            for s in [1e-5, 1e-3, 0.01, 0.05, 0.3] {
                let e = 1e-4 * s;
                let (x0, v0) = mode.at(s);
                let (xp, vp) = mode.at(s + e);
                let (xm, vm) = mode.at(s - e);
                let v_fd = (xp - xm) / (2.0 * e);
                let a_fd = (vp - vm) / (2.0 * e);
                let scale = mode.p_over_m * s.min(m / d) + 1e-12;
                // The step response's cancellation near s = 0 costs ~ε·p/k in x.
                let noise = 1e-15 * mode.p_over_k / e;
                assert!((v_fd - v0).abs() < 1e-5 * scale + noise, "m {m} s {s}: v {v0} fd {v_fd}");
                let resid = m * a_fd + d * v0 + k * x0 - 2.0;
                assert!(resid.abs() < 1e-5 * 2.0, "m {m} s {s}: residual {resid}");
            }
        }
        // Near-critical and oscillating modes are not lifted.
        for m in [1.497, 1.612, 78.7] {
            assert!(Mode::new(m, d, k, 2.0).is_none(), "m {m}");
        }
    }
}
