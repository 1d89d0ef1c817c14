//! The arm linearized about its current pose at rest: mass matrix M and
//! stiffness K = ∂G/∂q + k·I (by central differences of gravity). Used to
//! find the linear modes (frequencies, decay rates, mode shapes).

use crate::Arm;
use nalgebra::DMatrix;

/// M and K at the arm's current q, with q̇ = 0.
pub struct Linearization {
    pub mass: DMatrix<f64>,
    /// Symmetrized stiffness: gravity gradient plus the PMA stiffness (walls
    /// are inactive near rest and left out).
    pub stiffness: DMatrix<f64>,
}

pub fn linearize(arm: &Arm) -> Linearization {
    let n = arm.dof();
    let q = arm.q().to_vec();
    let zero = vec![0.0; n];
    let terms = arm.dynamics().terms(&q, &zero);
    let mass = DMatrix::from_fn(n, n, |i, j| terms.mass[i][j]);
    let e = 1e-7;
    let mut k = DMatrix::zeros(n, n);
    for j in 0..n {
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[j] += e;
        qm[j] -= e;
        let gp = arm.dynamics().terms(&qp, &zero).gravity;
        let gm = arm.dynamics().terms(&qm, &zero).gravity;
        for i in 0..n {
            k[(i, j)] = (gp[i] - gm[i]) / (2.0 * e);
        }
        k[(j, j)] += arm.params().stiffness;
    }
    let stiffness = (&k + k.transpose()) * 0.5;
    Linearization { mass, stiffness }
}
