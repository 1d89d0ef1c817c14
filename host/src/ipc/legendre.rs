//! Normalized Legendre polynomials of the centred input s = 2u − 1: P̃_n =
//! √(2n + 1)·P_n, so that E[P̃_n(s)²] = 1 for s uniform on [−1, 1] and the
//! products over distinct delays form an orthonormal basis of the input's
//! functions.

/// `values[n − 1][k]` = P̃_n(2u_k − 1), n = 1..=degree, over the whole run.
pub struct Table {
    values: Vec<Vec<f64>>,
}

impl Table {
    pub fn new(u: &[f64], degree: usize) -> Table {
        let mut values = vec![vec![0.0; u.len()]; degree];
        for (k, &uk) in u.iter().enumerate() {
            let s = 2.0 * uk - 1.0;
            // Bonnet's recursion: (n + 1) P_{n+1} = (2n + 1) s P_n − n P_{n−1}.
            let (mut prev, mut cur) = (1.0, s);
            for n in 1..=degree {
                values[n - 1][k] = (2.0 * n as f64 + 1.0).sqrt() * cur;
                let next = ((2 * n + 1) as f64 * s * cur - n as f64 * prev) / (n + 1) as f64;
                prev = cur;
                cur = next;
            }
        }
        Table { values }
    }

    /// P̃_n over the run, n ≥ 1.
    pub fn degree(&self, n: usize) -> &[f64] {
        &self.values[n - 1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomials_match_closed_forms_and_are_orthonormal() {
        let u: Vec<f64> = (0..20001).map(|i| i as f64 / 20000.0).collect();
        let t = Table::new(&u, 3);
        let s = 2.0 * u[15000] - 1.0;
        assert!((t.degree(2)[15000] - 5f64.sqrt() * 0.5 * (3.0 * s * s - 1.0)).abs() < 1e-12);
        assert!(
            (t.degree(3)[15000] - 7f64.sqrt() * 0.5 * (5.0 * s.powi(3) - 3.0 * s)).abs() < 1e-12
        );
        // Trapezoid means over the uniform grid: E[P̃_n P̃_m] = δ_nm.
        let mean = |f: &dyn Fn(usize) -> f64| {
            let n = u.len();
            (0..n)
                .map(|k| f(k) * if k == 0 || k == n - 1 { 0.5 } else { 1.0 })
                .sum::<f64>()
                / (n - 1) as f64
        };
        for a in 1..=3 {
            for b in 1..=3 {
                let m = mean(&|k| t.degree(a)[k] * t.degree(b)[k]);
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((m - want).abs() < 1e-3, "E[P{a} P{b}] = {m}");
            }
        }
    }
}
