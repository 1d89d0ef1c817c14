//! Upper quantiles of the χ² distribution, for the significance thresholds:
//! the regularized incomplete gamma function (series below a + 1, Lentz's
//! continued fraction above) and a bisection on it.

/// ln Γ(x) for x > 0 (Lanczos, g = 7, nine terms; ~1e-15 relative).
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection keeps the series in its accurate range.
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let t = x + 7.5;
    let sum = C[1..]
        .iter()
        .enumerate()
        .fold(C[0], |s, (i, c)| s + c / (x + i as f64 + 1.0));
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

/// Q(a, x) = Γ(a, x) / Γ(a), the upper regularized incomplete gamma.
fn upper_gamma(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let log_prefactor = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        // P(a, x) by its power series.
        let (mut term, mut sum, mut n) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            n += 1.0;
            term *= x / n;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        1.0 - sum * log_prefactor.exp()
    } else {
        // Q(a, x) by its continued fraction (modified Lentz).
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let step = d * c;
            h *= step;
            if (step - 1.0).abs() < 1e-16 {
                break;
            }
        }
        h * log_prefactor.exp()
    }
}

/// P(χ²_k > x).
pub fn survival(k: f64, x: f64) -> f64 {
    upper_gamma(0.5 * k, 0.5 * x)
}

/// The x with P(χ²_k > x) = p, for k ≥ 1 and 0 < p < 1.
pub fn upper_quantile(k: f64, p: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, k + 20.0 * (2.0 * k).sqrt() + 200.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if survival(k, mid) > p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-10 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_tabulated_values() {
        // χ²₁ at 1 − 10⁻⁴ (the legendre task's threshold), χ²₂ closed form,
        // and a large-k table value.
        assert!((upper_quantile(1.0, 1e-4) - 15.137).abs() < 1e-3);
        assert!((upper_quantile(2.0, 0.05) - (-2.0 * 0.05f64.ln())).abs() < 1e-8);
        assert!((upper_quantile(100.0, 0.05) - 124.342).abs() < 1e-2);
        assert!((upper_quantile(10.0, 0.01) - 23.209).abs() < 1e-2);
        // Wilson–Hilferty is accurate to ~0.1 at k = 90.
        assert!(
            (upper_quantile(90.0, 1e-4) - 148.75).abs() < 0.3,
            "{}",
            upper_quantile(90.0, 1e-4)
        );
        for (k, p) in [(1.0, 0.3), (7.0, 1e-3), (90.0, 1e-4), (400.0, 1e-6)] {
            assert!((survival(k, upper_quantile(k, p)) / p - 1.0).abs() < 1e-6);
        }
    }
}
