//! Singularity-free constant-curvature kinematics (docs/architecture.md, "The arm model"): one section's
//! points, CoG and tip frame with their derivatives, and the chain of sections.
//!
//! A section's configuration is σ = (s, u_x, u_y), linear in its three PMA
//! length changes l = (l1, l2, l3): s = L0 + (l1+l2+l3)/3,
//! u_x = (l2 + l3 − 2 l1)/(3r), u_y = (l3 − l2)/(√3 r). φ² = u_x² + u_y² is
//! the squared bending angle; ω = (−u_y, u_x, 0) the rotation vector of the tip.
//! Everything is written through S, Cf, E of b = (ξφ)² (see `series`), so it is
//! smooth and finite through the straight pose.

use crate::params::ArmParams;
use crate::series::{family, s_cf, Family, Fn3};
use nalgebra::{Matrix3, Vector3};

/// dσ/dl for one section: σ − (L0, 0, 0) = L · l.
pub fn sigma_map(radius: f64) -> Matrix3<f64> {
    let a = 1.0 / (3.0 * radius);
    let c = 1.0 / (3f64.sqrt() * radius);
    Matrix3::new(
        1.0 / 3.0,
        1.0 / 3.0,
        1.0 / 3.0, //
        -2.0 * a,
        a,
        a, //
        0.0,
        -c,
        c,
    )
}

/// σ of a section from its PMA length changes.
#[inline]
pub fn sigma(l: &Vector3<f64>, map: &Matrix3<f64>, length: f64) -> Vector3<f64> {
    let mut s = map * l;
    s.x += length;
    s
}

/// Skew-symmetric matrix [v]× with [v]× w = v × w.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation about z by `angle` (the inter-section twist Z).
pub fn rot_z(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// A material point of a section in the section's base frame, with its
/// Jacobian ∂p/∂σ and its acceleration at σ̈ = 0 (Σ ∂²p/∂σ_a∂σ_b σ̇_a σ̇_b).
#[derive(Clone, Copy, Debug)]
pub struct ArcPoint {
    /// Position in the section base frame.
    pub p: Vector3<f64>,
    /// ∂p/∂σ (columns: s, u_x, u_y).
    pub jac: Matrix3<f64>,
    /// d²p/dt² for σ̈ = 0.
    pub pdd: Vector3<f64>,
}

/// Points of the form p = s κ [λ u_x F1(b), λ u_y F1(b), F2(b)], b = λ² φ².
/// Material point at ξ: κ = λ = ξ, F1 = Cf, F2 = S. CoG: κ = λ = 1, F1 = E, F2 = Cf.
#[inline(always)]
fn arc_point(
    sig: &Vector3<f64>,
    sigd: &Vector3<f64>,
    kappa: f64,
    lambda: f64,
    f1: Fn3,
    f2: Fn3,
) -> ArcPoint {
    let (s, ux, uy) = (sig.x, sig.y, sig.z);
    let (sd, uxd, uyd) = (sigd.x, sigd.y, sigd.z);
    let l2 = 2.0 * lambda * lambda;
    let bx = l2 * ux; // ∂b/∂u_x
    let by = l2 * uy;
    let bd = bx * uxd + by * uyd; // ḃ
    let bdd = l2 * (uxd * uxd + uyd * uyd); // b̈ at σ̈ = 0
    let f1d = f1.d1 * bd;
    let f1dd = f1.d2 * bd * bd + f1.d1 * bdd;
    let f2d = f2.d1 * bd;
    let f2dd = f2.d2 * bd * bd + f2.d1 * bdd;
    let kl = kappa * lambda;
    let skl = s * kl;
    let sk = s * kappa;
    let p = Vector3::new(skl * ux * f1.v, skl * uy * f1.v, sk * f2.v);
    let jac = Matrix3::new(
        kl * ux * f1.v,
        skl * (f1.v + ux * f1.d1 * bx),
        skl * ux * f1.d1 * by,
        kl * uy * f1.v,
        skl * uy * f1.d1 * bx,
        skl * (f1.v + uy * f1.d1 * by),
        kappa * f2.v,
        sk * f2.d1 * bx,
        sk * f2.d1 * by,
    );
    let pdd = Vector3::new(
        kl * (2.0 * (sd * uxd * f1.v + sd * ux * f1d + s * uxd * f1d) + s * ux * f1dd),
        kl * (2.0 * (sd * uyd * f1.v + sd * uy * f1d + s * uyd * f1d) + s * uy * f1dd),
        kappa * (2.0 * sd * f2d + s * f2dd),
    );
    ArcPoint { p, jac, pdd }
}

/// Material point at arc parameter ξ ∈ [0, 1].
#[inline(always)]
pub fn material_point(sig: &Vector3<f64>, sigd: &Vector3<f64>, xi: f64) -> ArcPoint {
    let (s, cf) = s_cf(xi * xi * (sig.y * sig.y + sig.z * sig.z));
    arc_point(sig, sigd, xi, xi, cf, s)
}

/// Tip point (ξ = 1), given the family at φ².
#[inline]
pub fn tip_point(sig: &Vector3<f64>, sigd: &Vector3<f64>, fam: &Family) -> ArcPoint {
    arc_point(sig, sigd, 1.0, 1.0, fam.cf, fam.s)
}

/// Centre of gravity p̄ = ∫₀¹ p dξ = s [u_x E, u_y E, Cf] (exact), given the family at φ².
#[inline]
pub fn cog_point(sig: &Vector3<f64>, sigd: &Vector3<f64>, fam: &Family) -> ArcPoint {
    arc_point(sig, sigd, 1.0, 1.0, fam.e, fam.cf)
}

/// Orientation of a section's tip relative to its base, with the angular
/// velocity Jacobian (spatial, in the base frame) and its rate.
#[derive(Clone, Copy, Debug)]
pub struct TipFrame {
    /// R(1) = I + S [ω]× + Cf [ω]×².
    pub rot: Matrix3<f64>,
    /// Angular velocity Jacobian ∂ω_spatial/∂σ̇ = J_l(ω) ∂ω/∂σ (s column is 0).
    pub jw: Matrix3<f64>,
    /// Angular velocity J_l(ω) ω̇.
    pub w: Vector3<f64>,
    /// Angular acceleration at σ̈ = 0: J̇_l(ω) ω̇.
    pub wd: Vector3<f64>,
}

/// Tip frame from σ, σ̇ and the family at φ². Uses the SO(3) left Jacobian
/// J_l(ω) = I + Cf [ω]× + E [ω]×² (Ṙ Rᵀ = [J_l ω̇]×).
#[inline]
pub fn tip_frame(sig: &Vector3<f64>, sigd: &Vector3<f64>, fam: &Family) -> TipFrame {
    let om = Vector3::new(-sig.z, sig.y, 0.0);
    let omd = Vector3::new(-sigd.z, sigd.y, 0.0);
    let k2 = skew_sq_planar(sig.y, sig.z);
    let rot = id_plus(sig.y, sig.z, &k2, fam.s.v, fam.cf.v);
    let jl = id_plus(sig.y, sig.z, &k2, fam.cf.v, fam.e.v);
    // ∂ω/∂σ = [0, e_y, −e_x]
    let jw = Matrix3::from_columns(&[
        Vector3::zeros(),
        jl.column(1).into_owned(),
        -jl.column(0).into_owned(),
    ]);
    let w = jl * omd;
    let bd = 2.0 * (sig.y * sigd.y + sig.z * sigd.z);
    let cfd = fam.cf.d1 * bd;
    let ed = fam.e.d1 * bd;
    let oxo = om.cross(&omd);
    let wd = oxo * cfd + om.cross(&oxo) * ed + omd.cross(&oxo) * fam.e.v;
    TipFrame { rot, jw, w, wd }
}

/// [ω]×² for ω = (−u_y, u_x, 0), entry by entry: the products a generic 3×3
/// product would form, without its multiplications by the zeros of [ω]×
/// (so bit for bit the same).
#[inline(always)]
fn skew_sq_planar(ux: f64, uy: f64) -> Matrix3<f64> {
    let xy = -(ux * uy);
    Matrix3::new(
        -(ux * ux),
        xy,
        0.0,
        xy,
        -(uy * uy),
        0.0,
        0.0,
        0.0,
        -(ux * ux) - uy * uy,
    )
}

/// I + a [ω]× + b [ω]×² for ω = (−u_y, u_x, 0), given [ω]×², entry by entry
/// as the generic matrix sum would round it, without the terms by zeros.
#[inline(always)]
fn id_plus(ux: f64, uy: f64, k2: &Matrix3<f64>, a: f64, b: f64) -> Matrix3<f64> {
    Matrix3::new(
        1.0 + k2[(0, 0)] * b,
        k2[(0, 1)] * b,
        ux * a,
        k2[(1, 0)] * b,
        1.0 + k2[(1, 1)] * b,
        uy * a,
        -ux * a,
        -uy * a,
        1.0 + k2[(2, 2)] * b,
    )
}

/// Position and orientation of the point at ξ in the section base frame.
pub fn section_pose(sig: &Vector3<f64>, xi: f64) -> (Vector3<f64>, Matrix3<f64>) {
    let om = Vector3::new(-sig.z, sig.y, 0.0);
    let f = family(xi * xi * om.norm_squared());
    let k = skew(&om);
    let rot = Matrix3::identity() + k * (xi * f.s.v) + k * k * (xi * xi * f.cf.v);
    let p = arc_point(sig, &Vector3::zeros(), xi, xi, f.cf, f.s).p;
    (p, rot)
}

/// Base-frame origin and rotation of section `i` (0-based) for joint vector q:
/// T_{0→i}(0) = T_{0→i−1}(1) · Z.
pub fn section_base(params: &ArmParams, q: &[f64], i: usize) -> (Vector3<f64>, Matrix3<f64>) {
    let map = sigma_map(params.radius);
    let z = rot_z(params.twist);
    let mut o = Vector3::zeros();
    let mut w = Matrix3::identity();
    for j in 0..i {
        let sig = sigma(
            &Vector3::new(q[3 * j], q[3 * j + 1], q[3 * j + 2]),
            &map,
            params.length,
        );
        let (p, r) = section_pose(&sig, 1.0);
        o += w * p;
        w = w * r * z;
    }
    (o, w)
}

/// Base-frame position of the point at ξ of section `i` (0-based).
pub fn point_position(params: &ArmParams, q: &[f64], i: usize, xi: f64) -> Vector3<f64> {
    let (o, w) = section_base(params, q, i);
    let map = sigma_map(params.radius);
    let sig = sigma(
        &Vector3::new(q[3 * i], q[3 * i + 1], q[3 * i + 2]),
        &map,
        params.length,
    );
    o + w * section_pose(&sig, xi).0
}

/// Tip positions of all sections in the base frame, [x1, y1, z1, x2, ...].
/// `out` must hold 3N values.
pub fn tip_positions(params: &ArmParams, q: &[f64], out: &mut [f64]) {
    let map = sigma_map(params.radius);
    let z = rot_z(params.twist);
    chain_tips(&map, &z, params.length, params.sections, q, out);
}

/// [`tip_positions`] with the σ map and the twist given (the arm keeps them:
/// its tips are read every communication step).
pub fn chain_tips(
    map: &Matrix3<f64>,
    z: &Matrix3<f64>,
    length: f64,
    sections: usize,
    q: &[f64],
    out: &mut [f64],
) {
    let mut o = Vector3::zeros();
    let mut w = Matrix3::identity();
    for i in 0..sections {
        let sig = sigma(
            &Vector3::new(q[3 * i], q[3 * i + 1], q[3 * i + 2]),
            map,
            length,
        );
        let (p, r) = tip_pose(&sig);
        o += w * p;
        w = w * r * z;
        out[3 * i..3 * i + 3].copy_from_slice(o.as_slice());
    }
}

/// [`section_pose`] at the tip (ξ = 1), from the two functions it needs:
/// p = s [u_x Cf, u_y Cf, S], R = I + S [ω]× + Cf [ω]×².
#[inline]
fn tip_pose(sig: &Vector3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    let (ux, uy) = (sig.y, sig.z);
    let (s, cf) = s_cf(ux * ux + uy * uy);
    let k2 = skew_sq_planar(ux, uy);
    let p = Vector3::new(sig.x * ux * cf.v, sig.x * uy * cf.v, sig.x * s.v);
    (p, id_plus(ux, uy, &k2, s.v, cf.v))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tips' shortcut is the general pose at ξ = 1, through the series
    /// (b < 2) and the closed forms (b ≥ 2).
    #[test]
    fn tip_pose_is_section_pose_at_the_tip() {
        for (s, ux, uy) in [
            (0.2, 0.0, 0.0),
            (0.19, 1e-4, -3e-4),
            (0.21, 3.0, -2.0),
            (0.18, -6.0, 4.5),
            (0.22, 12.0, 1.0),
        ] {
            let sig = Vector3::new(s, ux, uy);
            let (p, r) = tip_pose(&sig);
            let (p_ref, r_ref) = section_pose(&sig, 1.0);
            assert!(
                (p - p_ref).norm() < 1e-15,
                "p at {sig:?}: {p:?} vs {p_ref:?}"
            );
            assert!((r - r_ref).norm() < 1e-14, "R at {sig:?}");
        }
    }
}
