//! Linearization at the hanging rest pose: mass-matrix eigenvalues, undamped
//! frequencies and d/M decay rates (checks the numbers quoted in docs/arm.md).
//!
//! `cargo run --release -p physrc-arm --example modes`

// Numeric checks read best with explicit indices.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, SymmetricEigen};
use physrc_arm::{Arm, ArmParams, Model};

fn sorted(v: impl Iterator<Item = f64>) -> Vec<String> {
    let mut v: Vec<f64> = v.collect();
    v.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    v.iter().map(|x| format!("{x:.3e}")).collect()
}

fn main() {
    for model in [Model::Integral, Model::Cog] {
        let p = ArmParams::default();
        let arm = Arm::new(p.clone(), model).expect("valid");
        let physrc_arm::linearize::Linearization {
            mass: m,
            stiffness: k,
        } = physrc_arm::linearize::linearize(&arm);
        let li = m
            .clone()
            .cholesky()
            .expect("M is SPD")
            .l()
            .try_inverse()
            .expect("invertible");
        let sym = |a: DMatrix<f64>| (&a + a.transpose()) * 0.5;
        let freq = SymmetricEigen::new(sym(&li * &k * li.transpose())).eigenvalues;
        let rate = SymmetricEigen::new(sym(&li * li.transpose() * p.damping)).eigenvalues;
        println!("{model:?}");
        println!(
            "  M eigenvalues (kg):   {:?}",
            sorted(SymmetricEigen::new(m).eigenvalues.iter().copied())
        );
        println!(
            "  undamped freq. (Hz):  {:?}",
            sorted(freq.iter().map(|w| w.sqrt() / (2.0 * std::f64::consts::PI)))
        );
        println!("  d/M rates (1/s):      {:?}", sorted(rate.iter().copied()));
    }
}
