//! The node matrix, orthonormalized once: columns centred (the readout has
//! an intercept) and scaled to unit norm, so that XᵀX is the nodes'
//! correlation matrix (the Gram matrix of standardized features divided by
//! T), then a thin SVD X = U Σ Vᵀ. A direction counts when its eigenvalue
//! σ² of that correlation matrix is at least the noise floor
//! [`NOISE_FLOOR`]: the kept columns of U are Q and their count is the
//! numerical rank r. Afterwards a target's capacity is |Qᵀz|²/|z − z̄|²,
//! O(T·r) per target.
//!
//! Why a floor and not a fixed cut at round-off: the capacity of a target
//! is what the nodes explain of it, and a direction whose standardized
//! variance is below the variance of the nodes' own numerical (or sensor)
//! noise explains noise, not the input. A fixed cut at 10⁻⁹ of a column's
//! norm (10⁻¹⁸ in σ²) kept such directions and, on the arm at A = 1, fell
//! inside a smooth run of singular values, so r moved by one between runs.
//! Where the spectrum runs smoothly through the floor, r is a matter of the
//! floor chosen; [`Basis::rank_well_defined`] says when it is not.

use nalgebra::DMatrix;

/// Eigenvalues of the nodes' correlation matrix (the standardized features'
/// variance along a direction) below this are not resolvable directions.
/// It is the readout's default λ floor relative to unit feature variance
/// (`readout::DEFAULT_NOISE_FLOOR`, docs/architecture.md "The readout"):
/// node noise of 10⁻⁴ of a node's standard deviation, the integrator's
/// error level. A scenario's `[readout] noise_floor` sets both.
pub const NOISE_FLOOR: f64 = crate::readout::DEFAULT_NOISE_FLOOR;

/// r is called well defined when no eigenvalue lies within this factor of
/// the floor on either side: then any floor within a decade of it (node
/// noise within a factor √10) gives the same r.
pub const RANK_MARGIN: f64 = 10.0;

/// An orthonormal basis of the centred node columns.
pub struct Basis {
    /// T × r, orthonormal columns, each orthogonal to the constant.
    pub q: DMatrix<f64>,
    /// Qᵀ, kept so projections are plain (fast) matrix products.
    pub qt: DMatrix<f64>,
    /// Leverage of each row, h_t = |q_t|² (Σ h_t = r).
    pub leverage: Vec<f64>,
    /// Every eigenvalue of the nodes' correlation matrix, descending (one
    /// per non-constant node column; they sum to that count).
    pub spectrum: Vec<f64>,
    /// The floor the rank was cut at.
    pub floor: f64,
}

impl Basis {
    pub fn rank(&self) -> usize {
        self.q.ncols()
    }

    pub fn rows(&self) -> usize {
        self.q.nrows()
    }

    /// The basis cut at [`NOISE_FLOOR`].
    pub fn new(nodes: &DMatrix<f64>) -> Basis {
        Basis::with_floor(nodes, NOISE_FLOOR)
    }

    /// The basis of the directions whose correlation-matrix eigenvalue is at
    /// least `floor`.
    pub fn with_floor(nodes: &DMatrix<f64>, floor: f64) -> Basis {
        let t = nodes.nrows();
        let columns: Vec<Vec<f64>> = nodes
            .column_iter()
            .filter_map(|col| {
                let mean = col.sum() / t as f64;
                let mut c: Vec<f64> = col.iter().map(|v| v - mean).collect();
                let norm = c.iter().map(|v| v * v).sum::<f64>().sqrt();
                // A constant (or non-finite) node carries nothing.
                (norm > 0.0 && norm.is_finite()).then(|| {
                    c.iter_mut().for_each(|v| *v /= norm);
                    c
                })
            })
            .collect();
        let m = columns.len();
        let (q, spectrum) = if m == 0 {
            (DMatrix::zeros(t, 0), Vec::new())
        } else {
            let x = DMatrix::from_fn(t, m, |i, j| columns[j][i]);
            // Sorted descending; U is T × min(T, m).
            let svd = x.svd(true, false);
            let u = svd.u.expect("U was asked for");
            let spectrum: Vec<f64> = svd.singular_values.iter().map(|s| s * s).collect();
            let kept = spectrum.iter().take_while(|&&l| l >= floor).count();
            (u.columns(0, kept).into_owned(), spectrum)
        };
        let leverage = q.row_iter().map(|row| row.norm_squared()).collect();
        Basis {
            qt: q.transpose(),
            q,
            leverage,
            spectrum,
            floor,
        }
    }

    /// The smallest kept and the largest dropped eigenvalue (NaN where
    /// there is none): the evidence for the cut.
    pub fn cut(&self) -> [f64; 2] {
        let r = self.rank();
        let kept = if r > 0 {
            self.spectrum[r - 1]
        } else {
            f64::NAN
        };
        [kept, self.spectrum.get(r).copied().unwrap_or(f64::NAN)]
    }

    /// Whether r does not hang on the floor's exact value: no eigenvalue
    /// within [`RANK_MARGIN`] of it on either side.
    pub fn rank_well_defined(&self) -> bool {
        !self
            .spectrum
            .iter()
            .any(|&l| l > self.floor / RANK_MARGIN && l < self.floor * RANK_MARGIN)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rank_counts_independent_centred_columns() {
        // Columns: a, b, a + 2b (dependent), a constant, a scaled copy of a.
        let t = 200;
        let x = DMatrix::from_fn(t, 5, |i, j| {
            let a = ((i * 37) % 101) as f64;
            let b = ((i * 53) % 89) as f64;
            [a, b, a + 2.0 * b, 3.0, 1e6 * a][j]
        });
        let basis = Basis::new(&x);
        assert_eq!(basis.rank(), 2);
        let gram = basis.q.tr_mul(&basis.q);
        assert!((gram - DMatrix::identity(2, 2)).norm() < 1e-12);
        assert!((basis.leverage.iter().sum::<f64>() - 2.0).abs() < 1e-10);
        // Orthogonal to the constant.
        for col in basis.q.column_iter() {
            assert!(col.sum().abs() < 1e-10, "{}", col.sum());
        }
    }

    #[test]
    fn directions_below_the_floor_are_dropped_and_a_cut_near_one_is_flagged() {
        // a, b and a + εc: the third direction's eigenvalue is ~ε².
        let t = 500;
        let x = DMatrix::from_fn(t, 3, |i, j| {
            let a = ((i * 37) % 101) as f64 - 50.0;
            let b = ((i * 53) % 89) as f64 - 44.0;
            let c = ((i * 71) % 97) as f64 - 48.0;
            [a, b, a + 1e-3 * c][j]
        });
        let all = Basis::with_floor(&x, 0.0);
        assert_eq!(all.rank(), 3);
        let small = all.spectrum[2];
        assert!(small > 1e-9 && small < 1e-5, "{small}");
        assert!((all.spectrum.iter().sum::<f64>() - 3.0).abs() < 1e-12);
        let above = Basis::with_floor(&x, 2.0 * small);
        assert_eq!(above.rank(), 2);
        assert!(!above.rank_well_defined(), "{:?}", above.cut());
        let below = Basis::with_floor(&x, small / 2.0);
        assert_eq!(below.rank(), 3);
        assert!(!below.rank_well_defined());
        let far = Basis::with_floor(&x, small / 1000.0);
        assert_eq!(far.rank(), 3);
        assert!(far.rank_well_defined(), "{:?}", far.cut());
        assert_eq!(far.cut()[0], small);
        assert!(far.cut()[1].is_nan());
        let gram = far.q.tr_mul(&far.q);
        assert!((gram - DMatrix::identity(3, 3)).norm() < 1e-12);
    }
}
