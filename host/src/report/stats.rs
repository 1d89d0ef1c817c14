//! Mean, sample standard deviation and count of a set of trial values.

/// Summary of one metric over the successful trials of a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stat {
    /// NaN when `n == 0`.
    pub mean: f64,
    /// Sample standard deviation (n − 1 in the denominator); NaN when `n < 2`.
    pub std: f64,
    /// Number of values (successful trials).
    pub n: usize,
}

impl Stat {
    /// No values.
    pub const EMPTY: Stat = Stat {
        mean: f64::NAN,
        std: f64::NAN,
        n: 0,
    };

    /// Mean, sample std and count of `values`. Non-finite values are kept
    /// (and so show up as a non-finite mean), never dropped silently.
    pub fn of(values: &[f64]) -> Stat {
        let n = values.len();
        if n == 0 {
            return Stat::EMPTY;
        }
        let mean = crate::metrics::mean(values);
        let std = if n < 2 {
            f64::NAN
        } else {
            let ss: f64 = values.iter().map(|v| (v - mean) * (v - mean)).sum();
            (ss / (n - 1) as f64).sqrt()
        };
        Stat { mean, std, n }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_sample_std() {
        let s = Stat::of(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(s.n, 4);
        assert!((s.mean - 2.5).abs() < 1e-15);
        // Σ(x−2.5)² = 5, /(n−1) = 5/3.
        assert!((s.std - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn one_value_has_no_std_and_none_has_no_mean() {
        let s = Stat::of(&[7.0]);
        assert_eq!((s.mean, s.n), (7.0, 1));
        assert!(s.std.is_nan());
        let e = Stat::of(&[]);
        assert!(e.mean.is_nan() && e.n == 0);
    }
}
