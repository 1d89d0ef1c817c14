//! The second ridge solver: a thin SVD of the standardized training rows
//! themselves instead of an eigendecomposition of their Gram matrix, and
//! cross-validation by explicit fold refits and predictions instead of
//! expanded cross products. Slower (every fold touches its rows again),
//! but it shares no arithmetic with the Gram path beyond the
//! standardization, so agreement between the two says the readout's
//! answer does not depend on the linear-algebra path (readout tests).
//!
//! With Z = U S Vᵀ (n rows), the Gram's eigenvalues are e_k = s_k²/n and
//! the ridge weights are w = V diag(s_k / (s_k² + nλ)) Uᵀ y. Directions
//! with e_k at or below the same cut as the Gram path are dropped.

use std::ops::Range;

use nalgebra::{DMatrix, DVector};

use super::cv::{CvErrors, FoldErrors};

/// Thin SVD of a standardized, centered training matrix.
pub(crate) struct SvdFit {
    /// Uᵀ restricted to kept directions (kept × rows).
    ut: DMatrix<f64>,
    /// V restricted to kept directions (features × kept).
    v: DMatrix<f64>,
    singular: DVector<f64>,
    rows: usize,
}

impl SvdFit {
    /// Factorizes `z` (rows × features), dropping directions whose Gram
    /// eigenvalue s²/rows is at or below `cut` or at the rounding level.
    pub(crate) fn new(z: DMatrix<f64>, cut: f64) -> Self {
        let rows = z.nrows();
        let svd = z.svd(true, true);
        let largest = svd.singular_values.iter().copied().fold(0.0, f64::max);
        let rounding = largest * (rows.max(svd.singular_values.len()) as f64) * f64::EPSILON;
        let kept: Vec<usize> = (0..svd.singular_values.len())
            .filter(|&k| {
                let s = svd.singular_values[k];
                s > rounding && s * s / rows as f64 > cut
            })
            .collect();
        let u = svd.u.expect("SVD computed with U");
        let v_t = svd.v_t.expect("SVD computed with Vᵀ");
        Self {
            ut: u.select_columns(kept.iter()).transpose(),
            v: v_t.select_rows(kept.iter()).transpose(),
            singular: DVector::from_iterator(
                kept.len(),
                kept.iter().map(|&k| svd.singular_values[k]),
            ),
            rows,
        }
    }

    /// Uᵀ y for every column of `y`: the targets in the left singular basis.
    pub(crate) fn rotate(&self, y: &DMatrix<f64>) -> DMatrix<f64> {
        &self.ut * y
    }

    /// Weights (features × targets) for targets already rotated by
    /// [`Self::rotate`], with penalty `lambdas[p]` for target p.
    pub(crate) fn solve(&self, rotated: &DMatrix<f64>, lambdas: &[f64]) -> DMatrix<f64> {
        let mut scaled = rotated.clone();
        for (mut column, &lambda) in scaled.column_iter_mut().zip(lambdas) {
            column.component_mul_assign(&self.filter(lambda));
        }
        &self.v * scaled
    }

    /// s_k / (s_k² + nλ) per kept direction.
    fn filter(&self, lambda: f64) -> DVector<f64> {
        let n = self.rows as f64;
        self.singular.map(|s| s / (s * s + n * lambda))
    }
}

/// Cross-validation by refitting each fold: the fold's training rows are
/// re-centered and re-scaled with their own statistics (as in the Gram
/// path), factorized, and each λ's predictions of the held-out block are
/// scored directly. The whole SSE is reported as λ-dependent.
pub(crate) fn cross_validate(
    z: &DMatrix<f64>,
    y: &DMatrix<f64>,
    blocks: &[Range<usize>],
    grid: &[f64],
    cut: f64,
    fold_constant_variance: f64,
) -> CvErrors {
    let folds = blocks
        .iter()
        .map(|block| {
            let train: Vec<usize> = (0..z.nrows()).filter(|k| !block.contains(k)).collect();
            let zt = z.select_rows(train.iter());
            let yt = y.select_rows(train.iter());
            let n = train.len() as f64;
            let mean_z = zt.row_mean();
            let mean_y = yt.row_mean();
            let scale: Vec<f64> = (0..zt.ncols())
                .map(|j| {
                    let m = mean_z[j];
                    let var = zt.column(j).iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n;
                    if var > fold_constant_variance {
                        1.0 / var.sqrt()
                    } else {
                        0.0
                    }
                })
                .collect();
            let standardize = |m: &DMatrix<f64>| {
                DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| {
                    (m[(i, j)] - mean_z[j]) * scale[j]
                })
            };
            let center = |m: &DMatrix<f64>| {
                DMatrix::from_fn(m.nrows(), m.ncols(), |i, p| m[(i, p)] - mean_y[p])
            };
            let fit = SvdFit::new(standardize(&zt), cut);
            let rotated = fit.rotate(&center(&yt));
            let zv = standardize(&z.rows(block.start, block.len()).into_owned());
            let yv = center(&y.rows(block.start, block.len()).into_owned());
            let projected = &zv * &fit.v;
            let mut penalized = DMatrix::zeros(grid.len(), y.ncols());
            for (g, &lambda) in grid.iter().enumerate() {
                let mut coefficients = rotated.clone();
                let filter = fit.filter(lambda);
                for mut column in coefficients.column_iter_mut() {
                    column.component_mul_assign(&filter);
                }
                let residual = &yv - &projected * coefficients;
                for (p, column) in residual.column_iter().enumerate() {
                    penalized[(g, p)] = column.norm_squared();
                }
            }
            FoldErrors {
                penalized,
                baseline: DVector::zeros(y.ncols()),
                rows: block.len(),
            }
        })
        .collect();
    CvErrors { folds }
}
