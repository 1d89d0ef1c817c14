//! Gauss–Legendre nodes and weights on [0, 1], computed once per arm by
//! Newton iteration on the Legendre polynomial.

use crate::params::MAX_QUAD_ORDER;

/// Nodes ξ_g ∈ (0, 1) and weights w_g (Σ w_g = 1) of the n-point rule.
#[derive(Clone, Copy, Debug)]
pub struct GaussLegendre {
    /// Number of points.
    pub n: usize,
    /// Nodes on [0, 1].
    pub nodes: [f64; MAX_QUAD_ORDER],
    /// Weights summing to 1.
    pub weights: [f64; MAX_QUAD_ORDER],
}

impl GaussLegendre {
    /// The n-point rule, 1 ≤ n ≤ MAX_QUAD_ORDER (clamped).
    pub fn new(n: usize) -> Self {
        let n = n.clamp(1, MAX_QUAD_ORDER);
        let mut nodes = [0.0; MAX_QUAD_ORDER];
        let mut weights = [0.0; MAX_QUAD_ORDER];
        for i in 0..n {
            // Chebyshev-like initial guess for the i-th root on [−1, 1], then Newton.
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                let pn = if n == 1 { x } else { p1 };
                let pnm1 = if n == 1 { 1.0 } else { p0 };
                dp = n as f64 * (x * pn - pnm1) / (x * x - 1.0);
                let dx = pn / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            nodes[i] = 0.5 * (1.0 - x);
            weights[i] = 1.0 / ((1.0 - x * x) * dp * dp);
        }
        Self { n, nodes, weights }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_polynomials_exactly() {
        for n in 1..=MAX_QUAD_ORDER {
            let g = GaussLegendre::new(n);
            for deg in 0..2 * n {
                let s: f64 = (0..n)
                    .map(|i| g.weights[i] * g.nodes[i].powi(deg as i32))
                    .sum();
                assert!(
                    (s - 1.0 / (deg as f64 + 1.0)).abs() < 1e-13,
                    "n={n} deg={deg}: {s}"
                );
            }
        }
    }
}
