//! Shared helpers of the integration tests.
#![allow(dead_code)]

use nalgebra::Vector3;
use physrc_arm::drive::SplitMix64;
use physrc_arm::kinematics::{cog_point, section_base, sigma, sigma_map};
use physrc_arm::series::family;
use physrc_arm::ArmParams;

/// Random PMA lengths inside the walls (bending up to ~3 rad per section).
pub fn random_q(rng: &mut SplitMix64, p: &ArmParams) -> Vec<f64> {
    (0..p.dof())
        .map(|_| p.l_min + (p.l_max - p.l_min) * rng.next_f64())
        .collect()
}

/// Random vector with entries in [-scale, scale].
pub fn random_vec(rng: &mut SplitMix64, n: usize, scale: f64) -> Vec<f64> {
    (0..n)
        .map(|_| scale * (2.0 * rng.next_f64() - 1.0))
        .collect()
}

/// Base-frame CoG of section i.
pub fn cog_position(p: &ArmParams, q: &[f64], i: usize) -> Vector3<f64> {
    let (o, w) = section_base(p, q, i);
    let sig = sigma(
        &Vector3::new(q[3 * i], q[3 * i + 1], q[3 * i + 2]),
        &sigma_map(p.radius),
        p.length,
    );
    let fam = family(sig.y * sig.y + sig.z * sig.z);
    o + w * cog_point(&sig, &Vector3::zeros(), &fam).p
}

/// Largest absolute entry.
pub fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}
