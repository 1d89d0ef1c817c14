//! The node matrix, orthonormalized once: columns centred (the readout has
//! an intercept) and scaled to unit norm, then a Gram–Schmidt QR with
//! column pivoting (largest remaining column first, each new direction
//! orthogonalized twice), which stops when no column has more than
//! [`RANK_TOLERANCE`] of its norm outside the directions already taken:
//! that count is the numerical rank r. Afterwards a target's capacity is
//! |Qᵀz|²/|z − z̄|², O(T·r) per target.

use nalgebra::DMatrix;

/// A column whose part outside the span of the chosen ones is below this
/// fraction of its (unit) norm adds no direction.
pub const RANK_TOLERANCE: f64 = 1e-9;

/// An orthonormal basis of the centred node columns.
pub struct Basis {
    /// T × r, orthonormal columns, each orthogonal to the constant.
    pub q: DMatrix<f64>,
    /// Qᵀ, kept so projections are plain (fast) matrix products.
    pub qt: DMatrix<f64>,
    /// Leverage of each row, h_t = |q_t|² (Σ h_t = r).
    pub leverage: Vec<f64>,
    /// Norm of each pivot column outside the span of the earlier ones, in
    /// pivot order (the diagonal of R; it reveals the rank).
    pub pivots: Vec<f64>,
}

impl Basis {
    pub fn rank(&self) -> usize {
        self.q.ncols()
    }

    pub fn rows(&self) -> usize {
        self.q.nrows()
    }

    pub fn new(nodes: &DMatrix<f64>) -> Basis {
        let t = nodes.nrows();
        let mut rest: Vec<Vec<f64>> = nodes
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
        let mut chosen: Vec<Vec<f64>> = Vec::new();
        let mut pivots = Vec::new();
        while !rest.is_empty() {
            let norms: Vec<f64> = rest.iter().map(|c| dot(c, c).sqrt()).collect();
            let (best, &norm) = norms
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .expect("not empty");
            if norm <= RANK_TOLERANCE {
                break;
            }
            let mut q = rest.swap_remove(best);
            // Second pass against every earlier direction: "twice is enough".
            for p in &chosen {
                let a = dot(p, &q);
                axpy(-a, p, &mut q);
            }
            let norm2 = dot(&q, &q).sqrt();
            q.iter_mut().for_each(|v| *v /= norm2);
            for c in rest.iter_mut() {
                let a = dot(&q, c);
                axpy(-a, &q, c);
            }
            pivots.push(norm);
            chosen.push(q);
        }
        let q = DMatrix::from_fn(t, chosen.len(), |i, j| chosen[j][i]);
        let leverage = q.row_iter().map(|row| row.norm_squared()).collect();
        Basis {
            qt: q.transpose(),
            q,
            leverage,
            pivots,
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    y.iter_mut().zip(x).for_each(|(y, x)| *y += a * x);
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
}
