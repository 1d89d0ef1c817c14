//! Kinematics: closed form vs elementary transforms, PMA length identity,
//! straight-pose regularity, and analytic derivatives vs finite differences.

// Numeric checks read best with explicit indices.
#![allow(clippy::needless_range_loop)]

mod common;

use approx::assert_relative_eq;
use common::*;
use nalgebra::{Matrix3, Matrix4, Vector3};
use physrc_arm::drive::SplitMix64;
use physrc_arm::kinematics::*;
use physrc_arm::series::family;
use physrc_arm::{Arm, ArmParams, Model};

fn rz4(a: f64) -> Matrix4<f64> {
    rot_z(a).to_homogeneous()
}
fn ry4(a: f64) -> Matrix4<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c).to_homogeneous()
}
fn px4(d: f64) -> Matrix4<f64> {
    Matrix4::new_translation(&Vector3::new(d, 0.0, 0.0))
}

fn section_sigma(p: &ArmParams, l: [f64; 3]) -> Vector3<f64> {
    sigma(&Vector3::from(l), &sigma_map(p.radius), p.length)
}

#[test]
fn closed_form_matches_product_of_elementary_transforms() {
    let p = ArmParams::default();
    let mut rng = SplitMix64::new(1);
    for _ in 0..200 {
        let q = random_q(&mut rng, &p);
        let sig = section_sigma(&p, [q[0], q[1], q[2]]);
        let (s, ux, uy) = (sig.x, sig.y, sig.z);
        let phi = (ux * ux + uy * uy).sqrt();
        let theta = uy.atan2(ux);
        let lambda = s / phi;
        for &xi in &[0.0, 0.3, 0.77, 1.0] {
            let t = rz4(theta) * px4(lambda) * ry4(xi * phi) * px4(-lambda) * rz4(-theta);
            let (pos, rot) = section_pose(&sig, xi);
            let tp = t.fixed_view::<3, 1>(0, 3).into_owned();
            let tr = t.fixed_view::<3, 3>(0, 0).into_owned();
            assert_relative_eq!(pos, tp, epsilon = 1e-13);
            assert_relative_eq!(rot, tr, epsilon = 1e-12);
        }
        // L0 + l_j = s − r φ cos(α_j − θ): the arm bends away from the longest PMA.
        for j in 0..3 {
            let alpha = 2.0 * std::f64::consts::PI * j as f64 / 3.0;
            assert_relative_eq!(
                p.length + q[j],
                s - p.radius * phi * (alpha - theta).cos(),
                epsilon = 1e-14
            );
        }
    }
}

#[test]
fn straight_pose_is_finite_and_continuous() {
    let p = ArmParams::default();
    let arm = Arm::new(p.clone(), Model::Integral).unwrap();
    let base = [0.02; 9];
    let t0 = arm.dynamics().terms(&base, &[0.1; 9]);
    let mut tips0 = [0.0; 9];
    tip_positions(&p, &base, &mut tips0);
    assert!((tips0[0]).abs() < 1e-15 && (tips0[1]).abs() < 1e-15);
    for k in 0..9 {
        for &d in &[1e-9, -1e-9] {
            let mut q = base;
            q[k] += d;
            let t = arm.dynamics().terms(&q, &[0.1; 9]);
            let mut tips = [0.0; 9];
            tip_positions(&p, &q, &mut tips);
            for i in 0..9 {
                assert!(
                    tips[i].is_finite() && (tips[i] - tips0[i]).abs() < 1e-7,
                    "tip {i} jumps"
                );
                assert!(
                    (t.coriolis[i] - t0.coriolis[i]).abs() < 1e-6 * (1.0 + t0.coriolis[i].abs())
                );
                assert!((t.gravity[i] - t0.gravity[i]).abs() < 1e-6 * (1.0 + t0.gravity[i].abs()));
                for j in 0..9 {
                    assert!(t.mass[i][j].is_finite());
                    assert!(
                        (t.mass[i][j] - t0.mass[i][j]).abs() < 1e-6 * (1.0 + t0.mass[i][j].abs())
                    );
                }
            }
        }
    }
    // Exactly straight with zero velocity also stays finite (0/0 nowhere).
    let t = arm.dynamics().terms(&[0.0; 9], &[0.0; 9]);
    assert!(t.mass.iter().flatten().all(|x| x.is_finite()));
}

/// Analytic ∂p/∂σ and the q̈ = 0 acceleration of material points, CoG and tip
/// frame against central differences, at random and at near-straight σ.
#[test]
fn section_derivatives_match_finite_differences() {
    let p = ArmParams::default();
    let mut rng = SplitMix64::new(2);
    let mut sigmas = Vec::new();
    for _ in 0..50 {
        let q = random_q(&mut rng, &p);
        sigmas.push(section_sigma(&p, [q[0], q[1], q[2]]));
    }
    sigmas.push(section_sigma(&p, [0.01, 0.01, 0.01]));
    sigmas.push(section_sigma(&p, [0.01, 0.01 + 1e-6, 0.01]));
    let eps = 1e-6;
    for sig in sigmas {
        let sd = Vector3::from_column_slice(&random_vec(&mut rng, 3, 1.0))
            .component_mul(&Vector3::new(0.05, 4.0, 4.0));
        for &xi in &[0.2, 0.6, 1.0] {
            let ap = material_point(&sig, &sd, xi);
            for k in 0..3 {
                let mut e = Vector3::zeros();
                e[k] = eps;
                let fd = (material_point(&(sig + e), &sd, xi).p
                    - material_point(&(sig - e), &sd, xi).p)
                    / (2.0 * eps);
                assert_relative_eq!(ap.jac.column(k).into_owned(), fd, epsilon = 1e-8);
            }
            let e2 = 1e-4;
            let pdd = (material_point(&(sig + sd * e2), &sd, xi).p - 2.0 * ap.p
                + material_point(&(sig - sd * e2), &sd, xi).p)
                / (e2 * e2);
            assert_relative_eq!(ap.pdd, pdd, epsilon = 1e-5 * (1.0 + ap.pdd.norm()));
        }
        let fam = |s: &Vector3<f64>| family(s.y * s.y + s.z * s.z);
        // CoG: exact integral of p, and its derivatives.
        let cog = cog_point(&sig, &sd, &fam(&sig));
        let g = physrc_arm::quadrature::GaussLegendre::new(16);
        let num: Vector3<f64> = (0..g.n)
            .map(|i| material_point(&sig, &sd, g.nodes[i]).p * g.weights[i])
            .sum();
        assert_relative_eq!(cog.p, num, epsilon = 1e-13);
        let num_pdd: Vector3<f64> = (0..g.n)
            .map(|i| material_point(&sig, &sd, g.nodes[i]).pdd * g.weights[i])
            .sum();
        assert_relative_eq!(cog.pdd, num_pdd, epsilon = 1e-10 * (1.0 + num_pdd.norm()));
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = eps;
            let fd = (cog_point(&(sig + e), &sd, &fam(&(sig + e))).p
                - cog_point(&(sig - e), &sd, &fam(&(sig - e))).p)
                / (2.0 * eps);
            assert_relative_eq!(cog.jac.column(k).into_owned(), fd, epsilon = 1e-8);
        }
        // Tip frame: angular velocity Jacobian and angular acceleration.
        let tf = tip_frame(&sig, &sd, &fam(&sig));
        assert_relative_eq!(tf.rot, section_pose(&sig, 1.0).1, epsilon = 1e-14);
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = eps;
            let rp = tip_frame(&(sig + e), &sd, &fam(&(sig + e))).rot;
            let rm = tip_frame(&(sig - e), &sd, &fam(&(sig - e))).rot;
            let w = (rp - rm) / (2.0 * eps) * tf.rot.transpose();
            let wv = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
            assert_relative_eq!(tf.jw.column(k).into_owned(), wv, epsilon = 1e-8);
        }
        assert_relative_eq!(tf.w, tf.jw * sd, epsilon = 1e-14);
        let sp = sig + sd * eps;
        let sm = sig - sd * eps;
        let wd =
            (tip_frame(&sp, &sd, &fam(&sp)).w - tip_frame(&sm, &sd, &fam(&sm)).w) / (2.0 * eps);
        assert_relative_eq!(tf.wd, wd, epsilon = 1e-7 * (1.0 + wd.norm()));
    }
}

#[test]
fn chain_applies_twist_between_sections() {
    // Base bent in +x only; the second section bent "in its own x": with the
    // π/3 twist its tip moves along the base direction rotated by π/3.
    let p = ArmParams::default();
    let mut q = vec![0.0; 9];
    // Section 2: PMA 1 short → bends toward its local +x.
    q[3] = -0.01;
    q[4] = 0.005;
    q[5] = 0.005;
    let base_tip = point_position(&p, &q, 0, 1.0);
    let tip2 = point_position(&p, &q, 1, 1.0);
    let d = tip2 - base_tip;
    let ang = d.y.atan2(d.x);
    assert_relative_eq!(ang, std::f64::consts::FRAC_PI_3, epsilon = 1e-12);
    let mut tips = [0.0; 9];
    tip_positions(&p, &q, &mut tips);
    assert_relative_eq!(tips[3], tip2.x, epsilon = 1e-15);
}
