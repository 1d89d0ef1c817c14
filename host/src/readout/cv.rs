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
const FOLD_CONSTANT_VARIANCE: f64 = 1e-12;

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

/// Cross-validation error per (λ, target), split so the λ choice is immune
/// to cancellation in the λ-independent part.
pub(crate) struct CvErrors {
    /// λ-dependent part of the pooled validation SSE, grid × targets.
    pub(crate) penalized: DMatrix<f64>,
    /// λ-independent part of the pooled validation SSE, per target.
    pub(crate) baseline: DVector<f64>,
}

impl CvErrors {
    /// Mean squared validation error per (λ, target) over `rows` rows.
    pub(crate) fn mse(&self, rows: usize) -> DMatrix<f64> {
        let mut mse = self.penalized.clone();
        for (mut column, &base) in mse.column_iter_mut().zip(self.baseline.iter()) {
            column.apply(|v| *v = ((*v + base) / rows as f64).max(0.0));
        }
        mse
    }

    /// For each target, the grid λ with the least validation error; exact
    /// ties go to the larger λ (the more regularized model).
    pub(crate) fn best_lambdas(&self, grid: &[f64]) -> Vec<f64> {
        self.penalized
            .column_iter()
            .map(|errors| {
                let mut best = 0;
                for g in 1..grid.len() {
                    let order = errors[g].total_cmp(&errors[best]);
                    if order.is_lt() || (order.is_eq() && grid[g] > grid[best]) {
                        best = g;
                    }
                }
                grid[best]
            })
            .collect()
    }
}

/// Scores every λ in `grid` for every target by cross-validation, holding
/// out each of `blocks` in turn; `total` is the sum of all blocks. The sums
/// must be of the training features already standardized on all training
/// rows and of the centered targets.
pub(crate) fn cross_validate(blocks: &[RowSums], total: &RowSums, grid: &[f64]) -> CvErrors {
    let mut errors = CvErrors {
        penalized: DMatrix::zeros(grid.len(), total.y.len()),
        baseline: DVector::zeros(total.y.len()),
    };
    for validation in blocks {
        score_fold(&total.minus(validation), validation, grid, &mut errors);
    }
    errors
}

/// The widest the λ grid is ever extended to: below 1e-14 (relative to unit
/// feature variance) a ridge fit is least squares to rounding; above 1e6
/// every weight is practically zero.
pub(crate) const LAMBDA_FLOOR: f64 = 1e-14;
pub(crate) const LAMBDA_CEILING: f64 = 1e6;
/// Values added per extension at a grid edge.
const EXTENSION: usize = 5;

/// [`cross_validate`], and while some target's best λ is at an edge of the
/// grid, extend the grid past that edge (same log spacing, [`EXTENSION`]
/// values at a time, within [`LAMBDA_FLOOR`]..[`LAMBDA_CEILING`]) and score
/// the new values too: a choice at the edge may only be the grid's limit.
/// Returns the grid as finally scored, increasing.
pub(crate) fn cross_validate_widening(
    blocks: &[RowSums],
    total: &RowSums,
    mut grid: Vec<f64>,
) -> (Vec<f64>, CvErrors) {
    let mut errors = cross_validate(blocks, total, &grid);
    if grid.len() < 2 {
        return (grid, errors);
    }
    let ratio = grid[1] / grid[0];
    let slack = 1.0 + 1e-9;
    loop {
        let best = errors.best_lambdas(&grid);
        let (low, high) = (grid[0], grid[grid.len() - 1]);
        let below: Vec<f64> = if best.contains(&low) {
            (1..=EXTENSION)
                .rev()
                .map(|i| low / ratio.powi(i as i32))
                .filter(|&l| l * slack >= LAMBDA_FLOOR)
                .collect()
        } else {
            Vec::new()
        };
        let above: Vec<f64> = if best.contains(&high) {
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
        let lower = cross_validate(blocks, total, &below);
        let upper = cross_validate(blocks, total, &above);
        let rows = below.len() + grid.len() + above.len();
        let targets = errors.penalized.ncols();
        let mut penalized = DMatrix::zeros(rows, targets);
        let parts = [&lower.penalized, &errors.penalized, &upper.penalized];
        let mut at = 0;
        for part in parts {
            penalized.rows_mut(at, part.nrows()).copy_from(part);
            at += part.nrows();
        }
        errors.penalized = penalized;
        grid = below.into_iter().chain(grid).chain(above).collect();
    }
}

/// Adds one fold's validation SSE for every λ and target to `errors`.
fn score_fold(train: &RowSums, validation: &RowSums, grid: &[f64], errors: &mut CvErrors) {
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
    let spectral = SpectralGram::new(gram);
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
    for p in 0..e2.len() {
        errors.baseline[p] += e2[p] - target_coords.column(p).norm_squared();
    }
    if kept.is_empty() {
        return; // every fold prediction is the mean: no λ dependence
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
            errors.penalized[(g, p)] += column.norm_squared();
        }
    }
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
            penalized: DMatrix::from_column_slice(3, 2, &[1.0, 1.0, 2.0, 0.5, 0.7, 0.9]),
            baseline: DVector::zeros(2),
        };
        assert_eq!(errors.best_lambdas(&[0.1, 1.0, 10.0]), vec![1.0, 0.1]);
    }
}
