//! Inertial and gravitational terms of the EOM
//! M(q) q̈ + C(q, q̇) q̇ + D q̇ + G(q) + K(q) = F (docs/architecture.md, "The arm model").
//!
//! How it is computed (one pass base → tip, no per-step allocation):
//! * Each section is described in its own base frame (origin O, rotation W),
//!   in the coordinates σ = (s, u_x, u_y), linear in its PMA lengths.
//! * A change of a proximal coordinate moves everything distal to it rigidly,
//!   so its Jacobian column at any distal point X is a twist: ν + Ω × X.
//!   The twists are built from each section's tip Jacobians as the pass goes.
//! * The mass points of a section (Gauss–Legendre points along the arc for
//!   [`Model::Integral`], the CoG for [`Model::Cog`]) are reduced to a few
//!   section moments (mass, first and second moments, Σ μ J, Σ μ p × J, Σ μ JᵀJ),
//!   from which M = Σ μ JᵀJ follows for all column pairs at once.
//! * Coriolis by Kane's form C q̇ = Σ μ Jᵀ (J̇ q̇): J̇ q̇ is the point acceleration
//!   at q̈ = 0, propagated like in Newton–Euler (frame acceleration, angular
//!   acceleration, centripetal and Coriolis parts, plus the section's own
//!   second derivative along q̇).
//! * Gravity G = ∂V_g/∂q from the exact CoG p̄ (closed form in E, Cf).
//! * M, C q̇, G are finally mapped from σ to the PMA lengths q (dσ = L dq).

use crate::kinematics::{
    chain_tips, cog_point, material_point, rot_z, sigma, sigma_map, tip_frame, tip_point, ArcPoint,
};
use crate::linalg::{Mat, Vect, ZERO_MAT};
use crate::params::{ArmParams, Model, MAX_DOF, MAX_SECTIONS};
use crate::quadrature::GaussLegendre;
use crate::series::family;
use nalgebra::{Matrix3, Vector3};

/// Precomputed model data: everything the evaluation needs except the state.
#[derive(Clone, Debug)]
pub struct Dynamics {
    n: usize,
    model: Model,
    length: f64,
    mass: f64,
    beta: f64,
    gvec: Vector3<f64>,
    map: Matrix3<f64>,
    twist: Matrix3<f64>,
    quad: GaussLegendre,
}

/// Inertial and gravity terms at one state, in PMA-length coordinates.
#[derive(Clone, Debug)]
pub struct Terms {
    /// Mass matrix M(q), both triangles filled.
    pub mass: Mat,
    /// Coriolis/centrifugal generalized force C(q, q̇) q̇.
    pub coriolis: Vect,
    /// Gravity generalized force G(q) = ∂V_g/∂q.
    pub gravity: Vect,
    /// Gravity potential V_g = −Σ m g·p̄_i (J).
    pub v_gravity: f64,
}

impl Terms {
    /// Kinetic energy ½ q̇ᵀ M q̇ (J) with the M of these terms; `qd` holds
    /// the velocities of the coordinates M is evaluated for.
    pub fn kinetic_energy(&self, qd: &[f64]) -> f64 {
        let mut e = 0.0;
        for (i, &vi) in qd.iter().enumerate() {
            for (j, &vj) in qd.iter().enumerate() {
                e += vi * self.mass[i][j] * vj;
            }
        }
        0.5 * e
    }
}

impl Default for Terms {
    fn default() -> Self {
        Self {
            mass: ZERO_MAT,
            coriolis: [0.0; MAX_DOF],
            gravity: [0.0; MAX_DOF],
            v_gravity: 0.0,
        }
    }
}

/// Running sums over the mass points of one section (section base frame).
#[derive(Default)]
struct Moments {
    m: f64,
    h: Vector3<f64>,
    theta: Matrix3<f64>,
    sj: Matrix3<f64>,
    sxj: Matrix3<f64>,
    jj: Matrix3<f64>,
    force: Vector3<f64>,
    moment: Vector3<f64>,
    q_own: Vector3<f64>,
}

/// Motion of a section's base frame, expressed in that frame, at q̈ = 0.
struct FrameMotion {
    omega: Vector3<f64>,
    alpha: Vector3<f64>,
    acc: Vector3<f64>,
}

impl Moments {
    /// Adds a point of mass μ; `sigd` is σ̇ of the section.
    #[inline(always)]
    fn add(&mut self, mu: f64, ap: &ArcPoint, sigd: &Vector3<f64>, fm: Option<&FrameMotion>) {
        let p = ap.p;
        let j = &ap.jac;
        let (c0, c1, c2) = (
            j.column(0).into_owned(),
            j.column(1).into_owned(),
            j.column(2).into_owned(),
        );
        // The first section's base frame does not move: its points
        // accelerate by their own motion only (the sum below would add zeros).
        let a = match fm {
            Some(fm) => {
                let pd = c0 * sigd.x + c1 * sigd.y + c2 * sigd.z;
                fm.acc
                    + fm.alpha.cross(&p)
                    + fm.omega.cross(&(fm.omega.cross(&p) + pd * 2.0))
                    + ap.pdd
            }
            None => ap.pdd,
        };
        let f = a * mu;
        let mp = p * mu;
        self.m += mu;
        self.h += mp;
        // Θ = Σ μ p pᵀ (symmetric; the lower triangle is filled at the end).
        self.theta[(0, 0)] += mp.x * p.x;
        self.theta[(0, 1)] += mp.x * p.y;
        self.theta[(0, 2)] += mp.x * p.z;
        self.theta[(1, 1)] += mp.y * p.y;
        self.theta[(1, 2)] += mp.y * p.z;
        self.theta[(2, 2)] += mp.z * p.z;
        let (m0, m1, m2) = (c0 * mu, c1 * mu, c2 * mu);
        self.sj += Matrix3::from_columns(&[m0, m1, m2]);
        self.sxj += Matrix3::from_columns(&[p.cross(&m0), p.cross(&m1), p.cross(&m2)]);
        // Σ μ JᵀJ (symmetric; upper triangle).
        self.jj[(0, 0)] += c0.dot(&m0);
        self.jj[(0, 1)] += c0.dot(&m1);
        self.jj[(0, 2)] += c0.dot(&m2);
        self.jj[(1, 1)] += c1.dot(&m1);
        self.jj[(1, 2)] += c1.dot(&m2);
        self.jj[(2, 2)] += c2.dot(&m2);
        self.force += f;
        self.moment += p.cross(&f);
        self.q_own += Vector3::new(c0.dot(&f), c1.dot(&f), c2.dot(&f));
    }

    /// Fills the lower triangles of the symmetric sums.
    #[inline(always)]
    fn symmetrize(&mut self) {
        for (r, c) in [(1, 0), (2, 0), (2, 1)] {
            self.theta[(r, c)] = self.theta[(c, r)];
            self.jj[(r, c)] = self.jj[(c, r)];
        }
    }
}

impl Dynamics {
    /// Model data for validated parameters.
    pub fn new(p: &ArmParams, model: Model) -> Self {
        Self {
            n: p.sections,
            model,
            length: p.length,
            mass: p.mass,
            beta: p.cog_beta,
            gvec: Vector3::new(0.0, 0.0, p.gravity),
            map: sigma_map(p.radius),
            twist: rot_z(p.twist),
            quad: GaussLegendre::new(p.quad_order),
        }
    }

    /// Tip positions of all sections (see [`crate::kinematics::tip_positions`]).
    pub fn tip_positions(&self, q: &[f64], out: &mut [f64]) {
        chain_tips(&self.map, &self.twist, self.length, self.n, q, out);
    }

    /// Number of joint variables 3N.
    pub fn dof(&self) -> usize {
        3 * self.n
    }

    /// The model this evaluates.
    pub fn model(&self) -> Model {
        self.model
    }

    /// M(q), C(q, q̇) q̇, G(q) and V_g(q) into `out` (q, q̇ of length ≥ 3N).
    pub fn eval(&self, q: &[f64], qd: &[f64], out: &mut Terms) {
        self.eval_into(
            q,
            qd,
            &mut out.mass,
            &mut out.coriolis,
            &mut out.gravity,
            &mut out.v_gravity,
        );
    }

    /// Convenience: a fresh [`Terms`] at (q, q̇).
    pub fn terms(&self, q: &[f64], qd: &[f64]) -> Terms {
        let mut t = Terms::default();
        self.eval(q, qd, &mut t);
        t
    }

    /// Kinetic energy ½ q̇ᵀ M(q) q̇ (J).
    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        self.terms(q, qd).kinetic_energy(&qd[..self.dof()])
    }

    /// A Z for the twist Z about z, column by column: the products and sums of
    /// the generic product in its order, none by Z's zeros.
    #[inline(always)]
    fn times_twist(&self, a: &Matrix3<f64>) -> Matrix3<f64> {
        let z = &self.twist;
        let (a0, a1) = (a.column(0), a.column(1));
        Matrix3::from_columns(&[
            a0 * z[(0, 0)] + a1 * z[(1, 0)],
            a0 * z[(0, 1)] + a1 * z[(1, 1)],
            a.column(2).into_owned(),
        ])
    }

    /// Lᵀ v for the σ map L, whose row 0 is constant, row 1 has equal last two
    /// entries and L[2][0] = 0 (see `sigma_map`): the products and sums of the
    /// generic product in its order, the repeated ones once and none by the zero.
    #[inline(always)]
    fn map_t(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let l = &self.map;
        let shared = l[(0, 1)] * v.x + l[(1, 1)] * v.y;
        Vector3::new(
            l[(0, 0)] * v.x + l[(1, 0)] * v.y,
            shared + l[(2, 1)] * v.z,
            shared + l[(2, 2)] * v.z,
        )
    }

    /// Lᵀ B L with the structure of L used as in [`Self::map_t`].
    #[inline(always)]
    fn sandwich(&self, b: &Matrix3<f64>) -> Matrix3<f64> {
        let l = &self.map;
        // (Lᵀ B) L, associated like the generic expression `lt * b * map`.
        let x = Matrix3::from_columns(&[
            self.map_t(&b.column(0).into_owned()),
            self.map_t(&b.column(1).into_owned()),
            self.map_t(&b.column(2).into_owned()),
        ]);
        let (x0, x1, x2) = (x.column(0), x.column(1), x.column(2));
        let shared = x0 * l[(0, 1)] + x1 * l[(1, 1)];
        Matrix3::from_columns(&[
            x0 * l[(0, 0)] + x1 * l[(1, 0)],
            shared + x2 * l[(2, 1)],
            shared + x2 * l[(2, 2)],
        ])
    }

    /// The evaluation proper; see the module comment.
    #[inline]
    pub fn eval_into(
        &self,
        q: &[f64],
        qd: &[f64],
        mass: &mut Mat,
        coriolis: &mut Vect,
        gravity: &mut Vect,
        v_gravity: &mut f64,
    ) {
        // One copy per section count, so that every loop over sections and
        // proximal coordinates has a trip count the compiler knows.
        match self.n {
            1 => self.eval_sections::<1>(q, qd, mass, coriolis, gravity, v_gravity),
            2 => self.eval_sections::<2>(q, qd, mass, coriolis, gravity, v_gravity),
            3 => self.eval_sections::<3>(q, qd, mass, coriolis, gravity, v_gravity),
            _ => self.eval_sections::<MAX_SECTIONS>(q, qd, mass, coriolis, gravity, v_gravity),
        }
    }

    /// [`Self::eval_into`] for `S` = N sections.
    #[inline(always)]
    fn eval_sections<const S: usize>(
        &self,
        q: &[f64],
        qd: &[f64],
        mass: &mut Mat,
        coriolis: &mut Vect,
        gravity: &mut Vect,
        v_gravity: &mut f64,
    ) {
        debug_assert_eq!(S, self.n);
        let n = S;
        let zero = Vector3::zeros();
        // Global twists (about the base origin) of every σ coordinate seen so far.
        let mut nu = [zero; MAX_DOF];
        let mut om = [zero; MAX_DOF];
        // The same twists in the current section's frame.
        let mut nul = [zero; MAX_DOF];
        let mut oml = [zero; MAX_DOF];
        // M_σ is summed in `mass` itself (upper triangle) and mapped to M_q
        // block by block in place at the end: no zeroed 12×12 scratch (its
        // memset was ~1 % of the arm's time).
        for row in mass.iter_mut().take(3 * n) {
            // Whole rows: a fixed length the compiler zeroes with a few stores.
            *row = [0.0; MAX_DOF];
        }
        let ms = &mut *mass;
        let mut qs = [0.0; MAX_DOF];
        let mut gs = [0.0; MAX_DOF];
        let mut vg = 0.0;

        let mut w = Matrix3::identity();
        let mut o = zero;
        let mut omega = zero;
        let mut alpha = zero;
        let mut acc = zero;

        for i in 0..n {
            let bi = 3 * i;
            let l = Vector3::new(q[bi], q[bi + 1], q[bi + 2]);
            let ld = Vector3::new(qd[bi], qd[bi + 1], qd[bi + 2]);
            let sig = sigma(&l, &self.map, self.length);
            let sigd = self.map * ld;
            let fam = family(sig.y * sig.y + sig.z * sig.z);

            let wt = w.transpose();
            for c in 0..bi {
                nul[c] = wt * (nu[c] + om[c].cross(&o));
                oml[c] = wt * om[c];
            }
            let fm = FrameMotion {
                omega: wt * omega,
                alpha: wt * alpha,
                acc: wt * acc,
            };
            let g_l = wt * self.gvec;
            let moving = (i > 0).then_some(&fm);

            let cog = cog_point(&sig, &sigd, &fam);
            let mut mo = Moments::default();
            match self.model {
                Model::Integral => {
                    for g in 0..self.quad.n {
                        let ap = material_point(&sig, &sigd, self.quad.nodes[g]);
                        mo.add(self.mass * self.quad.weights[g], &ap, &sigd, moving);
                    }
                }
                Model::Cog => {
                    mo.add(self.mass, &cog, &sigd, moving);
                    // β scales the section's own (relative) inertia: an extra
                    // particle of mass (β−1)m at p̄ in a frame fixed to the base
                    // of the section, so M and C stay consistent (energy conserved).
                    let extra = (self.beta - 1.0) * self.mass;
                    if extra != 0.0 {
                        mo.symmetrize();
                        mo.jj += cog.jac.transpose() * cog.jac * extra;
                        mo.q_own += cog.jac.transpose() * cog.pdd * extra;
                    }
                }
            }
            mo.symmetrize();

            // Own-own block (full 3×3).
            for a in 0..3 {
                for b in 0..3 {
                    ms[bi + a][bi + b] += mo.jj[(a, b)];
                }
                qs[bi + a] += mo.q_own[a];
            }
            // Own-proximal and proximal-proximal blocks (upper triangle).
            let jrot = Matrix3::identity() * mo.theta.trace() - mo.theta;
            let fgrav = g_l * (-self.mass);
            let cog_moment = cog.p.cross(&fgrav);
            for c in 0..bi {
                let (nc, oc) = (nul[c], oml[c]);
                for a in 0..3 {
                    ms[c][bi + a] += nc.dot(&mo.sj.column(a)) + oc.dot(&mo.sxj.column(a));
                }
                let lin = nc * mo.m - mo.h.cross(&oc);
                let ang = mo.h.cross(&nc) + jrot * oc;
                for c2 in c..bi {
                    ms[c][c2] += nul[c2].dot(&lin) + oml[c2].dot(&ang);
                }
                qs[c] += nc.dot(&mo.force) + oc.dot(&mo.moment);
                gs[c] += nc.dot(&fgrav) + oc.dot(&cog_moment);
            }
            let g_own = cog.jac.transpose() * fgrav;
            for a in 0..3 {
                gs[bi + a] += g_own[a];
            }
            vg -= self.mass * self.gvec.dot(&(o + w * cog.p));

            // Tip of this section: chain frame, motion and twists.
            let tp = tip_point(&sig, &sigd, &fam);
            let tf = tip_frame(&sig, &sigd, &fam);
            let wp = w * tp.p;
            let wpd = w * (tp.jac * sigd);
            let ww = w * tf.w;
            acc += alpha.cross(&wp)
                + omega.cross(&omega.cross(&wp))
                + omega.cross(&wpd) * 2.0
                + w * tp.pdd;
            alpha += omega.cross(&ww) + w * tf.wd;
            omega += ww;
            let o_tip = o + wp;
            for a in 0..3 {
                let oa = w * tf.jw.column(a);
                om[bi + a] = oa;
                nu[bi + a] = w * tp.jac.column(a) - oa.cross(&o_tip);
            }
            o = o_tip;
            w = self.times_twist(&(w * tf.rot));
        }

        // Map σ → q: M_q = Lᵀ M_σ L block by block, Q_q = Lᵀ Q_σ.
        for bi in 0..n {
            for bj in bi..n {
                let mut blk = Matrix3::zeros();
                for a in 0..3 {
                    for b in 0..3 {
                        // The upper triangle of M_σ holds all contributions.
                        let (r, c) = (3 * bi + a, 3 * bj + b);
                        blk[(a, b)] = mass[r.min(c)][r.max(c)];
                    }
                }
                let mq = self.sandwich(&blk);
                for a in 0..3 {
                    for b in 0..3 {
                        mass[3 * bi + a][3 * bj + b] = mq[(a, b)];
                        mass[3 * bj + b][3 * bi + a] = mq[(a, b)];
                    }
                }
            }
            let qv = self.map_t(&Vector3::new(qs[3 * bi], qs[3 * bi + 1], qs[3 * bi + 2]));
            let gv = self.map_t(&Vector3::new(gs[3 * bi], gs[3 * bi + 1], gs[3 * bi + 2]));
            for a in 0..3 {
                coriolis[3 * bi + a] = qv[a];
                gravity[3 * bi + a] = gv[a];
            }
        }
        *v_gravity = vg;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn structured_products_are_the_generic_ones_bit_for_bit() {
        let d = Dynamics::new(&ArmParams::default(), Model::Integral);
        let lt = d.map.transpose();
        for k in 0..50 {
            let f = |i: usize| ((k * 9 + i) as f64 * 0.7311).sin() * 10f64.powi((i % 5) as i32 - 2);
            let b = Matrix3::from_fn(|r, c| f(3 * r + c));
            let v = Vector3::new(f(1), f(4), f(7));
            assert_eq!(d.sandwich(&b), lt * b * d.map, "block {k}");
            assert_eq!(d.map_t(&v), lt * v, "vector {k}");
            assert_eq!(d.times_twist(&b), b * d.twist, "twist {k}");
        }
    }
}
