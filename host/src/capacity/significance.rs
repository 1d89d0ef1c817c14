//! When a basis function's estimated capacity counts.
//!
//! In-sample, the capacity estimate of a target z is Ĉ = |β̂|²/|z̃|² with
//! β̂ = Qᵀz and z̃ = z − z̄. If z is *independent* of the nodes, T·Ĉ ~ χ²_r
//! (Dambre et al.). Many products are only *uncorrelated* with the nodes:
//! P1(s_k)·P1(s_{k−1})·P1(s_{k−9}) on a body that encodes s_k and s_{k−1}
//! has zero capacity, but its square moves with the nodes, so the spread of
//! β̂ is V = Σ_t z_t² q_t q_tᵀ rather than |z̃|²/T · I, T·Ĉ spreads far wider
//! than χ²_r, and thousands of such terms pass the plain rule. The robust
//! rule therefore also asks β̂ to be significant against V: first through
//! its trace (O(T), a screen), then through the heteroscedasticity-robust
//! (HC0) Wald statistic β̂ᵀV⁻¹β̂ ~ χ²_r (O(T·r²), only for the few terms
//! that pass the screens). V uses the residuals of the fit, as HC0 does.

use super::nodes::Basis;
use super::spec::Threshold;
use nalgebra::{DMatrix, DVector};

/// Decides significance for one trial's node basis.
pub struct Tester {
    rule: Threshold,
    /// χ²_r upper quantile at the per-term false-positive rate.
    pub quantile: f64,
    /// Per degree (index n − 1): the surrogate threshold on Ĉ.
    pub surrogate: Vec<f64>,
    /// HC0 Wald tests computed (the expensive step), for the cost report.
    pub wald_tests: usize,
}

/// One evaluated target.
#[derive(Debug, Clone, Copy)]
pub struct Estimate {
    /// In-sample Ĉ = |Qᵀz|²/|z̃|².
    pub raw: f64,
    /// Ĉ with the in-sample bias of an unrelated target removed (the
    /// adjusted R²), clipped at 0.
    pub adjusted: f64,
}

impl Estimate {
    pub fn new(raw: f64, rows: usize, rank: usize) -> Estimate {
        let dof = rows as f64 - rank as f64 - 1.0;
        let adjusted = if dof > 0.0 {
            1.0 - (1.0 - raw) * (rows as f64 - 1.0) / dof
        } else {
            0.0
        };
        Estimate {
            raw,
            adjusted: adjusted.clamp(0.0, 1.0),
        }
    }
}

impl Tester {
    pub fn new(rule: Threshold, rank: usize, p_value: f64) -> Tester {
        Tester {
            rule,
            quantile: super::chi2::upper_quantile(rank.max(1) as f64, p_value),
            surrogate: Vec::new(),
            wald_tests: 0,
        }
    }

    /// Is the target `z` (centred), with β̂ = Qᵀz and estimate `e`, of
    /// degree `degree`, significant?
    pub fn significant(
        &mut self,
        basis: &Basis,
        z: &[f64],
        beta: &[f64],
        e: Estimate,
        degree: usize,
    ) -> bool {
        let t = basis.rows() as f64;
        match self.rule {
            Threshold::Surrogate => e.raw >= self.surrogate[degree - 1],
            Threshold::Chi2 => t * e.raw >= self.quantile,
            Threshold::Robust => {
                if t * e.raw < self.quantile {
                    return false;
                }
                let residual = residual(basis, z, beta);
                let beta_sq: f64 = beta.iter().map(|b| b * b).sum();
                let trace: f64 = residual
                    .iter()
                    .zip(&basis.leverage)
                    .map(|(e, h)| e * e * h)
                    .sum();
                let rank = basis.rank() as f64;
                if trace > 0.0 && beta_sq * rank / trace < self.quantile {
                    return false;
                }
                self.wald_tests += 1;
                wald(basis, &residual, beta) >= self.quantile
            }
        }
    }
}

/// z − Qβ̂.
fn residual(basis: &Basis, z: &[f64], beta: &[f64]) -> Vec<f64> {
    let fit = &basis.q * DVector::from_column_slice(beta);
    z.iter().zip(fit.iter()).map(|(z, f)| z - f).collect()
}

/// β̂ᵀ V⁻¹ β̂ with V = Σ_t e_t² q_t q_tᵀ (HC0). A residual of exactly zero
/// (a target the nodes hold exactly) gives +∞.
fn wald(basis: &Basis, residual: &[f64], beta: &[f64]) -> f64 {
    let (rows, r) = basis.q.shape();
    let mut scaled = DMatrix::zeros(rows, r);
    for j in 0..r {
        for (i, e) in residual.iter().enumerate() {
            scaled[(i, j)] = basis.q[(i, j)] * e;
        }
    }
    let mut v = scaled.tr_mul(&scaled);
    let scale = v.trace() / r as f64;
    if !(scale > 0.0 && scale.is_finite()) {
        return f64::INFINITY;
    }
    // A tiny ridge keeps the factorization defined when few residuals are nonzero.
    for j in 0..r {
        v[(j, j)] += 1e-12 * scale;
    }
    let b = DVector::from_column_slice(beta);
    match v.cholesky() {
        Some(c) => b.dot(&c.solve(&b)),
        None => f64::INFINITY,
    }
}
