//! Dynamics: M symmetric positive definite, M and Kane's C q̇ against finite
//! differences of the Lagrangian, G against the gravity potential, for both models.

// Numeric checks read best with explicit indices.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use physrc_arm::drive::SplitMix64;
use physrc_arm::dynamics::Dynamics;
use physrc_arm::kinematics::point_position;
use physrc_arm::linalg::{cholesky, ZERO_MAT};
use physrc_arm::quadrature::GaussLegendre;
use physrc_arm::{ArmParams, Model};

fn models() -> Vec<(Model, ArmParams)> {
    let p = ArmParams::default();
    let beta = ArmParams {
        cog_beta: 1.7,
        ..p.clone()
    };
    let two = ArmParams {
        sections: 2,
        ..p.clone()
    };
    let four = ArmParams {
        sections: 4,
        quad_order: 4,
        ..p.clone()
    };
    vec![
        (Model::Integral, p.clone()),
        (Model::Cog, p),
        (Model::Cog, beta),
        (Model::Integral, two),
        (Model::Integral, four),
    ]
}

/// Kinetic energy from finite-difference velocities of the mass points
/// (independent of the analytic Jacobians). Plain lumped CoG for Model::Cog.
fn kinetic_fd(p: &ArmParams, model: Model, q: &[f64], qd: &[f64]) -> f64 {
    let eps = 1e-6;
    let qp: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a + eps * b).collect();
    let qm: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a - eps * b).collect();
    let mut t = 0.0;
    for i in 0..p.sections {
        match model {
            Model::Integral => {
                let g = GaussLegendre::new(p.quad_order);
                for k in 0..g.n {
                    let v = (point_position(p, &qp, i, g.nodes[k])
                        - point_position(p, &qm, i, g.nodes[k]))
                        / (2.0 * eps);
                    t += 0.5 * p.mass * g.weights[k] * v.norm_squared();
                }
            }
            Model::Cog => {
                let v = (cog_position(p, &qp, i) - cog_position(p, &qm, i)) / (2.0 * eps);
                t += 0.5 * p.mass * v.norm_squared();
            }
        }
    }
    t
}

fn quad(m: &physrc_arm::linalg::Mat, x: &[f64]) -> f64 {
    let n = x.len();
    (0..n)
        .map(|i| (0..n).map(|j| x[i] * m[i][j] * x[j]).sum::<f64>())
        .sum()
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let mut rng = SplitMix64::new(10);
    for (model, p) in models() {
        let d = Dynamics::new(&p, model);
        let n = p.dof();
        for _ in 0..20 {
            let q = random_q(&mut rng, &p);
            let t = d.terms(&q, &vec![0.0; n]);
            for i in 0..n {
                for j in 0..n {
                    assert_eq!(t.mass[i][j], t.mass[j][i]);
                }
            }
            let mut l = ZERO_MAT;
            assert!(
                cholesky(&t.mass, n, &mut l).is_ok(),
                "{model:?}: M not SPD at {q:?}"
            );
        }
    }
}

#[test]
fn mass_matrix_matches_finite_difference_kinetic_energy() {
    let mut rng = SplitMix64::new(11);
    for (model, p) in models() {
        if p.cog_beta != 1.0 {
            continue; // β ≠ 1 adds a term that is not a point-mass energy
        }
        let d = Dynamics::new(&p, model);
        let n = p.dof();
        for _ in 0..10 {
            let q = random_q(&mut rng, &p);
            let t = d.terms(&q, &vec![0.0; n]);
            for _ in 0..5 {
                let qd = random_vec(&mut rng, n, 0.5);
                let t_an = 0.5 * quad(&t.mass, &qd);
                let t_fd = kinetic_fd(&p, model, &q, &qd);
                assert!(
                    (t_an - t_fd).abs() < 1e-7 * t_fd,
                    "{model:?} N={}: {t_an} vs {t_fd}",
                    p.sections
                );
            }
        }
    }
}

/// Kane's C q̇ against the Christoffel form C q̇ = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q.
#[test]
fn coriolis_matches_christoffel_form() {
    let mut rng = SplitMix64::new(12);
    for (model, p) in models() {
        let d = Dynamics::new(&p, model);
        let n = p.dof();
        for _ in 0..10 {
            let q = random_q(&mut rng, &p);
            let qd = random_vec(&mut rng, n, 0.5);
            let zero = vec![0.0; n];
            let eps = 1e-6;
            let shifted = |dir: &[f64], s: f64| -> Vec<f64> {
                q.iter().zip(dir).map(|(a, b)| a + s * b).collect()
            };
            let mp = d.terms(&shifted(&qd, eps), &zero).mass;
            let mm = d.terms(&shifted(&qd, -eps), &zero).mass;
            let mut expected = vec![0.0; n];
            for i in 0..n {
                let mut e = vec![0.0; n];
                e[i] = 1.0;
                let tp = quad(&d.terms(&shifted(&e, eps), &zero).mass, &qd);
                let tm = quad(&d.terms(&shifted(&e, -eps), &zero).mass, &qd);
                let mdot_qd: f64 = (0..n)
                    .map(|j| (mp[i][j] - mm[i][j]) / (2.0 * eps) * qd[j])
                    .sum();
                expected[i] = mdot_qd - 0.5 * (tp - tm) / (2.0 * eps);
            }
            let c = d.terms(&q, &qd).coriolis;
            let scale = max_abs(&expected);
            for i in 0..n {
                assert!(
                    (c[i] - expected[i]).abs() < 1e-6 * scale,
                    "{model:?} N={} coord {i}: {} vs {}",
                    p.sections,
                    c[i],
                    expected[i]
                );
            }
        }
    }
}

#[test]
fn gravity_is_gradient_of_gravity_potential() {
    let mut rng = SplitMix64::new(13);
    for (model, p) in models() {
        let d = Dynamics::new(&p, model);
        let n = p.dof();
        let zero = vec![0.0; n];
        for _ in 0..10 {
            let q = random_q(&mut rng, &p);
            let t = d.terms(&q, &zero);
            // V_g from the CoG positions directly.
            let vg: f64 = (0..p.sections)
                .map(|i| -p.mass * p.gravity * cog_position(&p, &q, i).z)
                .sum();
            assert!((vg - t.v_gravity).abs() < 1e-14);
            for i in 0..n {
                let eps = 1e-6;
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[i] += eps;
                qm[i] -= eps;
                let fd =
                    (d.terms(&qp, &zero).v_gravity - d.terms(&qm, &zero).v_gravity) / (2.0 * eps);
                assert!(
                    (fd - t.gravity[i]).abs() < 1e-7 * (1.0 + fd.abs()),
                    "{model:?}: {fd} vs {}",
                    t.gravity[i]
                );
            }
        }
    }
}

#[test]
fn quadrature_order_5_is_converged() {
    // M with n Gauss points vs 16, over random poses up to the walls (bending
    // up to ~4.5 rad per section: far beyond normal motion).
    let p = ArmParams::default();
    let fine = ArmParams {
        quad_order: 16,
        ..p.clone()
    };
    let d16 = Dynamics::new(&fine, Model::Integral);
    let mut worst5 = 0.0;
    for order in 3..=7 {
        let d = Dynamics::new(
            &ArmParams {
                quad_order: order,
                ..p.clone()
            },
            Model::Integral,
        );
        let mut rng = SplitMix64::new(14);
        let mut worst: f64 = 0.0;
        for _ in 0..50 {
            let q = random_q(&mut rng, &p);
            let qd = random_vec(&mut rng, 9, 0.5);
            let (a, b) = (d.terms(&q, &qd), d16.terms(&q, &qd));
            let norm = (0..9).map(|i| b.mass[i][i]).fold(0.0, f64::max);
            for i in 0..9 {
                for j in 0..9 {
                    worst = worst.max((a.mass[i][j] - b.mass[i][j]).abs() / norm);
                }
            }
        }
        println!("{order}-point quadrature: worst M error {worst:.2e} of max diag(M)");
        if order == 5 {
            worst5 = worst;
        }
    }
    assert!(worst5 < 1e-5, "{worst5}");
}
