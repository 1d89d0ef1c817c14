//! What the integrator and the hold lift need of a body: M(q) q̈ = g(q, q̇)
//! and the diagonal stiff linear part the W-method's iteration matrix uses.
//! A module of its own so that both depend on it and not on each other.

use crate::linalg::{Mat, Vect};

/// A second-order system M(q) q̈ = g(q, q̇) with a known stiff linear part.
pub trait SecondOrderSystem {
    /// Number of coordinates (≤ MAX_DOF).
    fn dim(&self) -> usize;
    /// Mass matrix (full) and right-hand side g(q, v).
    fn eval(&mut self, q: &Vect, v: &Vect, mass: &mut Mat, rhs: &mut Vect);
    /// Diagonal damping of the stiff linear part (D).
    fn damping(&self, out: &mut Vect);
    /// Diagonal stiffness of the stiff linear part at q (K_n).
    fn stiffness(&self, q: &Vect, out: &mut Vect);
    /// The mass that normalizes the error norm: with M = Σ μ JᵀJ, eᵀ M e / m
    /// is the mean squared displacement (or velocity) of the system's mass
    /// an error e of the coordinates causes, when m is the total mass.
    fn reference_mass(&self) -> f64 {
        1.0
    }
}
