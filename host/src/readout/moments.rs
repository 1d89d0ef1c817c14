//! Raw sums over a block of training rows (Σz, Σy, Σzzᵀ, Σzyᵀ, Σy²). Any
//! union or difference of blocks is then a sum of these, and can be
//! re-centered and re-scaled without touching the rows again: this is what
//! makes every CV fold, and the final fit, cost O(F² + FP) after one pass.

use std::ops::Range;

use nalgebra::{DMatrix, DVector};

/// Sums over a set of rows of features `z` and targets `y`.
#[derive(Debug, Clone)]
pub(crate) struct RowSums {
    pub(crate) rows: usize,
    pub(crate) z: DVector<f64>,
    pub(crate) y: DVector<f64>,
    pub(crate) zz: DMatrix<f64>,
    pub(crate) zy: DMatrix<f64>,
    pub(crate) yy: DVector<f64>,
}

impl RowSums {
    /// Sums over `rows` of `z` and `y`.
    pub(crate) fn over(z: &DMatrix<f64>, y: &DMatrix<f64>, rows: Range<usize>) -> Self {
        let z_block = z.rows(rows.start, rows.len());
        let y_block = y.rows(rows.start, rows.len());
        // An owned transpose lets `*` take the blocked GEMM path.
        let z_block_t = z_block.transpose();
        Self {
            rows: rows.len(),
            z: z_block.row_sum_tr(),
            y: y_block.row_sum_tr(),
            zz: &z_block_t * z_block,
            zy: &z_block_t * y_block,
            yy: DVector::from_iterator(y.ncols(), y_block.column_iter().map(|c| c.norm_squared())),
        }
    }

    /// Sums over all rows of all `blocks` (at least one).
    pub(crate) fn total(blocks: &[Self]) -> Self {
        let mut total = blocks[0].clone();
        for block in &blocks[1..] {
            total.rows += block.rows;
            total.z += &block.z;
            total.y += &block.y;
            total.zz += &block.zz;
            total.zy += &block.zy;
            total.yy += &block.yy;
        }
        total
    }

    /// Sums over the rows of `self` that are not in `part` (a subset).
    pub(crate) fn minus(&self, part: &Self) -> Self {
        Self {
            rows: self.rows - part.rows,
            z: &self.z - &part.z,
            y: &self.y - &part.y,
            zz: &self.zz - &part.zz,
            zy: &self.zy - &part.zy,
            yy: &self.yy - &part.yy,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn total_minus_a_block_equals_the_other_rows() {
        let z = DMatrix::from_fn(9, 2, |i, j| (i * 3 + j) as f64 - 4.0);
        let y = DMatrix::from_fn(9, 3, |i, j| (i * j) as f64 * 0.5 + 1.0);
        let blocks = [0..3, 3..6, 6..9].map(|rows| RowSums::over(&z, &y, rows));
        let rest = RowSums::total(&blocks).minus(&blocks[1]);
        let direct = RowSums::total(&[blocks[0].clone(), blocks[2].clone()]);
        assert_eq!(rest.rows, 6);
        assert_eq!(rest.zz, direct.zz);
        assert_eq!(rest.zy, direct.zy);
        assert_eq!(rest.yy, direct.yy);
        assert_eq!((rest.z, rest.y), (direct.z, direct.y));
    }
}
