//! Time integration of M(q) q̈ = g(q, q̇), g = F − C q̇ − D q̇ − G − K(q).
//!
//! # Scheme
//! Linearly implicit Rosenbrock–W methods (see the next section for which
//! one steps when); the first is **ROS34PW2** (Rang & Angermann 2005,
//! BIT 45:761): 4 stages, order 3, L-stable, stiffly accurate, with an
//! embedded order-2 solution for error control. As a W-method it keeps order
//! 3 for *any* approximation A of the Jacobian; we use the stiff linear part:
//!
//! ```text
//!   y = (q, v),  y' = f(y) = (v, M(q)⁻¹ g(q, v)),
//!   A = [[0, I], [−M_n⁻¹ K_n, −M_n⁻¹ D]],
//! ```
//! with M_n = M(q_n), D = d·I and K_n = diag(dK/dl at q_n) (PMA stiffness k
//! plus the linearized wall stiffness). Each stage solves (I − hγA) u = hγ r,
//! i.e. one SPD solve with W = M_n + hγ D + (hγ)² K_n (factored once per step),
//! after one Cholesky of M at the stage state for f itself. Gravity, Coriolis
//! and the wall nonlinearity enter explicitly through f. L-stability removes
//! the explicit limit of the overdamped fast modes (|λ| ≈ 2.3·10⁴ s⁻¹ with the
//! defaults, RK4 would need h < 0.12 ms).
//!
//! # Step size
//! Fixed steps are a poor fit for this drive. Each input jump (every τ) first
//! sends the light directions of M through a nonlinear boundary layer
//! (|q̇| ~ ΔF/d ≈ 1 m/s for ~0.1 ms, where the Coriolis terms and the
//! q-dependence of M⁻¹D that A leaves out are large), then excites the near
//! critically damped 5.6 Hz and overdamped 16–21 Hz modes for ~50 ms. Measured
//! on the paper input (A = 6, τ = 0.125 s, worst readout node, relative RMS):
//! one fixed 12.5 ms step per readout interval is 25 % off; grading the first
//! interval after each jump brings that to ~1e-3; at d = 10 a fixed 12.5 ms
//! step diverges. Hence the step is adapted: the embedded solution gives a
//! local error estimate (e_q, e_v), measured in the mass matrix's metric,
//! ½(e_qᵀM e_q / (m·(tol·0.01 m)²) + e_vᵀM e_v / (m·(tol·0.1 m/s)²)) with m
//! the arm's total mass: the mean squared displacement and velocity error of
//! the arm's material (see [`Integrator::error_norm`]); the step follows the
//! standard controller h ← h · clamp(0.9 · err^(−1/k), 0.2, 4), k = 3 for
//! ROS34PW2 and 4 for W6S4OS (the power of h its estimate scales with; 2
//! for the hybrid's W6S4OS steps after a jump, [`HYBRID_WINDOW_EXPONENT`]),
//! capped by `max_step`. Steps end exactly on communication points (the
//! remaining interval is split into equal steps), and after an input change
//! the next step starts at `JUMP_STEP` (`JUMP_STEP_W6S4OS` when W6S4OS takes
//! it), which resolves the boundary layer without rejected steps. With
//! tolerance 10⁻³ (the default until the convergence study) ROS34PW2 alone takes ~260 steps per simulated
//! second at τ = 0.125 s (~70 at τ = 1 s) for a worst-node error of
//! ~5·10⁻⁴, the hybrid below ~140 and ~55 (see `tests/accuracy.rs`,
//! `examples/profile.rs` and docs/arm-profile.md). A per-coordinate RMS norm
//! (1 cm of PMA length, 0.1 m/s) was measured before: it spent most steps on the light directions' velocity
//! transient after each jump, which hardly moves the tips, and held the
//! bending directions too loosely (5·10⁻³ worst-node error at τ = 0.5 s).
//!
//! # Two tableaus: W6S4OS after a jump, ROS34PW2 in the hold
//! [`Method::Hybrid`] (and [`Method::Lifted`], the default, built on it) steps the first [`HYBRID_WINDOW`] (50 ms)
//! after each input change with **W6S4OS** (Rahunanthan & Stanescu 2010: 6
//! stages, order 4 for any A, L-stable; the embedded W-order-3 estimate is
//! our own, see [`RosenbrockW::w6s4os`]) at [`HYBRID_TOL_FACTOR`] (5×) the
//! tolerance, and the rest of the hold with ROS34PW2. Measured on the paper
//! input (docs/arm-profile.md, seeds 1, 2, 3, 7): in the first readout
//! interval after a jump the hybrid takes about half the steps (8.6 instead
//! of 17.8 at τ = 0.125 s), while W6S4OS alone lets the error grow through a
//! long hold at the step cap without its estimate noticing (worst-node
//! 1.3·10⁻³ at τ = 1 s, seed 7, against 6.8·10⁻⁴). With the 30 ms cap the
//! hybrid takes 10–22 % fewer evaluations than ROS34PW2 alone at every τ and
//! seed (cc-arm 1054 → 844 per simulated second at τ = 0.125 s, 187 → 164
//! at τ = 4 s), every worst-node error staying under 10⁻³ where it was.
//! Its W6S4OS steps grow with exponent [`HYBRID_WINDOW_EXPONENT`] (6.7
//! instead of 8.6 steps in the first readout tenth), and ROS34PW2 takes
//! over at [`HYBRID_HANDOVER_FACTOR`] of W6S4OS's last step: together 844 →
//! 719 evaluations per simulated second at τ = 0.125 s.
//! Which tableau a step uses depends on the time since the last input
//! change, so that time is part of the restorable state.
//!
//! # The lift: the linear response to a jump, exactly
//! Even with the nonlinearity frozen (M constant, no Coriolis, constant
//! gravity: a linear system whose Jacobian the stages have exactly), W6S4OS
//! took as many steps after a jump as on the full arm: the steps were
//! spent following the spring-and-damper transient through the method's
//! rational stability function, where the light, overdamped directions of
//! M have hλ between 1 and 10³. The default [`Method::Lifted`] therefore
//! splits the state after each jump as y = x(s) + z, with x the exact
//! response of M₀ ẍ + d ẋ + k x = ΔF (M₀ = M at the jump, x(0) = ẋ(0) = 0,
//! s the time since the jump; see [`crate::lift`]) on the overdamped
//! modes of M₀, and steps z' = f(x + z) − x'. The W-method sees the stage
//! times through θ (the stage times a W-method gives a time component with
//! a zero Jacobian column, so its order holds), and the step adds the
//! lift's change over the step to its result, so the state kept between
//! steps is always the arm's own and dropping the lift is exact. It is
//! dropped when the W6S4OS window ends (kept for the whole hold it cost more
//! time than it saved at τ ≥ 1 s) and when a PMA meets a wall (the response
//! assumes k·I); with a PMA in a wall at the jump there is none. The first
//! step after a jump is then [`JUMP_STEP_LIFTED`] instead of 10⁻⁴ s: what
//! limits it now is the Coriolis force of the light directions' fast
//! velocity change (with the Coriolis term removed, the first step's error
//! estimate fell ~7×), which the lift, being linear, does not carry.
//! Measured on the paper input over four streams (docs/arm-profile.md):
//! 30 % fewer evaluations at τ = 0.125 s, 22 % at 0.25 s, 17 % at 0.5 s,
//! 14 % at 1 s and 5 % at 4 s, with worst-node errors within the spread of
//! the hybrid's. A jump costs one 9×9 symmetric eigen-decomposition.
//! That first step's error estimate does not predict the next step's (the
//! onset it carries does not recur), so when growth by err^(−2) would reach
//! the readout point the next step goes there ([`FIRST_STEP_EXPONENT`]:
//! 4–5 % fewer evaluations at τ = 0.125 s, none changed at τ ≥ 0.25 s).
//!
//! # The hold lift: the slow modes through a long hold
//! A long hold carries one thing after its first few hundred milliseconds:
//! the lightly damped pendulum pair (1.17 Hz, amplitude decay 0.64 s⁻¹),
//! swinging about the static pose, which the steps followed at the 30 ms
//! cap (ωh ≈ 0.21) while their phase error accumulated. From
//! [`HOLD_START`] (1 s) after a jump the default method steps the
//! difference from the closed-form response of those modes about the
//! static pose (see [`crate::hold`]: the pose by Newton, the modes of
//! the linearization there, each with its diagonal damping), with the same
//! machinery as the lift, at [`HOLD_TOL_FACTOR`] of the tolerance and a
//! cap of [`HOLD_STEP_FACTOR`] × `max_step`. It is built once per hold
//! (~27 evaluations, counted) and dropped for the rest of the hold when a
//! PMA meets a wall. On `physrc bench`'s input: 11 %, 18 % and 27 % fewer
//! evaluations at τ = 2, 3 and 4 s at lower worst-node error, and the
//! paper sweep's capacities and NARMA errors as close to a converged run
//! as before within about one standard error (docs/arm-profile.md); holds
//! of τ ≤ 1 s never reach it and are stepped bit for bit as before.
//!
//! Restoring (q, q̇, the next step size, the held input, the time since it
//! changed, the lift's origin: q and the force change at its jump, and the
//! hold lift's: where in the hold it was built and the state there)
//! restores the run exactly; results do not depend on wall-clock or thread
//! count.

use crate::hold::HoldLift;
use crate::lift::{Lift, LiftPath, PATH_POINTS};
use crate::linalg::{ldlt, ldlt_solve, mat_vec, mat_vec2, Mat, Vect, ZERO_MAT};
use crate::params::MAX_DOF;

/// A second-order system M(q) q̈ = g(q, q̇) with a known stiff linear part.
pub trait SecondOrderSystem {
    /// Number of coordinates (≤ MAX_DOF).
    fn dim(&self) -> usize;
    /// Mass matrix (full) and right-hand side g(q, v).
    fn eval(&mut self, q: &Vect, v: &Vect, mass: &mut Mat, rhs: &mut Vect);
    /// Diagonal damping of the stiff linear part (D).
    fn damping(&self, out: &mut Vect);
    /// Diagonal stiffness of the stiff linear part at q (K_n).
    fn stiffness(&self, q: &Vect, out: &mut Vect);
    /// The mass that normalizes the error norm: with M = Σ μ JᵀJ, eᵀ M e / m
    /// is the mean squared displacement (or velocity) of the system's mass
    /// an error e of the coordinates causes, when m is the total mass.
    fn reference_mass(&self) -> f64 {
        1.0
    }
}

/// Why a step failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepFailure {
    /// M at a stage, or the iteration matrix, was not positive definite.
    NotPositiveDefinite,
    /// A stage or the result is not finite.
    NonFinite,
    /// The step size controller went below its floor (stiffness it cannot resolve).
    StepTooSmall,
}

/// Most stages of a tableau here.
pub const MAX_STAGES: usize = 6;

/// Rosenbrock–W tableau in transformed form (Hairer & Wanner IV.7):
/// (1/(hγ) − A) u_i = f(y + Σ a_ij u_j) + Σ (c_ij / h) u_j, y⁺ = y + Σ m_i u_i,
/// local error estimate Σ e_i u_i.
#[derive(Clone, Copy, Debug)]
pub struct RosenbrockW {
    stages: usize,
    gamma: f64,
    a: [[f64; MAX_STAGES]; MAX_STAGES],
    c: [[f64; MAX_STAGES]; MAX_STAGES],
    m: [f64; MAX_STAGES],
    e: [f64; MAX_STAGES],
    /// Stage times as fractions of h (Y_i is the state at t + θ_i h): what
    /// the method gives time as a component with derivative 1 and a zero
    /// Jacobian column, which a W-method allows.
    theta: [f64; MAX_STAGES],
    /// Power of h the error estimate scales with (embedded order + 1): the
    /// step controller's exponent is −1/`est_order`, except in the hybrid's
    /// window after a jump ([`HYBRID_WINDOW_EXPONENT`]).
    est_order: u32,
}

impl RosenbrockW {
    /// From the standard coefficients α (strictly lower), Γ (lower, diagonal γ),
    /// weights b and embedded weights b̂.
    pub fn from_standard(
        stages: usize,
        alpha: &[[f64; MAX_STAGES]; MAX_STAGES],
        gam: &[[f64; MAX_STAGES]; MAX_STAGES],
        b: &[f64; MAX_STAGES],
        b_hat: &[f64; MAX_STAGES],
    ) -> Self {
        let s = stages;
        // Γ⁻¹ by forward substitution (lower triangular).
        let mut gi = [[0.0; MAX_STAGES]; MAX_STAGES];
        for i in 0..s {
            gi[i][i] = 1.0 / gam[i][i];
            for j in 0..i {
                let acc: f64 = (j..i).map(|k| gam[i][k] * gi[k][j]).sum();
                gi[i][j] = -acc / gam[i][i];
            }
        }
        let mut a = [[0.0; MAX_STAGES]; MAX_STAGES];
        let mut c = [[0.0; MAX_STAGES]; MAX_STAGES];
        let mut m = [0.0; MAX_STAGES];
        let mut e = [0.0; MAX_STAGES];
        for i in 0..s {
            for j in 0..i {
                a[i][j] = (0..s).map(|k| alpha[i][k] * gi[k][j]).sum();
                c[i][j] = -gi[i][j];
            }
        }
        for j in 0..s {
            m[j] = (0..s).map(|i| b[i] * gi[i][j]).sum();
            e[j] = m[j] - (0..s).map(|i| b_hat[i] * gi[i][j]).sum::<f64>();
        }
        Self {
            stages,
            gamma: gam[0][0],
            a,
            c,
            m,
            e,
            theta: [0.0; MAX_STAGES],
            est_order: 3,
        }
        .with_stage_times()
    }

    /// Fills in θ from the transformed coefficients: u_i of the time
    /// component is hγ(1 + Σ (c_ij/h) u_j), and θ_i h = Σ a_ij u_j.
    fn with_stage_times(mut self) -> Self {
        let mut u = [0.0; MAX_STAGES];
        for i in 0..self.stages {
            self.theta[i] = (0..i).map(|j| self.a[i][j] * u[j]).sum();
            u[i] = self.gamma * (1.0 + (0..i).map(|j| self.c[i][j] * u[j]).sum::<f64>());
        }
        self
    }

    /// ROS34PW2 (Rang & Angermann 2005): order 3 (also as W-method), L-stable,
    /// stiffly accurate; embedded order 2. Coefficients as published.
    #[allow(clippy::excessive_precision)]
    pub fn ros34pw2() -> Self {
        let g = 4.358_665_215_084_590e-1;
        let mut alpha = [[0.0; MAX_STAGES]; MAX_STAGES];
        alpha[1][0] = 8.717_330_430_169_180e-1;
        alpha[2][..2].copy_from_slice(&[8.445_706_001_536_942e-1, -1.129_906_423_648_418e-1]);
        alpha[3][2] = 1.0;
        let mut gam = [[0.0; MAX_STAGES]; MAX_STAGES];
        gam[0][0] = g;
        gam[1][..2].copy_from_slice(&[-8.717_330_430_169_180e-1, g]);
        gam[2][..3].copy_from_slice(&[-9.033_805_701_304_408e-1, 5.418_067_238_809_533e-2, g]);
        gam[3][..4].copy_from_slice(&[
            2.421_238_070_609_535e-1,
            -1.223_250_583_904_515,
            5.452_602_553_351_021e-1,
            g,
        ]);
        let b = [
            2.421_238_070_609_535e-1,
            -1.223_250_583_904_515,
            1.545_260_255_335_102,
            g,
            0.0,
            0.0,
        ];
        let b_hat = [
            3.781_090_314_581_937e-1,
            -9.604_229_221_242_318e-2,
            0.5,
            2.179_332_607_542_295e-1,
            0.0,
            0.0,
        ];
        Self::from_standard(4, &alpha, &gam, &b, &b_hat)
    }

    /// W6S4OS (Rahunanthan & Stanescu, "High-order W-methods", 2010): 6
    /// stages, order 4 for *any* Jacobian approximation, L-stable (R(∞) = 0
    /// to round-off), γ = 1/4, in transformed form. The coefficients come
    /// without an embedded solution; ours (an error estimate scaling with h⁴) is the one
    /// free direction the W-order-3 conditions leave: those 8 conditions on the
    /// 6 standard weights b̂ have rank 5, so b̂ = b + t·n with n their unit null
    /// vector, and the transformed error weights are e = t·nΓ⁻¹ (t = 1; the
    /// scale of t only rescales the tolerance). The tests check the orders with
    /// a wrong Jacobian: 4 for the solution, h⁴ for the estimate.
    #[allow(clippy::excessive_precision)]
    pub fn w6s4os() -> Self {
        let mut a = [[0.0; MAX_STAGES]; MAX_STAGES];
        a[1][0] = 0.581_238_340_711_500_8;
        a[2][..2].copy_from_slice(&[0.903_962_441_371_467_0, 1.861_519_155_534_501_0]);
        a[3][..3].copy_from_slice(&[
            2.076_579_719_675_000_0,
            0.188_425_538_141_479_6,
            1.870_158_967_491_032_0,
        ]);
        a[4][..4].copy_from_slice(&[
            4.435_550_638_484_312_0,
            5.457_181_798_610_189_0,
            4.616_350_788_068_930_0,
            3.118_111_952_402_361_0,
        ]);
        a[5][..5].copy_from_slice(&[
            10.791_701_698_483_26,
            -10.056_915_225_841_31,
            14.995_644_854_284_19,
            5.274_339_954_390_943_0,
            1.429_730_871_261_190_0,
        ]);
        let mut c = [[0.0; MAX_STAGES]; MAX_STAGES];
        c[1][0] = -2.661_294_105_131_369;
        c[2][0] = -3.128_450_202_373_838;
        c[3][..3].copy_from_slice(&[
            -6.920_335_474_535_658,
            -1.202_675_288_266_817,
            -9.733_561_811_413_620,
        ]);
        c[4][..4].copy_from_slice(&[
            -28.095_306_291_026_95,
            20.371_262_954_793_77,
            -41.043_752_753_028_69,
            -19.663_731_756_208_95,
        ]);
        c[5][..5].copy_from_slice(&[
            9.799_818_678_097_400_0,
            11.935_792_886_603_18,
            3.673_874_929_013_201_0,
            14.807_828_541_095_50,
            0.831_858_399_869_068_0,
        ]);
        let m = [
            6.456_217_074_653_235_0,
            -4.853_141_317_768_053,
            9.765_318_334_069_260_0,
            2.081_084_177_278_723_0,
            0.660_393_686_635_241_7,
            0.6,
        ];
        let e = [
            0.077_094_866_062_258_8,
            0.332_417_643_362_937,
            0.489_861_983_834_413_7,
            0.183_153_135_862_551,
            0.325_058_096_464_795_66,
            0.248_397_480_985_932_48,
        ];
        Self {
            stages: 6,
            gamma: 0.25,
            a,
            c,
            m,
            e,
            theta: [0.0; MAX_STAGES],
            est_order: 4,
        }
        .with_stage_times()
    }

    /// Number of stages (= evaluations of f per step).
    pub fn stages(&self) -> usize {
        self.stages
    }
}

/// Scratch space of one integrator (stack-sized, reused every step).
#[derive(Clone)]
pub struct Workspace {
    uq: [Vect; MAX_STAGES],
    uv: [Vect; MAX_STAGES],
    mass_n: Mat,
    mass_s: Mat,
    /// L D Lᵀ factors of M at the current stage and of W (see `linalg::ldlt`).
    fac_s: Mat,
    fac_w: Mat,
    kdiag: Vect,
    ddiag: Vect,
    /// Local error estimate of the last step, position part.
    pub err_q: Vect,
    /// Local error estimate of the last step, velocity part.
    pub err_v: Vect,
    /// Evaluations of the system since the driver last collected them.
    pub evals: u64,
    /// Cholesky factorizations since the driver last collected them.
    pub factorizations: u64,
}

impl Default for Workspace {
    fn default() -> Self {
        Self {
            uq: [[0.0; MAX_DOF]; MAX_STAGES],
            uv: [[0.0; MAX_DOF]; MAX_STAGES],
            mass_n: ZERO_MAT,
            mass_s: ZERO_MAT,
            fac_s: ZERO_MAT,
            fac_w: ZERO_MAT,
            kdiag: [0.0; MAX_DOF],
            ddiag: [0.0; MAX_DOF],
            err_q: [0.0; MAX_DOF],
            err_v: [0.0; MAX_DOF],
            evals: 0,
            factorizations: 0,
        }
    }
}

impl RosenbrockW {
    /// One step of size h from (q, v): writes the new state into (q1, v1) and
    /// the local error estimate into `ws.err_q`, `ws.err_v`. `N` is the
    /// system's dimension when the caller knows it (0: ask `sys`); with a
    /// constant every loop below has a fixed trip count the compiler unrolls.
    /// With `lift = Some(x)` the step integrates the difference between the
    /// system and the linear response x, given at the stage times and the
    /// step's end (see "The lift" above).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn step<const N: usize, S: SecondOrderSystem>(
        &self,
        sys: &mut S,
        q: &Vect,
        v: &Vect,
        h: f64,
        ws: &mut Workspace,
        q1: &mut Vect,
        v1: &mut Vect,
        lift: Option<&LiftPath>,
    ) -> Result<(), StepFailure> {
        let n = if N == 0 { sys.dim() } else { N };
        debug_assert_eq!(n, sys.dim());
        let sg = h * self.gamma;
        let inv_h = 1.0 / h;
        sys.damping(&mut ws.ddiag);
        sys.stiffness(q, &mut ws.kdiag);

        let mut g = [0.0; MAX_DOF];
        let mut yq = *q;
        let mut yv = *v;
        for i in 0..self.stages {
            if i > 0 {
                for k in 0..n {
                    let (mut dq, mut dv) = (0.0, 0.0);
                    for j in 0..i {
                        dq += self.a[i][j] * ws.uq[j][k];
                        dv += self.a[i][j] * ws.uv[j][k];
                    }
                    yq[k] = q[k] + dq;
                    yv[k] = v[k] + dv;
                }
            }
            // r = f(Y_i) + Σ (c_ij/h) u_j, split into position and velocity parts
            // (the difference's velocity is the stage's minus the lift's).
            let mut rq = yv;
            if let Some(l) = lift {
                for k in 0..n {
                    rq[k] -= l.xd[0][k];
                }
            }
            let mut cv = [0.0; MAX_DOF];
            for j in 0..i {
                let cij = self.c[i][j] * inv_h;
                for k in 0..n {
                    rq[k] += cij * ws.uq[j][k];
                    cv[k] += cij * ws.uv[j][k];
                }
            }
            // f at the stage: velocity part yv; M_n times the acceleration part M_s⁻¹ g_s.
            let mut mz = [0.0; MAX_DOF];
            // M_n Σ (c_ij/h) u_j: zero at the first stage, which has no u_j.
            let mut mcv = [0.0; MAX_DOF];
            if i == 0 {
                sys.eval(&yq, &yv, &mut ws.mass_n, &mut g);
                ws.evals += 1;
                for k in 0..n {
                    ws.mass_s[k][..n].copy_from_slice(&ws.mass_n[k][..n]);
                    ws.mass_s[k][k] += sg * ws.ddiag[k] + sg * sg * ws.kdiag[k];
                }
                ws.factorizations += 1;
                ldlt(&ws.mass_s, n, &mut ws.fac_w).map_err(|_| StepFailure::NotPositiveDefinite)?;
                mz[..n].copy_from_slice(&g[..n]);
                if let Some(l) = lift {
                    let mut mx = [0.0; MAX_DOF];
                    mat_vec(&ws.mass_n, n, &l.xdd[0], &mut mx);
                    for k in 0..n {
                        mz[k] -= mx[k];
                    }
                }
            } else {
                if let Some(l) = lift {
                    // The system's state at the stage: the difference's stage
                    // state plus the lift's change since the step's start.
                    let (mut sq, mut sv) = (yq, yv);
                    for k in 0..n {
                        sq[k] += l.x[i][k] - l.x[0][k];
                        sv[k] += l.xd[i][k] - l.xd[0][k];
                    }
                    sys.eval(&sq, &sv, &mut ws.mass_s, &mut g);
                } else {
                    sys.eval(&yq, &yv, &mut ws.mass_s, &mut g);
                }
                ws.evals += 1;
                ws.factorizations += 1;
                ldlt(&ws.mass_s, n, &mut ws.fac_s).map_err(|_| StepFailure::NotPositiveDefinite)?;
                ldlt_solve(&ws.fac_s, n, &mut g);
                if let Some(l) = lift {
                    for k in 0..n {
                        g[k] -= l.xdd[i][k];
                    }
                }
                // One pass over M_n for both products (each summed as alone).
                mat_vec2(&ws.mass_n, n, (&g, &cv), (&mut mz, &mut mcv));
            }
            // (M_n + sg D + sg² K) u_v = sg M_n r_v − sg² K r_q,  u_q = sg (r_q + u_v).
            let mut rhs = [0.0; MAX_DOF];
            for k in 0..n {
                rhs[k] = sg * (mz[k] + mcv[k]) - sg * sg * ws.kdiag[k] * rq[k];
            }
            ldlt_solve(&ws.fac_w, n, &mut rhs);
            for k in 0..n {
                ws.uv[i][k] = rhs[k];
                ws.uq[i][k] = sg * (rq[k] + rhs[k]);
            }
        }
        let mut finite = true;
        for k in 0..n {
            let (mut dq, mut dv, mut eq, mut ev) = (0.0, 0.0, 0.0, 0.0);
            for i in 0..self.stages {
                dq += self.m[i] * ws.uq[i][k];
                dv += self.m[i] * ws.uv[i][k];
                eq += self.e[i] * ws.uq[i][k];
                ev += self.e[i] * ws.uv[i][k];
            }
            if let Some(l) = lift {
                // Plus the lift's change over the step.
                let end = self.stages;
                dq += l.x[end][k] - l.x[0][k];
                dv += l.xd[end][k] - l.xd[0][k];
            }
            q1[k] = q[k] + dq;
            v1[k] = v[k] + dv;
            ws.err_q[k] = eq;
            ws.err_v[k] = ev;
            finite &= q1[k].is_finite() && v1[k].is_finite();
        }
        if finite {
            Ok(())
        } else {
            Err(StepFailure::NonFinite)
        }
    }
}

/// Position scale of the error norm (m): 1 cm of PMA length.
const Q_SCALE: f64 = 0.01;
/// Velocity scale of the error norm (m/s).
const V_SCALE: f64 = 0.1;
/// First step after an input change (s) when ROS34PW2 takes it: resolves the
/// fast transient (10⁻⁴ cost it rejected steps).
pub const JUMP_STEP: f64 = 3e-5;
/// First step after an input change (s) when W6S4OS takes it: 10⁻⁴ gave no
/// more rejected steps than 3·10⁻⁵ and ~4 % fewer evaluations at τ = 0.125 s
/// (measured with exponent 4; with exponent 2, 3·10⁻⁴ gave 2 % more).
pub const JUMP_STEP_W6S4OS: f64 = 1e-4;
/// First step after an input change (s) for [`Method::Lifted`]: the lift
/// carries the boundary layer, so the step need not resolve it. Measured at
/// τ = 0.125 s over four input streams (docs/arm-profile.md): 2·10⁻³ 3 % more
/// evaluations, 8·10⁻³ and 1.25·10⁻² 2–4 % fewer but the worst τ = 4 s error
/// at 0.98 and 1.13·10⁻³.
pub const JUMP_STEP_LIFTED: f64 = 4e-3;
/// Below this step the controller gives up (s).
const MIN_STEP: f64 = 1e-9;

/// Counters of the adaptive driver.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Evaluations of M, C q̇ and G, one per stage, accepted or not. (The arm
    /// serves a communication step's first stage from the terms it keeps at
    /// its state and evaluates once at the step's end instead, so through
    /// the arm this is also the number of evaluations done.)
    pub evals: u64,
    /// Cholesky factorizations (of M at a stage or of the iteration matrix).
    pub factorizations: u64,
}

/// Which W-method the driver uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Method {
    /// ROS34PW2 throughout: 4 stages, order 3, embedded order 2 (the scheme
    /// before the hybrid; kept for comparisons).
    Ros34pw2,
    /// W6S4OS throughout: 6 stages, order 4, embedded order 3. Alone it is
    /// not a win on the arm (docs/arm-profile.md): more accurate after a
    /// jump, less accurate over a long hold at the step cap.
    W6s4os,
    /// W6S4OS for the first [`HYBRID_WINDOW`] after each input change at
    /// [`HYBRID_TOL_FACTOR`] times the tolerance, ROS34PW2 after it (the
    /// default before the lift; kept for comparisons).
    Hybrid,
    /// The hybrid, with its W6S4OS steps taking the difference from the
    /// exact linear response to the input change (see "The lift" in the
    /// module comment; the default before the hold lift, kept for comparisons).
    JumpLifted,
    /// [`Method::JumpLifted`], and from [`HOLD_START`] into a hold the steps
    /// take the difference from the slow modes' response (the default; see
    /// "The hold lift" in the module comment).
    #[default]
    Lifted,
}

/// Time after an input change that [`Method::Hybrid`] steps with W6S4OS (s).
pub const HYBRID_WINDOW: f64 = 0.05;
/// Tolerance of the W6S4OS steps of [`Method::Hybrid`], relative to the
/// driver's tolerance (its embedded estimate is of higher order and larger
/// scale than ROS34PW2's, so the same number would over-resolve).
pub const HYBRID_TOL_FACTOR: f64 = 5.0;
/// Step controller exponent of the W6S4OS steps of [`Method::Hybrid`] (h ←
/// h·0.9·err^(−1/k)), lower than the h⁴ its estimate scales with: while the
/// steps grow after a jump the transient decays, so from one step to the
/// next the estimate stays at 0.05–0.2 instead of growing like h⁴, and
/// k = 4 grew the step by only ~1.6–1.9× per step. With k = 2, 15 % fewer
/// evaluations at τ = 0.125 s (docs/arm-profile.md); k = 1.5 or 1 buy a
/// little more at more rejected steps.
pub const HYBRID_WINDOW_EXPONENT: f64 = 2.0;
/// Growth exponent k (h·0.9·err^(−1/k), at most 4×) that decides whether
/// the step after the first accepted step following an input change (with
/// the lift) may take the rest of the readout interval at once. That first
/// step's estimate is dominated by the onset of the response the lift
/// leaves out, and the next step's came out 3–100× smaller at 1.5–3× its
/// length (trace at τ = 0.125 s, docs/arm-profile.md), so it does not
/// predict the next one's. At τ = 0.125 s the rest of the first readout
/// tenth then takes one step where it took two: 4–5 % fewer evaluations.
/// Only that case: growing every such step this way cost cog-arm 8–15 %
/// more error at τ ≥ 1 s for < 1 % fewer evaluations.
pub const FIRST_STEP_EXPONENT: f64 = 0.5;
/// Factor on the step size when ROS34PW2 takes over from W6S4OS at the end
/// of the window: W6S4OS's last step (12.5–25 ms at τ ≤ 0.25 s) was rejected
/// by ROS34PW2's estimate in almost every interval (err 1.1–5); starting it
/// at about a third avoids that rejection (1–2 % fewer evaluations at every τ,
/// docs/arm-profile.md).
pub const HYBRID_HANDOVER_FACTOR: f64 = 0.35;
/// Tolerance of the steps that follow the hold lift, relative to the
/// driver's: the difference they integrate is small, so the steps grow,
/// and with the tolerance unchanged the error grew with them (τ = 4 s,
/// seed 3, at a 0.1 s cap: 1.2·10⁻³ at 0.5×, 5.8·10⁻⁴ at 0.2× against
/// 6.7·10⁻⁴ without the lift; docs/arm-profile.md). Under the 50 ms cap
/// of [`HOLD_STEP_FACTOR`] it still matters on some inputs (seed 3, τ = 4 s:
/// 9.3·10⁻⁴ at 1× against 5.6·10⁻⁴ at 0.2×).
pub const HOLD_TOL_FACTOR: f64 = 0.2;
/// Time after a jump from which the hold lift is followed (s). Building it
/// costs 2(n + 1) evaluations and a few Newton corrections (~27 for the
/// arm), which a hold must win back: measured over seeds 1, 3, 7 (100 s),
/// starting at 0.5 s took 5–16 % more evaluations at τ = 1 s for 8–13 %
/// fewer at τ = 2 s, while from 1 s the holds of τ ≤ 1 s are untouched (bit
/// for bit) and τ = 2 s still gains 0–18 % (at a 0.1 s cap; at the 50 ms
/// cap a start at 0.5 s again cost evaluations at τ = 1 s and error).
pub const HOLD_START: f64 = 1.0;
/// Step cap while the hold lift is followed, relative to `max_step` (50 ms
/// at the default 30 ms). What the readout sees at A = 1 limits it, not
/// the worst-node error: against the paper sweep's points at A = 1 and 6,
/// τ = 2 and 4 s run at 100× tighter tolerance, a 100 ms cap moved C_1 at
/// A = 1, τ = 4 s by 14 standard errors (4 without the hold lift), 50 ms
/// by 5 and 40 ms by 4, for 46 %, 27 % and 11 % fewer evaluations at τ = 4 s
/// than without the hold lift (docs/arm-profile.md, "The hold lift").
pub const HOLD_STEP_FACTOR: f64 = 5.0 / 3.0;

/// Where the hold lift stands in the current hold (restorable state).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HoldStage {
    /// Not built yet in this hold.
    Pending,
    /// Built from the state at `s0` (time since the jump), q0, v0.
    Active { s0: f64, q0: Vect, v0: Vect },
    /// Dropped (wall contact) or not found; none until the next jump.
    Done,
}

impl Method {
    /// First step after an input change (s).
    fn jump_step(self) -> f64 {
        match self {
            Method::Ros34pw2 => JUMP_STEP,
            Method::W6s4os | Method::Hybrid => JUMP_STEP_W6S4OS,
            Method::JumpLifted | Method::Lifted => JUMP_STEP_LIFTED,
        }
    }

    /// Whether the steps after an input change follow its linear response.
    fn lifted(self) -> bool {
        matches!(self, Method::JumpLifted | Method::Lifted)
    }
}

/// x^(1/k): the controller's exponents by their own roots (a general power
/// was ~0.6 % of the arm's time at τ = 0.125 s).
#[inline]
fn root(x: f64, k: f64) -> f64 {
    if k == 2.0 {
        x.sqrt()
    } else if k == 3.0 {
        x.cbrt()
    } else {
        x.powf(1.0 / k)
    }
}

/// Adaptive step-size driver around [`RosenbrockW`].
#[derive(Clone)]
pub struct Integrator {
    method: Method,
    ros34pw2: RosenbrockW,
    w6s4os: RosenbrockW,
    /// Time since the last input change (s); part of the restorable state.
    since_jump: f64,
    tolerance: f64,
    max_step: f64,
    h: f64,
    ws: Workspace,
    /// The linear response to the last jump, while it is used.
    lift: Option<Lift>,
    path: LiftPath,
    /// The slow modes' response through the hold, and where it stands.
    hold: Option<HoldLift>,
    hold_stage: HoldStage,
    /// Step counters since construction or [`Self::reset`].
    pub stats: Stats,
}

impl Integrator {
    /// Driver with the default method, error tolerance and step cap.
    pub fn new(tolerance: f64, max_step: f64) -> Self {
        Self::with_method(Method::default(), tolerance, max_step)
    }

    /// Driver with the given method, error tolerance and step cap.
    pub fn with_method(method: Method, tolerance: f64, max_step: f64) -> Self {
        Self {
            method,
            ros34pw2: RosenbrockW::ros34pw2(),
            w6s4os: RosenbrockW::w6s4os(),
            since_jump: 0.0,
            tolerance,
            max_step,
            h: method.jump_step(),
            ws: Workspace::default(),
            lift: None,
            path: LiftPath::default(),
            hold: None,
            hold_stage: HoldStage::Pending,
            stats: Stats::default(),
        }
    }

    /// Step size the next step will try (s).
    pub fn next_step(&self) -> f64 {
        self.h
    }

    /// Sets the step size the next step will try (checkpoint restore).
    pub fn set_next_step(&mut self, h: f64) {
        self.h = h;
    }

    /// Time since the last input change (s), as far as the driver has seen.
    pub fn since_jump(&self) -> f64 {
        self.since_jump
    }

    /// Sets the time since the last input change (checkpoint restore).
    pub fn set_since_jump(&mut self, t: f64) {
        self.since_jump = t;
    }

    /// The linear response the steps follow, if any (part of the restorable state).
    pub fn lift(&self) -> Option<&Lift> {
        self.lift.as_ref()
    }

    /// Sets the linear response the steps follow (checkpoint restore).
    pub fn set_lift(&mut self, lift: Option<Lift>) {
        self.lift = lift;
    }

    /// Where the hold lift stands (part of the restorable state).
    pub fn hold_stage(&self) -> HoldStage {
        self.hold_stage
    }

    /// Sets where the hold lift stands (checkpoint restore); an active one
    /// is rebuilt from its origin at the next step, bit for bit.
    pub fn set_hold_stage(&mut self, stage: HoldStage) {
        self.hold_stage = stage;
        self.hold = None;
    }

    /// Whether the next step uses W6S4OS (else ROS34PW2), its tolerance and
    /// the step controller's exponent k (h ← h·0.9·err^(−1/k)). A flag, not a
    /// reference, so the step can borrow the tableau and the workspace side
    /// by side without copying the tableau every step.
    fn pick(&self) -> (bool, f64, f64) {
        match self.method {
            Method::Ros34pw2 => (false, self.tolerance, self.ros34pw2.est_order as f64),
            Method::W6s4os => (true, self.tolerance, self.w6s4os.est_order as f64),
            Method::Hybrid | Method::JumpLifted | Method::Lifted
                if self.since_jump < HYBRID_WINDOW =>
            {
                (
                    true,
                    self.tolerance * HYBRID_TOL_FACTOR,
                    HYBRID_WINDOW_EXPONENT,
                )
            }
            Method::Hybrid | Method::JumpLifted | Method::Lifted => {
                let factor = if self.hold.is_some() {
                    HOLD_TOL_FACTOR
                } else {
                    1.0
                };
                (
                    false,
                    self.tolerance * factor,
                    self.ros34pw2.est_order as f64,
                )
            }
        }
    }

    /// Forgets the step size history (the next step starts as after an
    /// input change).
    pub fn reset(&mut self) {
        self.h = self.method.jump_step();
        self.since_jump = 0.0;
        self.lift = None;
        self.hold = None;
        self.hold_stage = HoldStage::Pending;
        self.stats = Stats::default();
        self.ws.evals = 0;
        self.ws.factorizations = 0;
    }

    /// The scaled norm of the last step's error estimate (≤ 1: accept):
    /// e_qᵀ M_n e_q and e_vᵀ M_n e_v over the reference mass, i.e. the mean
    /// squared displacement and velocity error of the arm's material, against
    /// `tolerance · Q_SCALE` and `tolerance · V_SCALE`. Weighting by M makes
    /// an error count by how much it moves the body: bending errors (heavy
    /// directions, ~30× lever to the tip) are held tight, while the light
    /// directions' fast, overdamped velocity transients after a jump (which
    /// barely move the tips) no longer force tiny steps.
    fn error_norm(&self, mass: f64, n: usize, tolerance: f64) -> f64 {
        let ws = &self.ws;
        let (eq, ev, m) = (&ws.err_q, &ws.err_v, &ws.mass_n);
        // eᵀ M e from the lower triangle: M_kk e_k² + 2 Σ_{j<k} M_kj e_j e_k.
        let (mut dq, mut dv) = (0.0, 0.0);
        for k in 0..n {
            let (mut sq, mut sv) = (0.0, 0.0);
            for j in 0..k {
                sq += m[k][j] * eq[j];
                sv += m[k][j] * ev[j];
            }
            dq += eq[k] * (m[k][k] * eq[k] + 2.0 * sq);
            dv += ev[k] * (m[k][k] * ev[k] + 2.0 * sv);
        }
        let tq = tolerance * Q_SCALE;
        let tv = tolerance * V_SCALE;
        (0.5 * (dq / (mass * tq * tq) + dv / (mass * tv * tv))).sqrt()
    }

    /// Builds, rebuilds (after a restore) or drops the hold lift before a
    /// step: built once per hold when the window after the jump has ended
    /// and no PMA is in a wall, dropped for the rest of the hold when one
    /// meets a wall (the linearization holds off the walls only).
    fn update_hold<S: SecondOrderSystem>(&mut self, sys: &mut S, n: usize, q: &Vect, v: &Vect) {
        if self.method != Method::Lifted || self.lift.is_some() || self.since_jump < HOLD_START {
            return;
        }
        let mut k = [0.0; MAX_DOF];
        sys.stiffness(q, &mut k);
        let off_walls = k[..n].iter().all(|&x| x == k[0]);
        match self.hold_stage {
            HoldStage::Done => {}
            _ if !off_walls => {
                self.hold = None;
                self.hold_stage = HoldStage::Done;
            }
            HoldStage::Pending => {
                self.hold = HoldLift::new(sys, n, self.since_jump, q, v, &mut self.stats.evals);
                self.hold_stage = match &self.hold {
                    Some(_) => HoldStage::Active {
                        s0: self.since_jump,
                        q0: *q,
                        v0: *v,
                    },
                    None => HoldStage::Done,
                };
            }
            HoldStage::Active { s0, q0, v0 } => {
                if self.hold.is_none() {
                    self.hold = HoldLift::new(sys, n, s0, &q0, &v0, &mut self.stats.evals);
                    if self.hold.is_none() {
                        self.hold_stage = HoldStage::Done;
                    }
                }
            }
        }
    }

    /// Advances (q, v) by `duration`. `jump` is the change of the forcing at
    /// the start of this interval, if it changed (the step restarts small). On error
    /// (q, v) hold the last accepted state and the time reached is returned.
    pub fn advance<S: SecondOrderSystem>(
        &mut self,
        sys: &mut S,
        q: &mut Vect,
        v: &mut Vect,
        duration: f64,
        jump: Option<&Vect>,
    ) -> Result<(), (StepFailure, f64)> {
        let n = sys.dim();
        if let Some(df) = jump {
            self.h = self.h.min(self.method.jump_step());
            self.since_jump = 0.0;
            self.lift = None;
            self.hold = None;
            self.hold_stage = HoldStage::Pending;
            if self.method.lifted() {
                let (mut d, mut k) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
                sys.damping(&mut d);
                sys.stiffness(q, &mut k);
                if d[..n].iter().all(|&x| x == d[0]) && k[..n].iter().all(|&x| x == k[0]) {
                    let (mut mass, mut g) = (ZERO_MAT, [0.0; MAX_DOF]);
                    sys.eval(q, v, &mut mass, &mut g);
                    self.lift = Some(Lift::new(&mass, n, d[0], k[0], q, df));
                } else {
                    self.h = self.h.min(JUMP_STEP_W6S4OS);
                }
            }
        }
        let mut done = 0.0;
        let (mut q1, mut v1) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        while done < duration {
            if let Some(l) = &self.lift {
                // The lift ends with the window, or when a PMA meets a wall
                // (the response assumes k·I; measured: with it kept through
                // wall contact, τ = 0.5 s seed 7 went from 2.7 to 5.3·10⁻³).
                // Either is exact: the state is always the system's own.
                let mut k = [0.0; MAX_DOF];
                sys.stiffness(q, &mut k);
                if self.since_jump >= HYBRID_WINDOW || k[..n].iter().any(|&x| x != l.stiffness()) {
                    self.lift = None;
                }
            }
            self.update_hold(sys, n, q, v);
            let rem = duration - done;
            let cap = if self.hold.is_some() {
                self.max_step * HOLD_STEP_FACTOR
            } else {
                self.max_step
            };
            let h_want = self.h.min(cap);
            // Equal steps to the end of the interval; the tolerance avoids a sliver step.
            let steps_left = (rem / h_want * (1.0 - 1e-12)).ceil().max(1.0);
            let h = rem / steps_left;
            let (w6, tolerance, exponent) = self.pick();
            let method = if w6 { &self.w6s4os } else { &self.ros34pw2 };
            // One inlined copy of the step per arm size (1–4 sections).
            let ws = &mut self.ws;
            let mut theta = [1.0; PATH_POINTS];
            theta[..method.stages].copy_from_slice(&method.theta[..method.stages]);
            let lift = match (&mut self.lift, &mut self.hold) {
                (Some(l), _) => {
                    l.path(self.since_jump, h, &theta[..=method.stages], &mut self.path);
                    Some(&self.path)
                }
                (None, Some(hl)) => {
                    hl.path(self.since_jump, h, &theta[..=method.stages], &mut self.path);
                    Some(&self.path)
                }
                (None, None) => None,
            };
            let result = match n {
                9 => method.step::<9, S>(sys, q, v, h, ws, &mut q1, &mut v1, lift),
                6 => method.step::<6, S>(sys, q, v, h, ws, &mut q1, &mut v1, lift),
                3 => method.step::<3, S>(sys, q, v, h, ws, &mut q1, &mut v1, lift),
                12 => method.step::<12, S>(sys, q, v, h, ws, &mut q1, &mut v1, lift),
                _ => method.step::<0, S>(sys, q, v, h, ws, &mut q1, &mut v1, lift),
            };
            self.stats.evals += std::mem::take(&mut self.ws.evals);
            self.stats.factorizations += std::mem::take(&mut self.ws.factorizations);
            match result {
                Ok(()) => {}
                Err(StepFailure::NonFinite) | Err(StepFailure::NotPositiveDefinite)
                    if h > 1e3 * MIN_STEP =>
                {
                    // A too-long step can leave the physical range: retry shorter.
                    self.stats.rejected += 1;
                    self.h = h * 0.2;
                    continue;
                }
                Err(e) => return Err((e, done)),
            }
            let err = self.error_norm(sys.reference_mass(), n, tolerance);
            // The first step after a jump carries the onset of what the lift
            // leaves (the arm moves at the jump, the lift starts from rest),
            // which does not recur: if growing with FIRST_STEP_EXPONENT would
            // reach the next readout point, the next step goes there.
            let first = self.since_jump == 0.0 && self.lift.is_some() && err <= 1.0;
            let to_sample = first
                && steps_left > 1.0
                && (0.9 * root(err, FIRST_STEP_EXPONENT).recip()).min(4.0) * h >= rem - h;
            let fac = if err > 0.0 {
                (0.9 * root(err, exponent).recip()).clamp(0.2, 4.0)
            } else {
                4.0
            };
            if err <= 1.0 {
                *q = q1;
                *v = v1;
                done = if steps_left == 1.0 {
                    duration
                } else {
                    done + h
                };
                self.stats.accepted += 1;
                self.since_jump += h;
                // Do not let the forced shortening at the interval end shrink the history.
                self.h = (h * fac).max(if fac >= 1.0 { self.h } else { 0.0 });
                if to_sample {
                    self.h = self.h.max(rem - h);
                }
                if w6 && !self.pick().0 {
                    // ROS34PW2 takes over: W6S4OS's step is too long for it.
                    self.h *= HYBRID_HANDOVER_FACTOR;
                }
            } else {
                self.stats.rejected += 1;
                self.h = h * fac;
            }
            if self.h < MIN_STEP {
                return Err((StepFailure::StepTooSmall, done));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two coupled nonlinear oscillators with configuration-dependent mass; the
    /// "stiff part" given to the method is deliberately wrong (W-method
    /// property: order 3 for any A, in the non-stiff regime — with hλ ≫ 1 the
    /// order reduces, which is why the arm uses step-size control).
    struct Toy {
        k_guess: f64,
    }

    impl SecondOrderSystem for Toy {
        fn dim(&self) -> usize {
            2
        }
        fn eval(&mut self, q: &Vect, v: &Vect, m: &mut Mat, g: &mut Vect) {
            m[0][0] = 1.0 + 0.5 * q[1] * q[1];
            m[0][1] = 0.02 * q[0];
            m[1][0] = m[0][1];
            m[1][1] = 0.5;
            g[0] = -q[0] - 0.5 * q[0].powi(3) - 0.1 * v[0] + 0.3 * v[1] * v[1];
            g[1] = -40.0 * q[1] - 5.0 * v[1] + 0.2 * q[0];
        }
        fn damping(&self, out: &mut Vect) {
            out[0] = 0.1;
            out[1] = 5.0;
        }
        fn stiffness(&self, _q: &Vect, out: &mut Vect) {
            out[0] = self.k_guess;
            out[1] = 40.0 * self.k_guess;
        }
    }

    fn run(h: f64, k_guess: f64) -> f64 {
        run_with(RosenbrockW::ros34pw2(), h, k_guess)
    }

    fn run_with(rw: RosenbrockW, h: f64, k_guess: f64) -> f64 {
        let mut sys = Toy { k_guess };
        let mut ws = Workspace::default();
        let mut q = [0.0; MAX_DOF];
        let mut v = [0.0; MAX_DOF];
        q[0] = 1.0;
        q[1] = 0.1;
        let (mut q1, mut v1) = (q, v);
        for _ in 0..(2.0 / h).round() as usize {
            rw.step::<0, _>(&mut sys, &q, &v, h, &mut ws, &mut q1, &mut v1, None)
                .unwrap();
            q = q1;
            v = v1;
        }
        q[0]
    }

    #[test]
    fn ros34pw2_is_third_order_even_with_a_wrong_jacobian() {
        for &k_guess in &[1.0, 3.0, 0.0] {
            let reference = run(1e-4, k_guess);
            let e1 = (run(0.02, k_guess) - reference).abs();
            let e2 = (run(0.01, k_guess) - reference).abs();
            let order = (e1 / e2).log2();
            assert!(
                order > 2.6 && order < 3.6,
                "k_guess {k_guess}: errors {e1:e} {e2:e}, order {order}"
            );
        }
    }

    #[test]
    fn w6s4os_is_fourth_order_even_with_a_wrong_jacobian() {
        for &k_guess in &[1.0, 3.0, 0.0] {
            let rw = RosenbrockW::w6s4os();
            let reference = run_with(rw, 1e-4, k_guess);
            let e1 = (run_with(rw, 0.04, k_guess) - reference).abs();
            let e2 = (run_with(rw, 0.02, k_guess) - reference).abs();
            let order = (e1 / e2).log2();
            assert!(
                order > 3.6 && order < 4.6,
                "k_guess {k_guess}: errors {e1:e} {e2:e}, order {order}"
            );
        }
    }

    /// Size of the error estimate of one step of length h from a fixed state.
    fn estimate(rw: &RosenbrockW, h: f64, k_guess: f64) -> f64 {
        let mut sys = Toy { k_guess };
        let mut ws = Workspace::default();
        let mut q = [0.0; MAX_DOF];
        q[0] = 1.0;
        q[1] = 0.1;
        let v = [0.0; MAX_DOF];
        let (mut q1, mut v1) = (q, v);
        rw.step::<0, _>(&mut sys, &q, &v, h, &mut ws, &mut q1, &mut v1, None)
            .unwrap();
        (0..2)
            .map(|k| ws.err_q[k].powi(2) + ws.err_v[k].powi(2))
            .sum::<f64>()
            .sqrt()
    }

    #[test]
    fn error_estimates_scale_with_the_controller_power() {
        // The embedded solutions are W-methods of orders 2 and 3: the local
        // error estimate falls as h³ and h⁴ for any Jacobian approximation,
        // the powers the step controller assumes (`est_order`).
        for rw in [RosenbrockW::ros34pw2(), RosenbrockW::w6s4os()] {
            for &k_guess in &[1.0, 0.0] {
                let (e1, e2) = (estimate(&rw, 0.02, k_guess), estimate(&rw, 0.01, k_guess));
                let power = (e1 / e2).log2();
                assert!(
                    (power - rw.est_order as f64).abs() < 0.4,
                    "{} stages, k_guess {k_guess}: {e1:e} {e2:e}, power {power}",
                    rw.stages
                );
            }
        }
    }

    #[test]
    fn transformed_weights_are_consistent() {
        // Stiffly accurate: the last stage's transformed weight is 1, and the
        // embedded method is consistent (Σ b̂ = 1 ⇒ error weights annihilate
        // a constant-rate solution; checked through the toy's order above).
        let rw = RosenbrockW::ros34pw2();
        assert!((rw.m[3] - 1.0).abs() < 1e-12, "{:?}", rw.m);
        assert!(rw.e.iter().any(|&x| x.abs() > 1e-3));
        // The stage times from the transformed form are the row sums of the
        // published α: 0, α₂₁, α₃₁ + α₃₂, α₄₃.
        let alpha = [
            0.0,
            0.871_733_043_016_918,
            0.844_570_600_153_694_2 - 0.112_990_642_364_841_8,
            1.0,
        ];
        for i in 0..4 {
            assert!(
                (rw.theta[i] - alpha[i]).abs() < 1e-14,
                "stage {i}: {:?}",
                rw.theta
            );
        }
        // W6S4OS is given in transformed form only: its stage times (0, 0.145,
        // 0.382, 0.637, 0.756, 0.927) lie in the step, in order.
        let w6 = RosenbrockW::w6s4os();
        assert!(w6.theta[0] == 0.0 && w6.theta[5] < 1.0, "{:?}", w6.theta);
        assert!(
            w6.theta[..6].windows(2).all(|p| p[0] < p[1]),
            "{:?}",
            w6.theta
        );
    }

    #[test]
    fn adaptive_driver_meets_tolerance_on_toy() {
        let mut sys = Toy { k_guess: 1.0 };
        let mut q = [0.0; MAX_DOF];
        let mut v = [0.0; MAX_DOF];
        q[0] = 1.0;
        q[1] = 0.1;
        let mut int = Integrator::new(1e-4, 0.1);
        for _ in 0..20 {
            int.advance(&mut sys, &mut q, &mut v, 0.1, None).unwrap();
        }
        let reference = run(1e-4, 1.0);
        assert!((q[0] - reference).abs() < 1e-4, "{} vs {reference}", q[0]);
        assert!(int.stats.accepted > 10);
    }

    /// M q̈ = F − d q̇ − k q with a constant, coupled M whose two modes
    /// (5 g and 50 g) are overdamped: the part of the arm the lift is for.
    struct Overdamped {
        force: f64,
    }

    impl SecondOrderSystem for Overdamped {
        fn dim(&self) -> usize {
            2
        }
        fn eval(&mut self, q: &Vect, v: &Vect, m: &mut Mat, g: &mut Vect) {
            // Φ diag(0.005, 0.05) Φᵀ with Φ a rotation by 0.6 rad.
            let (c, s) = (0.6f64.cos(), 0.6f64.sin());
            m[0][0] = 0.005 * c * c + 0.05 * s * s;
            m[0][1] = (0.005 - 0.05) * c * s;
            m[1][0] = m[0][1];
            m[1][1] = 0.005 * s * s + 0.05 * c * c;
            for i in 0..2 {
                g[i] = [self.force, -0.5 * self.force][i] - 100.0 * v[i] - 1550.0 * q[i];
            }
        }
        fn damping(&self, out: &mut Vect) {
            out[..2].fill(100.0);
        }
        fn stiffness(&self, _q: &Vect, out: &mut Vect) {
            out[..2].fill(1550.0);
        }
    }

    /// From rest, a force jump on a linear overdamped system is all linear
    /// response: the lifted method follows it to round-off in a few long
    /// steps, where the hybrid needs many and is still off.
    #[test]
    fn the_lift_makes_a_linear_jump_exact() {
        let force = 20.0;
        let mut df = [0.0; MAX_DOF];
        df[0] = force;
        df[1] = -0.5 * force;
        let run = |method: Method, tolerance: f64| {
            let mut sys = Overdamped { force };
            let (mut q, mut v) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
            let mut int = Integrator::with_method(method, tolerance, 0.03);
            int.advance(&mut sys, &mut q, &mut v, 0.02, Some(&df))
                .unwrap();
            (q, int.stats)
        };
        let (exact, _) = run(Method::Ros34pw2, 1e-10);
        let (lifted, lifted_stats) = run(Method::Lifted, 1e-3);
        let (hybrid, hybrid_stats) = run(Method::Hybrid, 1e-3);
        let off = |q: Vect| (0..2).map(|i| (q[i] - exact[i]).abs()).fold(0.0, f64::max);
        assert!(
            exact[0].abs() > 1e-3,
            "the jump moves the system: {exact:?}"
        );
        assert!(off(lifted) < 1e-11, "lifted: {:e} off", off(lifted));
        assert!(
            off(hybrid) > 100.0 * off(lifted),
            "hybrid {:e}, lifted {:e}",
            off(hybrid),
            off(lifted)
        );
        assert!(
            lifted_stats.accepted <= 4 && hybrid_stats.accepted > 2 * lifted_stats.accepted,
            "steps: lifted {}, hybrid {}",
            lifted_stats.accepted,
            hybrid_stats.accepted
        );
    }

    /// A lightly damped linear swing, M = I, D = 0.5·I, K with equal
    /// diagonal (off the "walls"): its modes decouple, so the hold lift is
    /// its exact free motion.
    struct Swing;

    impl SecondOrderSystem for Swing {
        fn dim(&self) -> usize {
            2
        }
        fn eval(&mut self, q: &Vect, v: &Vect, m: &mut Mat, g: &mut Vect) {
            m[0][0] = 1.0;
            m[0][1] = 0.0;
            m[1][0] = 0.0;
            m[1][1] = 1.0;
            g[0] = 2.0 - 0.5 * v[0] - 30.0 * q[0] - 10.0 * q[1];
            g[1] = -1.0 - 0.5 * v[1] - 10.0 * q[0] - 30.0 * q[1];
        }
        fn damping(&self, out: &mut Vect) {
            out[..2].fill(0.5);
        }
        fn stiffness(&self, _q: &Vect, out: &mut Vect) {
            out[..2].fill(30.0);
        }
    }

    /// After [`HOLD_START`] the steps follow the swing's exact free motion:
    /// the difference they integrate is round-off, so they run at the hold's
    /// step cap and add no error of their own; without the lift the same
    /// hold takes the ordinary cap and adds error at every step.
    #[test]
    fn the_hold_lift_follows_a_slow_swing() {
        let mut df = [0.0; MAX_DOF];
        df[0] = 2.0;
        df[1] = -1.0;
        // States at the ends of 40 intervals of 0.1 s, the first with the jump.
        let run = |method: Method, tolerance: f64, q: Vect, v: Vect, jump: bool| {
            let mut sys = Swing;
            let (mut q, mut v) = (q, v);
            let mut int = Integrator::with_method(method, tolerance, 0.03);
            let mut at = Vec::new();
            for k in 0..40 {
                let jump = (jump && k == 0).then_some(&df);
                int.advance(&mut sys, &mut q, &mut v, 0.1, jump).unwrap();
                at.push((q, v, int.stats, int.hold_stage()));
            }
            at
        };
        let zero = [0.0; MAX_DOF];
        let lifted = run(Method::Lifted, 1e-3, zero, zero, true);
        let hybrid = run(Method::Hybrid, 1e-3, zero, zero, true);
        // 1.0 s is the end of interval 9: the lift starts with interval 10.
        assert_eq!(lifted[9].3, HoldStage::Pending);
        assert!(matches!(lifted[10].3, HoldStage::Active { .. }));
        // The error each run adds over the last 3 s: against the exact motion
        // from its own state at 1 s (forcing held, no jump).
        let added = |r: &[(Vect, Vect, Stats, HoldStage)]| {
            let exact = run(Method::Ros34pw2, 1e-10, r[9].0, r[9].1, false);
            (0..2)
                .map(|i| (r[39].0[i] - exact[29].0[i]).abs())
                .fold(0.0, f64::max)
        };
        let (by_lifted, by_hybrid) = (added(&lifted), added(&hybrid));
        assert!(
            by_lifted < 1e-9 && by_hybrid > 1e-6,
            "error added after 1 s: lifted {by_lifted:e}, hybrid {by_hybrid:e}"
        );
        let steps = |r: &[(Vect, Vect, Stats, HoldStage)]| r[39].2.accepted - r[9].2.accepted;
        // At the hold's cap: 3 s in steps of 0.03 s × HOLD_STEP_FACTOR, and
        // one more where the build's interval ends.
        let at_cap = (3.0 / (0.03 * HOLD_STEP_FACTOR)).round() as u64 + 1;
        assert!(
            steps(&lifted) <= at_cap && steps(&hybrid) >= 100,
            "steps over 3 s: lifted {}, hybrid {}",
            steps(&lifted),
            steps(&hybrid)
        );
    }
}
