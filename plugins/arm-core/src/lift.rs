//! The exact response of the stiff linear part to an input jump.
//!
//! Off the walls the springs and dampers are K = k·I and D = d·I, so with
//! the mass matrix frozen at the jump, M₀ = Φ diag(m) Φᵀ, the linear part
//! M₀ ẍ + d ẋ + k x = ΔF decouples into one damped oscillator per
//! eigenvector of M₀ with a closed-form step response. Only the overdamped
//! modes are kept (see `SEPARATION`). The integrator steps the difference
//! between the arm and this response (see `integrator`), so
//! the boundary layer and the overdamped transient after a jump are carried
//! by the formula, not by the steps.

use crate::linalg::{sym_eigen, Mat, Vect, ZERO_MAT};
use crate::params::MAX_DOF;
use crate::tableau::MAX_STAGES;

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

    /// η and η̇ from the two exponentials e^{r_f s}, e^{r_s s}.
    #[inline(always)]
    fn response(&self, ef: f64, es: f64) -> (f64, f64) {
        let resp = 1.0 + (self.r_slow * ef - self.r_fast * es) * self.inv_diff;
        (
            self.p_over_k * resp,
            self.p_over_m * (ef - es) * self.inv_diff,
        )
    }

    /// e^{r_f s}, with a fast term that is gone taken as 0.
    #[inline(always)]
    fn fast_exp(&self, s: f64) -> f64 {
        let fast = self.r_fast * s;
        if fast > GONE {
            fast.exp()
        } else {
            0.0
        }
    }

    /// η(s) and η̇(s) (the path's arithmetic at one time).
    #[cfg(test)]
    fn at(&self, s: f64) -> (f64, f64) {
        self.response(self.fast_exp(s), (self.r_slow * s).exp())
    }
}

/// Points of a step where the lift is needed: its stages and its end.
pub const PATH_POINTS: usize = MAX_STAGES + 1;

/// The lift along one step: x, ẋ and ẍ at the step's stage times and end.
#[derive(Clone, Debug)]
pub struct LiftPath {
    /// x at point i (stage i, the last used one the step's end).
    pub x: [Vect; PATH_POINTS],
    /// ẋ at point i.
    pub xd: [Vect; PATH_POINTS],
    /// ẍ at point i.
    pub xdd: [Vect; PATH_POINTS],
}

impl LiftPath {
    /// x = Φ η, ẋ = Φ η̇, ẍ = Φ η̈ at the first `points` points, from the
    /// modal coordinates of the first `used` columns of Φ (`modal`: η, η̇, η̈).
    #[inline(always)]
    pub(crate) fn set_from_modes(
        &mut self,
        phi: &Mat,
        n: usize,
        used: usize,
        points: usize,
        modal: [&[Vect; PATH_POINTS]; 3],
    ) {
        let [eta, etad, etadd] = modal;
        for j in 0..points {
            for k in 0..n {
                let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
                for i in 0..used {
                    a += phi[k][i] * eta[j][i];
                    b += phi[k][i] * etad[j][i];
                    c += phi[k][i] * etadd[j][i];
                }
                self.x[j][k] = a;
                self.xd[j][k] = b;
                self.xdd[j][k] = c;
            }
        }
    }
}

impl Default for LiftPath {
    fn default() -> Self {
        Self {
            x: [[0.0; MAX_DOF]; PATH_POINTS],
            xd: [[0.0; MAX_DOF]; PATH_POINTS],
            xdd: [[0.0; MAX_DOF]; PATH_POINTS],
        }
    }
}

/// e^{r θ_j h} of every mode and point for the last step length asked:
/// steps repeat their length (the readout interval) far more often than
/// not, so most steps need two exponentials per mode instead of ~14.
#[derive(Clone, Debug)]
struct Factors {
    /// The step length's bits and the number of points (which names the
    /// tableau: 7 for W6S4OS, 5 for ROS34PW2).
    key: (u64, usize),
    fast: [[f64; PATH_POINTS]; MAX_DOF],
    slow: [[f64; PATH_POINTS]; MAX_DOF],
}

impl Default for Factors {
    fn default() -> Self {
        Self {
            key: (u64::MAX, 0),
            fast: [[0.0; PATH_POINTS]; MAX_DOF],
            slow: [[0.0; PATH_POINTS]; MAX_DOF],
        }
    }
}

/// The linear response x(s) to the last input jump, s the time since it.
#[derive(Clone, Debug)]
pub struct Lift {
    n: usize,
    used: usize,
    /// Where the jump happened and the force change: all a snapshot needs
    /// to rebuild the response.
    q0: Vect,
    df: Vect,
    phi: Mat,
    modes: [Mode; MAX_DOF],
    damping: f64,
    stiffness: f64,
    factors: Factors,
}

impl Default for Lift {
    fn default() -> Self {
        Self {
            n: 0,
            used: 0,
            q0: [0.0; MAX_DOF],
            df: [0.0; MAX_DOF],
            phi: ZERO_MAT,
            modes: [Mode::default(); MAX_DOF],
            damping: 0.0,
            stiffness: 0.0,
            factors: Factors::default(),
        }
    }
}

impl Lift {
    /// The response to the force change `df` at the coordinates `q0`, with
    /// the mass matrix `mass` = M(q0) (both triangles), damping d·I and
    /// stiffness k·I.
    pub fn new(mass: &Mat, n: usize, damping: f64, stiffness: f64, q0: &Vect, df: &Vect) -> Self {
        let mut lift = Lift {
            n,
            damping,
            stiffness,
            q0: *q0,
            df: *df,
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

    /// The coordinates at the jump and the force change.
    pub fn origin(&self) -> (&Vect, &Vect) {
        (&self.q0, &self.df)
    }

    /// The spring stiffness k the response assumes.
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// The lift at the times s0 + θ_j h, j < `theta.len()`, into `out`
    /// (θ: a tableau's stage times and 1 for the step's end).
    pub fn path(&mut self, s0: f64, h: f64, theta: &[f64], out: &mut LiftPath) {
        let (n, used, points) = (self.n, self.used, theta.len());
        let key = (h.to_bits(), points);
        if self.factors.key != key {
            for i in 0..used {
                let md = &self.modes[i];
                for j in 0..points {
                    let t = theta[j] * h;
                    self.factors.fast[i][j] = md.fast_exp(t);
                    self.factors.slow[i][j] = (md.r_slow * t).exp();
                }
            }
            self.factors.key = key;
        }
        let mut eta = [[0.0; MAX_DOF]; PATH_POINTS];
        let mut etad = [[0.0; MAX_DOF]; PATH_POINTS];
        let mut etadd = [[0.0; MAX_DOF]; PATH_POINTS];
        for i in 0..used {
            let md = &self.modes[i];
            let (ef0, es0) = (md.fast_exp(s0), (md.r_slow * s0).exp());
            for j in 0..points {
                let (e, ed) =
                    md.response(ef0 * self.factors.fast[i][j], es0 * self.factors.slow[i][j]);
                eta[j][i] = e;
                etad[j][i] = ed;
                etadd[j][i] = (md.p - self.damping * ed - self.stiffness * e) * md.inv_m;
            }
        }
        out.set_from_modes(&self.phi, n, used, points, [&eta, &etad, &etadd]);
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
                assert!(
                    (v_fd - v0).abs() < 1e-5 * scale + noise,
                    "m {m} s {s}: v {v0} fd {v_fd}"
                );
                let resid = m * a_fd + d * v0 + k * x0 - 2.0;
                assert!(resid.abs() < 1e-5 * 2.0, "m {m} s {s}: residual {resid}");
            }
        }
        // Near-critical and oscillating modes are not lifted.
        for m in [1.497, 1.612, 78.7] {
            assert!(Mode::new(m, d, k, 2.0).is_none(), "m {m}");
        }
    }

    /// A mass matrix with the arm's spread of mode masses (4 g … 79 kg) in a
    /// rotated basis, and a force change in every direction.
    fn arm_like() -> (Mat, Vect, usize) {
        let n = 9;
        let m = [4.4e-3, 1.4e-2, 8.9e-2, 8.9e-2, 0.154, 1.5, 1.5, 78.7, 78.7];
        let mut mass = ZERO_MAT;
        // Φ: a product of plane rotations, so the modes mix all coordinates.
        let mut phi = ZERO_MAT;
        for i in 0..n {
            phi[i][i] = 1.0;
        }
        for (a, b, t) in [
            (0, 4, 0.7),
            (1, 8, 1.1),
            (2, 5, -0.4),
            (3, 7, 0.9),
            (6, 0, 0.3),
            (8, 2, -1.3),
        ] {
            let (c, s) = (f64::cos(t), f64::sin(t));
            for k in 0..n {
                let (x, y) = (phi[k][a], phi[k][b]);
                phi[k][a] = c * x - s * y;
                phi[k][b] = s * x + c * y;
            }
        }
        for i in 0..n {
            for j in 0..n {
                mass[i][j] = (0..n).map(|k| phi[i][k] * m[k] * phi[j][k]).sum();
            }
        }
        let df: Vect = std::array::from_fn(|i| if i < n { 5.0 * (i as f64 - 3.5) } else { 0.0 });
        (mass, df, n)
    }

    /// Along a path, ẋ and ẍ are the derivatives of x, and the residual of
    /// M₀ ẍ + d ẋ + k x − ΔF is the same at every time: it is the part of ΔF
    /// on the modes that are not lifted (here the four heavier ones).
    #[test]
    fn the_path_follows_the_linear_part_on_the_lifted_modes() {
        let (mass, df, n) = arm_like();
        let (d, k) = (100.0, 1550.0);
        let mut lift = Lift::new(&mass, n, d, k, &[0.0; MAX_DOF], &df);
        assert_eq!(lift.used, 5, "the five light modes are lifted");
        let h = 0.004;
        let theta = [0.0, 0.5, 0.5 + 1e-6, 1.0];
        let mut residual0 = None;
        for s0 in [0.0, 1e-4, 3e-3, 0.02, 0.2] {
            let mut path = LiftPath::default();
            lift.path(s0, h, &theta, &mut path);
            // The same step again (the factors come from the cache): the same path.
            let mut again = LiftPath::default();
            lift.path(s0, h, &theta, &mut again);
            assert_eq!(path.x, again.x);
            let dt = 1e-6 * h;
            for i in 0..n {
                let xd_fd = (path.x[2][i] - path.x[1][i]) / dt;
                let xdd_fd = (path.xd[2][i] - path.xd[1][i]) / dt;
                let (xd, xdd) = (path.xd[1][i], path.xdd[1][i]);
                assert!(
                    (xd_fd - xd).abs() < 1e-5 * (1.0 + xd.abs()),
                    "s0 {s0}: ẋ {xd} fd {xd_fd}"
                );
                assert!(
                    (xdd_fd - xdd).abs() < 1e-3 * (1.0 + xdd.abs()),
                    "s0 {s0}: ẍ {xdd} fd {xdd_fd}"
                );
            }
            for j in [0, 1, 3] {
                let r: Vect = std::array::from_fn(|i| {
                    if i >= n {
                        return 0.0;
                    }
                    let mx: f64 = (0..n).map(|c| mass[i][c] * path.xdd[j][c]).sum();
                    mx + d * path.xd[j][i] + k * path.x[j][i] - df[i]
                });
                let r0 = *residual0.get_or_insert(r);
                for i in 0..n {
                    assert!(
                        (r[i] - r0[i]).abs() < 1e-9 * (1.0 + df[i].abs()),
                        "s0 {s0}, point {j}, {i}: {} vs {}",
                        r[i],
                        r0[i]
                    );
                }
            }
        }
        // At the jump the response starts from rest, and the residual is
        // ΔF less its lifted part, so not all of it.
        let mut path = LiftPath::default();
        lift.path(0.0, h, &theta, &mut path);
        assert!(path.x[0][..n]
            .iter()
            .chain(&path.xd[0][..n])
            .all(|&v| v == 0.0));
        let r0 = residual0.unwrap();
        let lifted: f64 = (0..n).map(|i| (r0[i] + df[i]).powi(2)).sum::<f64>().sqrt();
        assert!(lifted > 1.0, "the lifted modes carry part of ΔF: {lifted}");
    }
}
