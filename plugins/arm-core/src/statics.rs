//! Static equilibrium G(q) + K(q) = F by damped Newton iteration (for initial
//! conditions and validation). Does not depend on the mass model: G is exact
//! via the CoG in both.

use crate::dynamics::Dynamics;
use crate::error::ArmError;
use crate::forces::{actuation_force, Springs};
use crate::linalg::{chol_solve, Mat, Vect, ZERO_MAT};
use crate::params::{ArmParams, Model, MAX_DOF};

fn residual(
    dynamics: &Dynamics,
    springs: &Springs,
    force: &Vect,
    q: &Vect,
    n: usize,
    out: &mut Vect,
) {
    let zero = [0.0; MAX_DOF];
    let t = dynamics.terms(&q[..n], &zero[..n]);
    for i in 0..n {
        out[i] = t.gravity[i] + springs.force(q[i]).0 - force[i];
    }
}

/// Solves for the static pose under constant gauge pressures (Pa), starting
/// from `q0` (3N values). Returns q with |residual| < 1e-10 N.
pub fn static_equilibrium(
    params: &ArmParams,
    pressures: &[f64],
    q0: &[f64],
) -> Result<Vec<f64>, ArmError> {
    params.validate()?;
    let n = params.dof();
    if pressures.len() != n || q0.len() != n {
        return Err(ArmError::InvalidInput(format!(
            "need {n} pressures and {n} initial lengths"
        )));
    }
    let dynamics = Dynamics::new(params, Model::Cog);
    let springs = Springs::new(params);
    let mut force = [0.0; MAX_DOF];
    for i in 0..n {
        force[i] = actuation_force(params, pressures[i]);
    }
    let mut q = [0.0; MAX_DOF];
    q[..n].copy_from_slice(q0);
    let mut r = [0.0; MAX_DOF];
    residual(&dynamics, &springs, &force, &q, n, &mut r);
    for _ in 0..100 {
        let norm = r[..n].iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm < 1e-10 {
            return Ok(q[..n].to_vec());
        }
        // Central-difference Jacobian; it is symmetric (a Hessian of V), so solve via LU-free
        // normal route: J is SPD near a stable equilibrium, fall back to least squares otherwise.
        let mut jac: Mat = ZERO_MAT;
        let eps = 1e-7;
        for j in 0..n {
            let (mut qp, mut qm) = (q, q);
            qp[j] += eps;
            qm[j] -= eps;
            let (mut rp, mut rm) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
            residual(&dynamics, &springs, &force, &qp, n, &mut rp);
            residual(&dynamics, &springs, &force, &qm, n, &mut rm);
            for i in 0..n {
                jac[i][j] = (rp[i] - rm[i]) / (2.0 * eps);
            }
        }
        // Normal equations JᵀJ dx = Jᵀ r are SPD whenever J is nonsingular.
        let mut jtj: Mat = ZERO_MAT;
        let mut jtr = [0.0; MAX_DOF];
        for a in 0..n {
            for b in 0..n {
                jtj[a][b] = (0..n).map(|k| jac[k][a] * jac[k][b]).sum();
            }
            jtr[a] = (0..n).map(|k| jac[k][a] * r[k]).sum();
        }
        let mut l: Mat = ZERO_MAT;
        crate::linalg::cholesky(&jtj, n, &mut l).map_err(|_| ArmError::Diverged {
            time: 0.0,
            reason: "singular static Jacobian".into(),
        })?;
        chol_solve(&l, n, &mut jtr);
        // Backtracking on the residual norm.
        let mut step = 1.0;
        loop {
            let mut qn = q;
            for i in 0..n {
                qn[i] -= step * jtr[i];
            }
            let mut rn = [0.0; MAX_DOF];
            residual(&dynamics, &springs, &force, &qn, n, &mut rn);
            let nn = rn[..n].iter().map(|x| x * x).sum::<f64>().sqrt();
            if nn < norm || step < 1e-6 {
                q = qn;
                r = rn;
                break;
            }
            step *= 0.5;
        }
    }
    Err(ArmError::Diverged {
        time: 0.0,
        reason: "static equilibrium did not converge in 100 Newton steps".into(),
    })
}
