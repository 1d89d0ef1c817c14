//! Statics and symmetry: force balance against hand calculations, bending
//! direction, 120° rotational symmetry, and cc vs cog equilibria.

// Numeric checks read best with explicit indices.
#![allow(clippy::needless_range_loop)]

mod common;

use common::max_abs;
use physrc_arm::drive::step_response;
use physrc_arm::statics::static_equilibrium;
use physrc_arm::{Arm, ArmParams, Model};
use std::f64::consts::PI;

fn settle(model: Model, p: &[f64; 9], seconds: f64) -> Arm {
    let mut arm = Arm::new(ArmParams::default(), model).unwrap();
    for _ in 0..(seconds / 0.1).round() as usize {
        arm.step(p, 0.1).unwrap();
    }
    arm
}

#[test]
fn equal_base_pressures_extend_without_bending() {
    let par = ArmParams::default();
    let pressure = 350e3;
    let mut p = [0.0; 9];
    p[..3].fill(pressure);
    let f = PI * par.piston_radius.powi(2) * (pressure - par.p_deadzone);
    let w = par.mass * par.gravity;
    // Hand force balance of the straight hanging arm: PMA j of section i carries
    // a third of the weight below the section's middle, k l = F + w (N − i + ½)/3.
    let expected = [
        (f + 2.5 * w / 3.0) / par.stiffness,
        1.5 * w / 3.0 / par.stiffness,
        0.5 * w / 3.0 / par.stiffness,
    ];
    let q_static = static_equilibrium(&par, &p, &[0.0; 9]).unwrap();
    for model in [Model::Integral, Model::Cog] {
        let arm = settle(model, &p, 5.0);
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    (arm.q()[3 * i + j] - expected[i]).abs() < 1e-9,
                    "{model:?} section {i}: {} vs {}",
                    arm.q()[3 * i + j],
                    expected[i]
                );
                assert!((q_static[3 * i + j] - expected[i]).abs() < 1e-12);
            }
            let tip = &arm.tips()[3 * i..3 * i + 3];
            assert!(
                tip[0].abs() < 1e-12 && tip[1].abs() < 1e-12,
                "{model:?}: tip {i} bent: {tip:?}"
            );
        }
        let len: f64 = (0..3).map(|i| par.length + expected[i]).sum();
        assert!((arm.tips()[8] - len).abs() < 1e-12);
    }
    println!(
        "base extension at {} kPa: {:.4} mm (F = {f:.2} N)",
        pressure / 1e3,
        expected[0] * 1e3
    );
}

#[test]
fn one_pressurized_pma_bends_the_arm_away_from_it_in_its_plane() {
    // PMA 1 of the base is at α = 0 (+x): the base must bend towards −x, and by
    // the isotropy of the sections' bending stiffness the arm stays in the x–z plane.
    let par = ArmParams::default();
    let mut p = [0.0; 9];
    p[0] = 400e3;
    let q = static_equilibrium(&par, &p, &[0.0; 9]).unwrap();
    let mut tips = [0.0; 9];
    physrc_arm::kinematics::tip_positions(&par, &q, &mut tips);
    assert!(tips[0] < -0.02, "base tip x = {}", tips[0]);
    for i in 0..3 {
        assert!(
            tips[3 * i + 1].abs() < 1e-9,
            "tip {i} leaves the bending plane: y = {}",
            tips[3 * i + 1]
        );
    }
    // The pressurized PMA is the longest of the base section.
    assert!(q[0] > q[1] && q[0] > q[2]);
    // The dynamics settles into the same pose.
    let arm = settle(Model::Integral, &p, 40.0);
    for k in 0..9 {
        assert!(
            (arm.tips()[k] - tips[k]).abs() < 1e-7,
            "coord {k}: {} vs {}",
            arm.tips()[k],
            tips[k]
        );
    }
    println!("one PMA at 400 kPa: tips {tips:.4?}");
}

#[test]
fn rotating_the_pressure_pattern_by_120_degrees_rotates_the_tips() {
    // PMA j sits at α_j = 2π(j−1)/3; moving the pressure of PMA 1 to PMA 2 etc.
    // is a +120° rotation of the load, so every tip must rotate by +120° about z.
    let a = [420e3, 260e3, 150e3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let b = [a[2], a[0], a[1], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for model in [Model::Integral, Model::Cog] {
        let ta = step_response(ArmParams::default(), model, &a, 1.0, 0.0125).unwrap();
        let tb = step_response(ArmParams::default(), model, &b, 1.0, 0.0125).unwrap();
        let (s, c) = (2.0 * PI / 3.0).sin_cos();
        let mut worst: f64 = 0.0;
        for (xa, xb) in ta.tips.iter().zip(&tb.tips) {
            for i in 0..3 {
                let (x, y, z) = (xa[3 * i], xa[3 * i + 1], xa[3 * i + 2]);
                let rot = [c * x - s * y, s * x + c * y, z];
                for k in 0..3 {
                    worst = worst.max((rot[k] - xb[3 * i + k]).abs());
                }
            }
        }
        let swing = ta.tips.iter().map(|t| t[6].abs()).fold(0.0, f64::max);
        assert!(swing > 0.05, "the step must move the tip");
        assert!(worst < 1e-9, "{model:?}: symmetry violated by {worst:e} m");
    }
}

#[test]
fn cog_and_integral_models_share_statics_and_differ_in_dynamics() {
    let par = ArmParams::default();
    let p = [450e3, 180e3, 100e3, 0.0, 300e3, 0.0, 0.0, 0.0, 250e3];
    let q_static = static_equilibrium(&par, &p, &[0.0; 9]).unwrap();
    let cc = settle(Model::Integral, &p, 40.0);
    let cog = settle(Model::Cog, &p, 40.0);
    let d_cc = cc
        .q()
        .iter()
        .zip(&q_static)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let d_cog = cog
        .q()
        .iter()
        .zip(&q_static)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        d_cc < 1e-8 && d_cog < 1e-8,
        "settled poses differ from statics: {d_cc:e}, {d_cog:e}"
    );
    // Dynamic difference on the same step input.
    let a = step_response(par.clone(), Model::Integral, &p, 3.0, 0.0125).unwrap();
    let b = step_response(par, Model::Cog, &p, 3.0, 0.0125).unwrap();
    let (mut num, mut den) = (0.0, 0.0);
    let mean: Vec<f64> = (0..9)
        .map(|k| a.tips.iter().map(|t| t[k]).sum::<f64>() / a.tips.len() as f64)
        .collect();
    for (x, y) in a.tips.iter().zip(&b.tips) {
        for k in 0..9 {
            num += (x[k] - y[k]).powi(2);
            den += (x[k] - mean[k]).powi(2);
        }
    }
    let rel = (num / den).sqrt();
    let peak = a
        .tips
        .iter()
        .zip(&b.tips)
        .map(|(x, y)| max_abs(&[x[6] - y[6], x[7] - y[7], x[8] - y[8]]))
        .fold(0.0, f64::max);
    println!("cog vs integral, 3 s step response: relative RMS tip difference {rel:.3e}, peak distal-tip difference {:.2} mm", peak * 1e3);
    // docs/arm.md states 14 %; a factor of two either way means the models
    // changed, not the integrator's noise.
    assert!(
        rel > 0.07 && rel < 0.28,
        "relative RMS tip difference {rel}"
    );
}
