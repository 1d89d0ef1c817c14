//! One step of a Rosenbrock–W tableau on M(q) q̈ = g(q, q̇), with its
//! embedded error estimate and the norm the step controller reads it in.
//!
//! The W-matrix is built from the stiff linear part only: A = [[0, I],
//! [−M_n⁻¹ K_n, −M_n⁻¹ D]] with D, K_n diagonal, so each stage solves
//! (M_n + hγ D + (hγ)² K_n) u_v = … — one LDLᵀ per step — after one LDLᵀ of
//! M at the stage state for f itself. A W-method keeps its order for any
//! such A; gravity, Coriolis and the wall nonlinearity enter through f.
//! All storage is fixed-size and lives in [`Workspace`]: no allocation per
//! step.

use crate::lift::LiftPath;
use crate::linalg::{ldlt, ldlt_solve, mat_vec, mat_vec2, Mat, Vect, ZERO_MAT};
use crate::params::MAX_DOF;
use crate::system::SecondOrderSystem;
use crate::tableau::{RosenbrockW, MAX_STAGES};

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

/// Position scale of the error norm (m): 1 cm of PMA length.
const Q_SCALE: f64 = 0.01;
/// Velocity scale of the error norm (m/s).
const V_SCALE: f64 = 0.1;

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
    /// The state of the last step's first stage and its g; M there is
    /// `mass_n`, which only that stage writes. A rejected step's retry
    /// starts from the same state, so it need not evaluate again.
    first: Option<(Vect, Vect, Vect)>,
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
            first: None,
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
    /// step's end (see `crate::lift`).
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
                match &ws.first {
                    Some((fq, fv, fg)) if fq[..n] == q[..n] && fv[..n] == v[..n] => g = *fg,
                    _ => {
                        sys.eval(&yq, &yv, &mut ws.mass_n, &mut g);
                        ws.evals += 1;
                        ws.first = Some((*q, *v, g));
                    }
                }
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

impl Workspace {
    /// Forgets the first stage kept for a retry: the system changes (a new
    /// forcing) whenever the driver is called again.
    pub fn forget_first_stage(&mut self) {
        self.first = None;
    }

    /// The scaled norm of the last step's error estimate (≤ 1: accept):
    /// e_qᵀ M_n e_q and e_vᵀ M_n e_v over the reference mass, i.e. the mean
    /// squared displacement and velocity error of the arm's material, against
    /// `tolerance · Q_SCALE` and `tolerance · V_SCALE`. Weighted by M, an
    /// error counts by how much it moves the body: the heavy bending
    /// directions are held tight, while the light directions' fast,
    /// overdamped velocity transients after a jump, which barely move the
    /// tips, do not force tiny steps.
    pub fn error_norm(&self, mass: f64, n: usize, tolerance: f64) -> f64 {
        let (eq, ev, m) = (&self.err_q, &self.err_v, &self.mass_n);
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
}
