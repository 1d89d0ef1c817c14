//! When a basis function's estimated capacity counts.
//!
//! In-sample, the capacity estimate of a target z is Ĉ = |β̂|²/|z̃|² with
//! β̂ = Qᵀz and z̃ = z − z̄. If z is *independent* of the nodes, T·Ĉ ~ χ²_r
//! (Dambre et al.). Many products are only *uncorrelated* with the nodes:
//! P1(s_k)·P1(s_{k−1})·P1(s_{k−9}) on a body that encodes s_k and s_{k−1}
//! has zero capacity, but its square moves with the nodes, so β̂ spreads as
//! V = Σ_t e_t² q_t q_tᵀ (e the residual; the heteroscedasticity-robust,
//! HC0, covariance) rather than as |z̃|²/T · I, T·Ĉ spreads far wider than
//! χ²_r, and thousands of such terms pass the plain rule.
//!
//! The robust rule asks |β̂|² to be significant against that spread too.
//! Under the null |β̂|² is a weighted sum of χ²₁ with the eigenvalues of V
//! as weights; it is matched by a scaled a·χ²_ν with the same mean tr V and
//! variance 2‖V‖²_F (Satterthwaite): a = ‖V‖²_F / tr V, ν = (tr V)² / ‖V‖²_F.
//! tr V = Σ_t e_t² h_t costs O(T); ‖V‖²_F = E|Vg|² is estimated with
//! [`PROBES`] fixed Rademacher probes g (Hutchinson), Vg = Qᵀ(e² ⊙ Qg),
//! computed for a block of terms as one matrix product. A term counts when
//! the plain χ²_r test, the test with the mean corrected (tr V) and the
//! Satterthwaite test all reject.

use super::chi2::upper_quantile;
use super::nodes::Basis;
use super::spec::Threshold;
use nalgebra::DMatrix;
use physrc_prng::Xoshiro256StarStar;

/// Random probes of ‖V‖²_F per term. The relative error of the estimate is
/// about √(2/(ν·PROBES)), a few % at the effective ν of real nodes.
pub const PROBES: usize = 6;

/// Decides significance for one trial's node basis.
pub struct Tester {
    rule: Threshold,
    /// χ²_r upper quantile at the per-term false-positive rate.
    pub quantile: f64,
    /// Per degree (index n − 1): the surrogate threshold on Ĉ.
    pub surrogate: Vec<f64>,
    /// χ²_ν upper quantiles at ν = 1..=r (index ν − 1), interpolated for
    /// the Satterthwaite ν (a bisection per term would cost more than the test).
    quantiles: Vec<f64>,
    /// Q·G for the fixed probes G (T × PROBES).
    probes: DMatrix<f64>,
    /// Terms that needed the probe step (the expensive one), for the cost report.
    pub probed: usize,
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
    pub fn new(rule: Threshold, basis: &Basis, p_value: f64) -> Tester {
        let mut rng = Xoshiro256StarStar::seed_from_u64(0x05a7_7e27);
        let g = DMatrix::from_fn(basis.rank(), PROBES, |_, _| {
            if rng.next_u64() >> 63 == 0 {
                -1.0
            } else {
                1.0
            }
        });
        Tester {
            rule,
            quantile: upper_quantile(basis.rank().max(1) as f64, p_value),
            surrogate: Vec::new(),
            quantiles: if rule == Threshold::Robust {
                (1..=basis.rank())
                    .map(|k| upper_quantile(k as f64, p_value))
                    .collect()
            } else {
                Vec::new()
            },
            probes: &basis.q * g,
            probed: 0,
        }
    }

    /// Which targets of a block are significant: `z` holds the centred
    /// targets (T × B), `beta` = Qᵀz (r × B), `estimates` their Ĉ, all of
    /// degree `degree`.
    pub fn significant(
        &mut self,
        basis: &Basis,
        z: &DMatrix<f64>,
        beta: &DMatrix<f64>,
        estimates: &[Estimate],
        degree: usize,
    ) -> Vec<bool> {
        let t = basis.rows() as f64;
        if basis.rank() == 0 {
            return vec![false; estimates.len()];
        }
        match self.rule {
            Threshold::Surrogate => {
                let limit = self.surrogate[degree - 1];
                estimates.iter().map(|e| e.raw >= limit).collect()
            }
            Threshold::Chi2 => estimates
                .iter()
                .map(|e| t * e.raw >= self.quantile)
                .collect(),
            Threshold::Robust => self.robust(basis, z, beta, estimates),
        }
    }

    /// The χ²_ν quantile for 1 ≤ ν ≤ r, linear between integer ν.
    fn quantile_at(&self, dof: f64) -> f64 {
        let i = (dof.floor() as usize).clamp(1, self.quantiles.len());
        let lo = self.quantiles[i - 1];
        let hi = self.quantiles.get(i).copied().unwrap_or(lo);
        lo + (dof - i as f64).clamp(0.0, 1.0) * (hi - lo)
    }

    fn robust(
        &mut self,
        basis: &Basis,
        z: &DMatrix<f64>,
        beta: &DMatrix<f64>,
        estimates: &[Estimate],
    ) -> Vec<bool> {
        let (rows, r) = (basis.rows(), basis.rank());
        let mut out = vec![false; estimates.len()];
        let plain: Vec<usize> = (0..estimates.len())
            .filter(|&c| rows as f64 * estimates[c].raw >= self.quantile)
            .collect();
        if plain.is_empty() {
            return out;
        }
        // Residuals of the candidates, one product.
        let zc = z.select_columns(&plain);
        let bc = beta.select_columns(&plain);
        let mut e2 = zc - &basis.q * &bc;
        e2.apply(|v| *v = *v * *v);
        let leverage = nalgebra::DVector::from_column_slice(&basis.leverage);
        let mut probe_cols = Vec::new();
        let mut stats = Vec::new();
        for (i, &c) in plain.iter().enumerate() {
            let beta_sq = bc.column(i).norm_squared();
            let trace = e2.column(i).dot(&leverage);
            // A residual of zero: the nodes hold the target exactly.
            if trace <= 0.0 {
                out[c] = true;
                continue;
            }
            if beta_sq * r as f64 / trace >= self.quantile {
                probe_cols.push(i);
                stats.push((c, beta_sq, trace));
            }
        }
        if probe_cols.is_empty() {
            return out;
        }
        self.probed += probe_cols.len();
        // For each candidate and probe j: e² ⊙ (Q g_j); then Qᵀ of all at once.
        let mut weighted = DMatrix::zeros(rows, probe_cols.len() * PROBES);
        for (k, &i) in probe_cols.iter().enumerate() {
            let e = e2.column(i);
            for j in 0..PROBES {
                let mut col = weighted.column_mut(k * PROBES + j);
                col.copy_from(&self.probes.column(j));
                col.component_mul_assign(&e);
            }
        }
        let vg = basis.q.transpose() * weighted;
        for (k, &(c, beta_sq, trace)) in stats.iter().enumerate() {
            let frob = (0..PROBES)
                .map(|j| vg.column(k * PROBES + j).norm_squared())
                .sum::<f64>()
                / PROBES as f64;
            let scale = frob / trace;
            let dof = (trace * trace / frob).clamp(1.0, r as f64);
            out[c] = beta_sq >= scale * self.quantile_at(dof);
        }
        out
    }
}
