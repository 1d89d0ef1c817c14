//! k-fold cross-validation of the ridge penalty over contiguous blocks of
//! training rows (contiguous because the rows are a time series: shuffled
//! folds would validate on rows adjacent to, and correlated with, training
//! rows).
//!
//! Each block's raw sums (see `moments`) are computed once; a fold's
//! training sums are the total minus its block. Every fold is
//! re-centered and re-scaled with its own training rows, so the intercept
//! stays unpenalized and no validation statistics leak into the fold model.
//! One eigendecomposition of the fold Gram then serves every λ and target,
//! and the validation error is evaluated from cross products without ever
//! forming predictions: SSE(w) = Σe² − 2bᵀw + wᵀHw.

use std::ops::Range;

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use super::moments::RowSums;
use super::spectral::SpectralGram;

/// A fold-train column whose variance is at most this (inputs are already
/// standardized on the full training set, so the unit is that variance) is
/// constant within the fold and left out of the fold model, as constant
/// columns are left out of the final model.
pub(crate) const FOLD_CONSTANT_VARIANCE: f64 = 1e-12;

/// Splits `rows` into `folds` contiguous blocks whose sizes differ by at
/// most one (the first `rows % folds` blocks get the extra row).
pub(crate) fn contiguous_blocks(rows: usize, folds: usize) -> Vec<Range<usize>> {
    let (base, extra) = (rows / folds, rows % folds);
    let mut start = 0;
    (0..folds)
        .map(|b| {
            let len = base + usize::from(b < extra);
            let block = start..start + len;
            start += len;
            block
        })
        .collect()
}

/// One fold's validation SSE per (λ, target), split so the λ choice is
/// immune to cancellation in the λ-independent part.
#[derive(Debug, Clone)]
pub(crate) struct FoldErrors {
    /// λ-dependent part of the fold's validation SSE, grid × targets.
    pub(crate) penalized: DMatrix<f64>,
    /// λ-independent part of the fold's validation SSE, per target.
    pub(crate) baseline: DVector<f64>,
    /// Validation rows of the fold.
    pub(crate) rows: usize,
}

/// Cross-validation errors of every fold, for a grid of λ values.
#[derive(Debug, Clone)]
pub(crate) struct CvErrors {
    pub(crate) folds: Vec<FoldErrors>,
}

impl CvErrors {
    /// λ-dependent part of the pooled validation SSE, grid × targets.
    pub(crate) fn penalized(&self) -> DMatrix<f64> {
        let mut sum = self.folds[0].penalized.clone();
        for fold in &self.folds[1..] {
            sum += &fold.penalized;
        }
        sum
    }

    /// Mean squared validation error per (λ, target) over `rows` rows.
    pub(crate) fn mse(&self, rows: usize) -> DMatrix<f64> {
        let mut mse = self.penalized();
        let mut baseline = self.folds[0].baseline.clone();
        for fold in &self.folds[1..] {
            baseline += &fold.baseline;
        }
        for (mut column, &base) in mse.column_iter_mut().zip(baseline.iter()) {
            column.apply(|v| *v = ((*v + base) / rows as f64).max(0.0));
        }
        mse
    }

    /// The standard error of the pooled validation MSE at grid index `g`
    /// for target `p`: the spread of the folds' own MSEs over √folds.
    fn standard_error(&self, g: usize, p: usize) -> f64 {
        let k = self.folds.len() as f64;
        let fold_mse: Vec<f64> = self
            .folds
            .iter()
            .map(|f| (f.penalized[(g, p)] + f.baseline[p]) / f.rows as f64)
            .collect();
        let mean = fold_mse.iter().sum::<f64>() / k;
        let var = fold_mse
            .iter()
            .map(|m| (m - mean) * (m - mean))
            .sum::<f64>()
            / (k - 1.0);
        (var / k).sqrt()
    }

    /// For each target, the grid λ that `rule` picks; exact ties go to the
    /// larger λ (the more regularized model).
    pub(crate) fn best_lambdas(&self, grid: &[f64], rule: CvRule) -> Vec<f64> {
        let pooled = self.penalized();
        let rows: usize = self.folds.iter().map(|f| f.rows).sum();
        pooled
            .column_iter()
            .enumerate()
            .map(|(p, errors)| {
                let mut best = 0;
                for g in 1..grid.len() {
                    let order = errors[g].total_cmp(&errors[best]);
                    if order.is_lt() || (order.is_eq() && grid[g] > grid[best]) {
                        best = g;
                    }
                }
                if rule == CvRule::OneStandardError && self.folds.len() > 1 {
                    // Compared on the λ-dependent part alone, so rounding in
                    // the λ-independent part cannot move the choice.
                    let slack = rows as f64 * self.standard_error(best, p);
                    let limit = errors[best] + slack;
                    let mut chosen = best;
                    for g in 0..grid.len() {
                        if grid[g] > grid[chosen] && errors[g] <= limit {
                            chosen = g;
                        }
                    }
                    best = chosen;
                }
                grid[best]
            })
            .collect()
    }

    /// The grid values of `below`, then `self`, then `above` (same folds).
    fn joined(below: Self, middle: Self, above: Self) -> Self {
        let folds = middle
            .folds
            .into_iter()
            .zip(below.folds)
            .zip(above.folds)
            .map(|((m, b), a)| {
                let rows = b.penalized.nrows() + m.penalized.nrows() + a.penalized.nrows();
                let mut penalized = DMatrix::zeros(rows, m.penalized.ncols());
                let mut at = 0;
                for part in [&b.penalized, &m.penalized, &a.penalized] {
                    penalized.rows_mut(at, part.nrows()).copy_from(part);
                    at += part.nrows();
                }
                FoldErrors {
                    penalized,
                    baseline: m.baseline,
                    rows: m.rows,
                }
            })
            .collect();
        Self { folds }
    }
}

/// How cross-validation turns validation errors into a λ (see
/// docs/architecture.md, "The readout").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CvRule {
    /// The λ with the least pooled validation error.
    #[default]
    Minimum,
    /// The largest λ whose pooled validation error is within one standard
    /// error (over folds) of the least.
    OneStandardError,
}

/// Scores every λ in `grid` for every target by cross-validation, holding
/// out each of `blocks` in turn; `total` is the sum of all blocks. The sums
/// must be of the training features already standardized on all training
/// rows and of the centered targets. `cut` is the eigenvalue (of a fold's
/// standardized Gram) below which a direction is dropped.
pub(crate) fn cross_validate(
    blocks: &[RowSums],
    total: &RowSums,
    grid: &[f64],
    cut: f64,
) -> CvErrors {
    CvErrors {
        folds: blocks
            .iter()
            .map(|validation| score_fold(&total.minus(validation), validation, grid, cut))
            .collect(),
    }
}

/// The largest the λ grid is ever extended to: above 1e6 (relative to unit
/// feature variance) every weight is practically zero.
pub(crate) const LAMBDA_CEILING: f64 = 1e6;
/// Values added per extension at a grid edge.
const EXTENSION: usize = 5;

/// Scores `grid` with `score`, and while some target's best λ is at an
/// edge of the grid, extends the grid past that edge (same log spacing,
/// [`EXTENSION`] values at a time, within `floor`..[`LAMBDA_CEILING`]) and
/// scores the new values too: a choice at the edge may only be the grid's
/// limit. Returns the grid as finally scored, increasing.
pub(crate) fn cross_validate_widening(
    score: &dyn Fn(&[f64]) -> CvErrors,
    mut grid: Vec<f64>,
    floor: f64,
    rule: CvRule,
) -> (Vec<f64>, CvErrors) {
    let mut errors = score(&grid);
    if grid.len() < 2 {
        return (grid, errors);
    }
    let ratio = grid[1] / grid[0];
    let slack = 1.0 + 1e-9;
    loop {
        let best = errors.best_lambdas(&grid, CvRule::Minimum);
        let chosen = errors.best_lambdas(&grid, rule);
        let (low, high) = (grid[0], grid[grid.len() - 1]);
        let below: Vec<f64> = if best.contains(&low) {
            (1..=EXTENSION)
                .rev()
                .map(|i| low / ratio.powi(i as i32))
                .filter(|&l| l * slack >= floor)
                .collect()
        } else {
            Vec::new()
        };
        let above: Vec<f64> = if best.contains(&high) || chosen.contains(&high) {
            (1..=EXTENSION)
                .map(|i| high * ratio.powi(i as i32))
                .filter(|&l| l <= LAMBDA_CEILING * slack)
                .collect()
        } else {
            Vec::new()
        };
        if below.is_empty() && above.is_empty() {
            return (grid, errors);
        }
        errors = CvErrors::joined(score(&below), errors, score(&above));
        grid = below.into_iter().chain(grid).chain(above).collect();
    }
}

/// Adds one fold's validation SSE for every λ and target to `errors`.
fn score_fold(train: &RowSums, validation: &RowSums, grid: &[f64], cut: f64) -> FoldErrors {
    let n = train.rows as f64;
    let mean_z = &train.z / n;
    let mean_y = &train.y / n;

    // Fold model: ridge on fold-standardized features, fold-centered targets.
    let centered_zz = &train.zz - &train.z * mean_z.transpose();
    let centered_zy = &train.zy - &train.z * mean_y.transpose();
    let inv_scale = DVector::from_fn(centered_zz.nrows(), |j, _| {
        let variance = centered_zz[(j, j)] / n;
        if variance > FOLD_CONSTANT_VARIANCE {
            1.0 / variance.sqrt()
        } else {
            0.0 // drops the column from this fold's model
        }
    });
    let gram = scale_both(centered_zz, &inv_scale) / n;
    let cross = scale_rows(centered_zy, &inv_scale) / n;
    let spectral = SpectralGram::new(gram, cut);
    let rotated = spectral.rotate(&cross);

    // Validation rows in the fold's coordinates: a = S(z − m_z), e = y − m_y.
    // H = Σ aaᵀ, B = Σ aeᵀ, Σe², all expanded from the block's raw sums.
    let nv = validation.rows as f64;
    let h =
        &validation.zz - &validation.z * mean_z.transpose() - &mean_z * validation.z.transpose()
            + &mean_z * mean_z.transpose() * nv;
    let h = scale_both(h, &inv_scale);
    let b =
        &validation.zy - &validation.z * mean_y.transpose() - &mean_z * validation.y.transpose()
            + &mean_z * mean_y.transpose() * nv;
    let b = scale_rows(b, &inv_scale);
    let e2 = DVector::from_fn(mean_y.len(), |p, _| {
        validation.yy[p] - 2.0 * mean_y[p] * validation.y[p] + nv * mean_y[p] * mean_y[p]
    });

    // With H = U Σ Uᵀ (zero modes dropped: B lies in H's range),
    // SSE(w) = Σe² − |Σ^{-1/2}Uᵀb|² + |Σ^{1/2}Uᵀw − Σ^{-1/2}Uᵀb|².
    // Only the last term depends on λ, and it is a sum of squares, so the
    // λ choice is not swamped by rounding in the first two.
    let h_eigen = SymmetricEigen::new(h);
    let largest = h_eigen.eigenvalues.iter().copied().fold(0.0, f64::max);
    let cutoff = largest * h_eigen.eigenvalues.len() as f64 * f64::EPSILON;
    let kept: Vec<usize> = (0..h_eigen.eigenvalues.len())
        .filter(|&k| h_eigen.eigenvalues[k] > cutoff)
        .collect();
    let u = h_eigen.eigenvectors.select_columns(kept.iter());
    let sqrt_sigma = DVector::from_iterator(
        kept.len(),
        kept.iter().map(|&k| h_eigen.eigenvalues[k].sqrt()),
    );
    let ut = u.transpose();
    // Maps the fold's eigenbasis coordinates to whitened validation coordinates.
    let whiten = scale_rows(&ut * spectral.eigenvectors(), &sqrt_sigma);
    let target_coords = scale_rows(&ut * &b, &sqrt_sigma.map(|s| 1.0 / s));
    let mut errors = FoldErrors {
        penalized: DMatrix::zeros(grid.len(), e2.len()),
        baseline: DVector::from_fn(e2.len(), |p, _| {
            e2[p] - target_coords.column(p).norm_squared()
        }),
        rows: validation.rows,
    };
    if kept.is_empty() {
        return errors; // every fold prediction is the mean: no λ dependence
    }
    for (g, &lambda) in grid.iter().enumerate() {
        let mut shrunk = whiten.clone();
        for (mut column, d) in shrunk
            .column_iter_mut()
            .zip(spectral.shrinkage(lambda).iter())
        {
            column *= *d;
        }
        let mut residual = target_coords.clone();
        residual.gemm(1.0, &shrunk, &rotated, -1.0);
        for (p, column) in residual.column_iter().enumerate() {
            errors.penalized[(g, p)] = column.norm_squared();
        }
    }
    errors
}

/// diag(s) · m.
fn scale_rows(mut m: DMatrix<f64>, s: &DVector<f64>) -> DMatrix<f64> {
    for mut column in m.column_iter_mut() {
        column.component_mul_assign(s);
    }
    m
}

/// diag(s) · m · diag(s).
fn scale_both(m: DMatrix<f64>, s: &DVector<f64>) -> DMatrix<f64> {
    let mut m = scale_rows(m, s);
    for (mut column, &sj) in m.column_iter_mut().zip(s.iter()) {
        column *= sj;
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_cover_rows_contiguously_and_evenly() {
        let blocks = contiguous_blocks(11, 3);
        assert_eq!(blocks, vec![0..4, 4..8, 8..11]);
    }

    #[test]
    fn ties_go_to_the_larger_lambda() {
        let errors = CvErrors {
            folds: vec![FoldErrors {
                penalized: DMatrix::from_column_slice(3, 2, &[1.0, 1.0, 2.0, 0.5, 0.7, 0.9]),
                baseline: DVector::zeros(2),
                rows: 10,
            }],
        };
        assert_eq!(
            errors.best_lambdas(&[0.1, 1.0, 10.0], CvRule::Minimum),
            vec![1.0, 0.1]
        );
    }

    #[test]
    fn one_standard_error_rule_takes_the_largest_lambda_within_the_spread() {
        // Two folds of 10 rows, baseline 0: fold MSEs at the minimum (g = 0)
        // are 0.1 and 0.3, so SE = 0.1 and the pooled SSE limit is 4 + 20·0.1.
        let fold = |p: [f64; 3]| FoldErrors {
            penalized: DMatrix::from_column_slice(3, 1, &p),
            baseline: DVector::zeros(1),
            rows: 10,
        };
        let errors = CvErrors {
            folds: vec![fold([1.0, 2.0, 4.0]), fold([3.0, 3.5, 4.5])],
        };
        let grid = [0.1, 1.0, 10.0];
        assert_eq!(errors.best_lambdas(&grid, CvRule::Minimum), vec![0.1]);
        // Pooled: 4.0, 5.5, 8.5; limit 6.0.
        assert_eq!(
            errors.best_lambdas(&grid, CvRule::OneStandardError),
            vec![1.0]
        );
    }
}
