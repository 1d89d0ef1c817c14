//! When a basis function's estimated capacity counts, and what it is worth.
//!
//! In-sample, the capacity estimate of a target z is Ĉ = |β̂|²/|z̃|² with
//! β̂ = Qᵀz and z̃ = z − z̄. If z is *independent* of the nodes, T·Ĉ ~ χ²_r
//! (Dambre et al.). Many products are only *uncorrelated* with the nodes:
//! P1(s_k)·P1(s_{k−1})·P1(s_{k−9}) on a body that encodes s_k and s_{k−1}
//! has zero capacity, but its square moves with the nodes, so under the
//! null β̂ spreads as V = Σ_t σ_t² q_t q_tᵀ (σ_t² the target's variance at
//! row t given the nodes) rather than as |z̃|²/T · I, T·Ĉ spreads far wider
//! than χ²_r, and thousands of such terms pass the plain rule.
//!
//! The robust rule keeps the capacity's own statistic |β̂|² and compares it
//! with its null distribution under that heteroscedasticity: a weighted sum
//! of χ²₁ with the eigenvalues of V as weights, matched by a scaled a·χ²_ν
//! with the same mean tr V and variance 2‖V‖²_F (Satterthwaite's two-moment
//! approximation): a = ‖V‖²_F / tr V, ν = (tr V)² / ‖V‖²_F. It is a
//! heteroscedasticity-robust score-type test of β = 0, not a Wald test: a
//! Wald test would weight β̂ by V̂⁻¹ (β̂ᵀV̂⁻¹β̂ against χ²_r) and so rank terms
//! by a statistic that is not their capacity.
//!
//! V is estimated from the null model's residuals, z̃ itself ([`Residuals::Null`]):
//! under the null z̃_t² is an unbiased estimate of σ_t² at every row. The
//! fitted residuals ê = z̃ − Qβ̂ (HC0, [`Residuals::Fitted`], the rule before
//! issue 24) shrink by about (1 − h_t) at a row of leverage h_t, so V came
//! out low exactly where the nodes are extreme (the arm has rows of
//! leverage up to 0.93 at the present rank cut, 1.00 at the old one), and
//! null terms passed at 1.6–2.8× the stated p at p = 10⁻² on an ESN and the
//! arm at A = 1 (9–24× on the arm at A = 6, τ = 0.125 s) and 1.5–7× at
//! 10⁻⁴ (tests/tests/ipc_null.rs). HC3, ê_t²/(1 − h_t)², also held p there,
//! more conservatively; z̃² is exact under the null and needs no residual.
//! Under the alternative z̃² also holds the signal and inflates V by about
//! 1/(1 − C): a little power lost on weak terms, none on strong ones.
//!
//! tr V = Σ_t z̃_t² h_t costs O(T); ‖V‖²_F = E|Vg|² is estimated with
//! [`PROBES`] fixed Rademacher probes g (Hutchinson), Vg = Qᵀ(z̃² ⊙ Qg),
//! computed for a block of terms as one matrix product. A term counts when
//! the plain χ²_r test, the test with the mean corrected (tr V) and the
//! Satterthwaite test all reject.
//!
//! What a counted term is worth ([`Estimate::adjusted`]): Ĉ less its
//! in-sample bias |Qᵀe|²/|z̃|², e the residual of the population fit, whose
//! mean is Σ_t h_t σ_t²(e)/|z̃|². The adjusted R², 1 − (1 − Ĉ)(T − 1)/(T − r − 1),
//! assumes σ_t² is the same on every row; a target whose residual is larger
//! on high-leverage rows carries more bias than that, and summed over the
//! hundreds of counted terms the difference broke the rank bound (an ESN
//! trial at input weight 0.417: C_tot = 100.51 > N = 100 + noise 0.33, of
//! which 1.3 was this bias, mostly in degree 3). The bias is estimated per
//! term with HC2 weights, Σ_t h_t ê_t²/(1 − h_t): unbiased for equal
//! variances (E ê_t² = (1 − h_t)σ²) and leverage-corrected otherwise.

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
    /// Which squared residuals weight V.
    pub residuals: Residuals,
}

/// The squared residuals e_t² that estimate V = Σ_t e_t² q_t q_tᵀ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Residuals {
    /// The null model's residuals, z̃ itself: the rule.
    Null,
    /// The fitted residuals ê = z̃ − Qβ̂ (HC0): the rule before issue 24,
    /// kept so the tests can show the false-positive rate it let through.
    Fitted,
}

/// One evaluated target.
#[derive(Debug, Clone, Copy)]
pub struct Estimate {
    /// In-sample Ĉ = |Qᵀz|²/|z̃|².
    pub raw: f64,
    /// Ĉ less its estimated in-sample bias ([`bias`]), clipped to [0, 1];
    /// NaN until [`Estimate::debiased`] has filled it (only terms that
    /// count or are reported need it).
    pub adjusted: f64,
}

impl Estimate {
    /// Ĉ alone: what the significance tests need.
    pub fn new(raw: f64) -> Estimate {
        Estimate {
            raw,
            adjusted: f64::NAN,
        }
    }

    /// With the bias of target `c` of a block removed (`z` the centred
    /// targets, `beta` = Qᵀz, `norm` = |z̃|²).
    pub fn debiased(
        self,
        basis: &Basis,
        z: &DMatrix<f64>,
        beta: &DMatrix<f64>,
        c: usize,
        norm: f64,
    ) -> Estimate {
        let adjusted = if norm > 0.0 {
            (self.raw - bias(basis, z, beta, c) / norm).clamp(0.0, 1.0)
        } else {
            0.0
        };
        Estimate { adjusted, ..self }
    }
}

/// The HC2 estimate of E|Qᵀe|² for target `c` of a block: Σ_t h_t ê_t²/(1 − h_t)
/// with ê = z − Qβ̂ (see the module docs).
pub fn bias(basis: &Basis, z: &DMatrix<f64>, beta: &DMatrix<f64>, c: usize) -> f64 {
    let fitted = &basis.q * beta.column(c);
    z.column(c)
        .iter()
        .zip(fitted.iter())
        .zip(&basis.leverage)
        .map(|((z, f), h)| {
            let e = z - f;
            h * e * e / (1.0 - h).max(f64::EPSILON)
        })
        .sum()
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
            residuals: Residuals::Null,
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
        // The candidates' squared residuals (module docs: why z̃ itself).
        let zc = z.select_columns(&plain);
        let bc = beta.select_columns(&plain);
        let mut e2 = match self.residuals {
            Residuals::Null => zc,
            Residuals::Fitted => zc - &basis.q * &bc,
        };
        e2.apply(|v| *v = *v * *v);
        let leverage = nalgebra::DVector::from_column_slice(&basis.leverage);
        let mut probe_cols = Vec::new();
        let mut stats = Vec::new();
        for (i, &c) in plain.iter().enumerate() {
            let beta_sq = bc.column(i).norm_squared();
            let trace = e2.column(i).dot(&leverage);
            // A residual of zero (only possible for `Fitted`): the nodes hold
            // the target exactly.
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
