//! Energy: conservation without damping and forcing (validates M, C q̇, G and
//! K together through the integrator), and passivity with damping.

// Numeric checks read best with explicit indices.
#![allow(clippy::needless_range_loop)]

use nalgebra::SymmetricEigen;
use physrc_arm::{Arm, ArmParams, Model};

/// Displacement of q along the three slowest linear modes at the hanging rest
/// pose (largest entry `amp` metres). Starting there keeps the stiff 50–270 Hz
/// modes nearly unexcited, so a tight tolerance resolves everything that moves.
fn slow_mode_displacement(arm: &Arm, amp: f64) -> Vec<f64> {
    let n = arm.dof();
    let q0 = arm.q().to_vec();
    let physrc_arm::linearize::Linearization {
        mass: m,
        stiffness: k,
    } = physrc_arm::linearize::linearize(arm);
    let li = m.cholesky().unwrap().l().try_inverse().unwrap();
    let a = &li * &k * li.transpose();
    let eig = SymmetricEigen::new((&a + a.transpose()) * 0.5);
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&x, &y| eig.eigenvalues[x].partial_cmp(&eig.eigenvalues[y]).unwrap());
    let mut dq = vec![0.0; n];
    for (w, &i) in [1.0, 0.5, 0.3].iter().zip(&idx[..3]) {
        let x = li.transpose() * eig.eigenvectors.column(i);
        let s = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for j in 0..n {
            dq[j] += w * x[j] / s;
        }
    }
    let s = dq.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    q0.iter().zip(&dq).map(|(a, b)| a + amp * b / s).collect()
}

/// Relative drift max|E(t) − E(0)| / (E(0) − E_rest) over `duration`.
fn drift(model: Model, tolerance: f64, duration: f64) -> (f64, f64) {
    let p = ArmParams {
        damping: 0.0,
        tolerance,
        ..ArmParams::default()
    };
    let mut arm = Arm::new(p, model).unwrap();
    let e_rest = arm.potential_energy();
    let q = slow_mode_displacement(&arm, 0.004);
    arm.set_q_qdot(&q, &[0.0; 9]).unwrap();
    let e0 = arm.kinetic_energy() + arm.potential_energy();
    let mut worst: f64 = 0.0;
    let mut t_max: f64 = 0.0;
    for _ in 0..(duration / 0.01).round() as usize {
        arm.step(&[0.0; 9], 0.01).unwrap();
        assert_eq!(arm.wall_energy(), 0.0, "walls must stay inactive");
        worst = worst.max((arm.kinetic_energy() + arm.potential_energy() - e0).abs());
        t_max = t_max.max(arm.kinetic_energy());
    }
    assert!(t_max > 0.5 * (e0 - e_rest), "the pose must actually swing");
    (worst / (e0 - e_rest), e0 - e_rest)
}

#[test]
fn energy_is_conserved_without_damping_integral() {
    let (rel, e) = drift(Model::Integral, 1e-7, 10.0);
    println!("integral model: relative energy drift {rel:.2e} of {e:.3e} J over 10 s");
    assert!(rel < 1e-6, "{rel}");
}

#[test]
fn energy_is_conserved_without_damping_cog() {
    let (rel, e) = drift(Model::Cog, 5e-8, 10.0);
    println!("cog model: relative energy drift {rel:.2e} of {e:.3e} J over 10 s");
    assert!(rel < 1e-6, "{rel}");
}

#[test]
fn damped_energy_never_increases() {
    for model in [Model::Integral, Model::Cog] {
        let mut arm = Arm::new(ArmParams::default(), model).unwrap();
        let mut q = arm.q().to_vec();
        q[0] += 0.02;
        q[4] -= 0.005;
        arm.set_q_qdot(&q, &[0.0; 9]).unwrap();
        let mut e_prev = arm.kinetic_energy() + arm.potential_energy();
        for _ in 0..300 {
            arm.step(&[0.0; 9], 0.01).unwrap();
            let e = arm.kinetic_energy() + arm.potential_energy();
            assert!(
                e <= e_prev + 1e-9,
                "{model:?}: energy rose from {e_prev} to {e}"
            );
            e_prev = e;
        }
    }
}
