//! Per-column standardization learned from the training phase only, so the
//! ridge penalty treats every feature alike and no eval statistics leak in.

use nalgebra::{DMatrix, DVector};

/// Column means and scales learned from training rows; applied unchanged to
/// any later rows (eval phase, baselines).
#[derive(Debug, Clone, PartialEq)]
pub struct Standardizer {
    mean: DVector<f64>,
    scale: DVector<f64>,
    constant: Vec<bool>,
}

impl Standardizer {
    /// Learns each column's mean and population standard deviation (divisor
    /// n) from `x_train` (rows = timesteps).
    ///
    /// A column whose training values are all identical is "constant": its
    /// mean is that value and its scale is 1, so it standardizes to exact
    /// zeros on the training rows and nothing is ever divided by zero.
    ///
    /// # Panics
    /// If `x_train` has no rows.
    pub fn fit(x_train: &DMatrix<f64>) -> Self {
        assert!(x_train.nrows() > 0, "cannot standardize zero rows");
        let n = x_train.nrows() as f64;
        let columns = x_train.ncols();
        let mut mean = DVector::zeros(columns);
        let mut scale = DVector::from_element(columns, 1.0);
        let mut constant = vec![false; columns];
        for (j, column) in x_train.column_iter().enumerate() {
            let first = column[0];
            if column.iter().all(|&v| v == first) {
                // Taking the value itself (not a rounded average) makes the
                // centered training column exactly zero.
                mean[j] = first;
                constant[j] = true;
                continue;
            }
            let m = column.sum() / n;
            // Two-pass variance: no cancellation when |mean| >> std.
            let variance = column.iter().map(|&v| (v - m) * (v - m)).sum::<f64>() / n;
            let std = variance.sqrt();
            mean[j] = m;
            if std > 0.0 && std.is_finite() {
                scale[j] = std;
            }
        }
        Self {
            mean,
            scale,
            constant,
        }
    }

    /// Returns `(x − mean) / scale` column by column, using the training
    /// statistics whatever rows `x` holds.
    ///
    /// # Panics
    /// If `x` does not have as many columns as the training matrix.
    pub fn transform(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        assert_eq!(
            x.ncols(),
            self.n_columns(),
            "standardizer fitted on {} columns, given {}",
            self.n_columns(),
            x.ncols()
        );
        let mut z = x.clone();
        for (j, mut column) in z.column_iter_mut().enumerate() {
            let (m, s) = (self.mean[j], self.scale[j]);
            column.apply(|v| *v = (*v - m) / s);
        }
        z
    }

    /// Training mean of each column.
    pub fn mean(&self) -> &DVector<f64> {
        &self.mean
    }

    /// Training standard deviation of each column (1 for constant columns).
    pub fn scale(&self) -> &DVector<f64> {
        &self.scale
    }

    /// Whether each column was constant over the training rows.
    pub fn constant_columns(&self) -> &[bool] {
        &self.constant
    }

    /// Number of columns this standardizer was fitted on.
    pub fn n_columns(&self) -> usize {
        self.mean.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn learns_population_mean_and_std() {
        let x = DMatrix::from_row_slice(4, 2, &[1.0, 5.0, 2.0, 5.0, 3.0, 5.0, 6.0, 5.0]);
        let s = Standardizer::fit(&x);
        assert_eq!(s.mean()[0], 3.0);
        // Σ(x−3)² = 4+1+0+9 = 14, divisor n = 4.
        assert!((s.scale()[0] - (14.0_f64 / 4.0).sqrt()).abs() < 1e-15);
        assert_eq!(s.constant_columns(), &[false, true]);
    }

    #[test]
    fn constant_column_is_centered_exactly_with_unit_scale() {
        let value = 0.1 + 0.2; // not exactly representable: averaging would round
        let x = DMatrix::from_element(7, 1, value);
        let s = Standardizer::fit(&x);
        assert_eq!(s.scale()[0], 1.0);
        assert!(s.transform(&x).iter().all(|&z| z == 0.0));
        // Later rows are still only shifted, never divided by a zero std.
        let later = DMatrix::from_element(2, 1, value + 1.0);
        assert!((s.transform(&later)[0] - 1.0).abs() < 1e-15);
    }

    #[test]
    fn transform_uses_fitted_statistics_not_those_of_its_input() {
        let train = DMatrix::from_column_slice(3, 1, &[0.0, 1.0, 2.0]);
        let s = Standardizer::fit(&train);
        let far = DMatrix::from_column_slice(2, 1, &[100.0, 100.0]);
        let expected = 99.0 / (2.0_f64 / 3.0).sqrt();
        assert!(s
            .transform(&far)
            .iter()
            .all(|&z| (z - expected).abs() < 1e-12));
    }
}
