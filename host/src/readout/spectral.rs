//! Ridge solves through one eigendecomposition of a Gram matrix: once
//! G = V Λ Vᵀ is known, (G + λI)⁻¹ c = V (Λ + λI)⁻¹ Vᵀ c costs O(F²) per
//! target and λ, so every target and every λ share one factorization.
//!
//! Directions whose eigenvalue is below an explicit cut are dropped (their
//! shrinkage is zero): the readout sets the cut four decades under its
//! noise floor (see `ridge::CUT_BELOW_FLOOR`), where no λ the
//! cross-validation may choose would give them a weight above 10⁻⁴ of
//! their least-squares one, and where the Gram's own rounding (ε·‖G‖)
//! starts to decide their eigenvectors.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

/// Eigendecomposition of a symmetric positive semi-definite Gram matrix.
#[derive(Debug, Clone)]
pub(crate) struct SpectralGram {
    eigenvalues: DVector<f64>,
    eigenvectors: DMatrix<f64>,
    /// An eigenvalue at or below this is a dropped direction (zero
    /// shrinkage, whatever λ).
    cutoff: f64,
}

impl SpectralGram {
    /// Factorizes `gram` (only its lower triangle is read), dropping the
    /// directions with eigenvalue ≤ `cut` (and always those at the Gram's
    /// rounding level, size·ε·largest).
    pub(crate) fn new(gram: DMatrix<f64>, cut: f64) -> Self {
        let size = gram.nrows();
        let eigen = SymmetricEigen::new(gram);
        // A PSD matrix has no negative eigenvalues; those seen are rounding.
        let eigenvalues = eigen.eigenvalues.map(|e| e.max(0.0));
        let largest = eigenvalues.iter().copied().fold(0.0, f64::max);
        Self {
            cutoff: cut.max(largest * size as f64 * f64::EPSILON),
            eigenvalues,
            eigenvectors: eigen.eigenvectors,
        }
    }

    /// Eigenvectors as columns (V).
    pub(crate) fn eigenvectors(&self) -> &DMatrix<f64> {
        &self.eigenvectors
    }

    /// The diagonal of (Λ + λI)⁻¹, zero on dropped directions.
    pub(crate) fn shrinkage(&self, lambda: f64) -> DVector<f64> {
        self.eigenvalues.map(|e| {
            if e > self.cutoff {
                1.0 / (e + lambda)
            } else {
                0.0
            }
        })
    }

    /// Vᵀ c for every column of `cross`: the right-hand sides in the eigenbasis.
    pub(crate) fn rotate(&self, cross: &DMatrix<f64>) -> DMatrix<f64> {
        // An explicit transpose lets `*` take the blocked GEMM path.
        self.eigenvectors.transpose() * cross
    }

    /// Solutions w_p = V (Λ + λ_p I)⁻¹ q_p, where `rotated` holds q_p = Vᵀ c_p
    /// as columns and `lambdas[p]` is target p's penalty.
    pub(crate) fn solve(&self, rotated: &DMatrix<f64>, lambdas: &[f64]) -> DMatrix<f64> {
        assert_eq!(rotated.ncols(), lambdas.len());
        let mut scaled = rotated.clone();
        for (mut column, &lambda) in scaled.column_iter_mut().zip(lambdas) {
            column.component_mul_assign(&self.shrinkage(lambda));
        }
        &self.eigenvectors * scaled
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solve_matches_direct_inverse() {
        let a = DMatrix::from_row_slice(3, 3, &[2.0, 0.5, 0.1, 0.5, 1.0, 0.2, 0.1, 0.2, 0.7]);
        let c = DMatrix::from_row_slice(3, 2, &[1.0, -1.0, 2.0, 0.5, 0.0, 3.0]);
        let spectral = SpectralGram::new(a.clone(), 0.0);
        let w = spectral.solve(&spectral.rotate(&c), &[0.3, 0.3]);
        let direct = (a + DMatrix::identity(3, 3) * 0.3).lu().solve(&c).unwrap();
        assert!((w - direct).amax() < 1e-13);
    }

    #[test]
    fn zero_lambda_on_singular_gram_is_a_pseudo_inverse() {
        let singular = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
        let spectral = SpectralGram::new(singular, 0.0);
        let c = DMatrix::from_column_slice(2, 1, &[3.0, 0.0]);
        let w = spectral.solve(&spectral.rotate(&c), &[0.0]);
        assert!(w.iter().all(|v| v.is_finite()));
        assert!((w[0] - 3.0).abs() < 1e-15 && w[1].abs() < 1e-15);
    }
}
