//! The three entire functions of the constant-curvature kinematics and their
//! derivatives, as functions of b = a²:
//!
//! S(b) = sin a / a, Cf(b) = (1 − cos a) / a², E(b) = (a − sin a) / a³.
//!
//! They are written in b (not a) so that nothing depends on the sign of a or on
//! sqrt near 0: the kinematics stays smooth through the straight pose. For small
//! b they are evaluated from their Taylor series (10 terms: for b < 2 the
//! dropped terms sum to under 3e-17, below half an ulp of each value); for
//! larger b from the closed forms, the derivatives via the recurrence
//! f_k' = (f_{k-1} − k f_k) / (2b) (f_0 = cos a), which loses at most ~2
//! digits at the switch point b = 2.

/// Value and first two derivatives with respect to b of one function.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Fn3 {
    /// f(b)
    pub v: f64,
    /// df/db
    pub d1: f64,
    /// d²f/db²
    pub d2: f64,
}

/// S, Cf and E at one b.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Family {
    /// S(b) = sin a / a
    pub s: Fn3,
    /// Cf(b) = (1 − cos a) / a²
    pub cf: Fn3,
    /// E(b) = (a − sin a) / a³
    pub e: Fn3,
}

/// Below this b the series is used.
const SERIES_LIMIT: f64 = 2.0;
const NT: usize = 10;

// Taylor coefficients in b (generated from exact rationals): f_k = Σ (−b)^n / (2n+k)!.
#[rustfmt::skip]
const S: [f64; NT] = [1.0, -0.16666666666666666, 0.008333333333333333, -0.0001984126984126984, 2.7557319223985893e-06, -2.505210838544172e-08, 1.6059043836821613e-10, -7.647163731819816e-13, 2.8114572543455206e-15, -8.22063524662433e-18];
#[rustfmt::skip]
const S_D1: [f64; NT] = [-0.16666666666666666, 0.016666666666666666, -0.0005952380952380953, 1.1022927689594357e-05, -1.252605419272086e-07, 9.635426302092969e-10, -5.353014612273871e-12, 2.2491658034764165e-14, -7.398571721961897e-17, 1.9572941063391261e-19];
#[rustfmt::skip]
const S_D2: [f64; NT] = [0.016666666666666666, -0.0011904761904761906, 3.306878306878307e-05, -5.010421677088344e-07, 4.8177131510464845e-09, -3.2118087673643227e-11, 1.5744160624334916e-13, -5.918857377569517e-16, 1.7615646957052136e-18, -4.254987187693752e-21];
#[rustfmt::skip]
const CF: [f64; NT] = [0.5, -0.041666666666666664, 0.001388888888888889, -2.48015873015873e-05, 2.755731922398589e-07, -2.08767569878681e-09, 1.1470745597729725e-11, -4.779477332387385e-14, 1.5619206968586225e-16, -4.110317623312165e-19];
#[rustfmt::skip]
const CF_D1: [f64; NT] = [-0.041666666666666664, 0.002777777777777778, -7.440476190476191e-05, 1.1022927689594355e-06, -1.043837849393405e-08, 6.882447358637835e-11, -3.3456341326711696e-13, 1.249536557486898e-15, -3.6992858609809485e-18, 8.896791392450573e-21];
#[rustfmt::skip]
const CF_D2: [f64; NT] = [0.002777777777777778, -0.00014880952380952382, 3.306878306878307e-06, -4.17535139757362e-08, 3.441223679318917e-10, -2.0073804796027017e-12, 8.746755902408288e-15, -2.959428688784759e-17, 8.007112253205516e-20, -1.7729113282057302e-22];
#[rustfmt::skip]
const E: [f64; NT] = [0.16666666666666666, -0.008333333333333333, 0.0001984126984126984, -2.7557319223985893e-06, 2.505210838544172e-08, -1.6059043836821613e-10, 7.647163731819816e-13, -2.8114572543455206e-15, 8.22063524662433e-18, -1.9572941063391263e-20];
#[rustfmt::skip]
const E_D1: [f64; NT] = [-0.008333333333333333, 0.0003968253968253968, -8.267195767195768e-06, 1.0020843354176688e-07, -8.029521918410807e-10, 4.58829823909189e-12, -1.9680200780418645e-14, 6.576508197299464e-17, -1.7615646957052136e-19, 3.868170170630684e-22];
#[rustfmt::skip]
const E_D2: [f64; NT] = [0.0003968253968253968, -1.6534391534391536e-05, 3.0062530062530064e-07, -3.211808767364323e-09, 2.294149119545945e-11, -1.1808120468251188e-13, 4.603555738109624e-16, -1.4092517565641709e-18, 3.4813531535676155e-21, -7.09164531282292e-24];

/// The polynomial Σ c_n bⁿ by Estrin's scheme: four levels of independent
/// multiply-adds instead of Horner's chain of nine, so the six series of a
/// Gauss point overlap in the pipeline (the evaluation is latency-bound).
#[inline(always)]
fn horner(c: &[f64; NT], b: f64) -> f64 {
    let b2 = b * b;
    let b4 = b2 * b2;
    let b8 = b4 * b4;
    // Plain mul + add: `mul_add` is a slow libm call without FMA target features.
    let p0 = c[0] + c[1] * b;
    let p1 = c[2] + c[3] * b;
    let p2 = c[4] + c[5] * b;
    let p3 = c[6] + c[7] * b;
    let p4 = c[8] + c[9] * b;
    let q0 = p0 + p1 * b2;
    let q1 = p2 + p3 * b2;
    (q0 + q1 * b4) + p4 * b8
}

/// S and Cf only (what material points need), at b = a² ≥ 0.
#[inline(always)]
pub fn s_cf(b: f64) -> (Fn3, Fn3) {
    if b < SERIES_LIMIT {
        (
            Fn3 {
                v: horner(&S, b),
                d1: horner(&S_D1, b),
                d2: horner(&S_D2, b),
            },
            Fn3 {
                v: horner(&CF, b),
                d1: horner(&CF_D1, b),
                d2: horner(&CF_D2, b),
            },
        )
    } else {
        let a = b.sqrt();
        let (sn, cs) = a.sin_cos();
        let inv2b = 0.5 / b;
        let f1 = sn / a;
        let f2 = (1.0 - cs) / b;
        let f0d = -0.5 * f1;
        let f1d = (cs - f1) * inv2b;
        let f2d = (f1 - 2.0 * f2) * inv2b;
        (
            Fn3 {
                v: f1,
                d1: f1d,
                d2: (f0d - 3.0 * f1d) * inv2b,
            },
            Fn3 {
                v: f2,
                d1: f2d,
                d2: (f1d - 4.0 * f2d) * inv2b,
            },
        )
    }
}

/// S, Cf, E and their b-derivatives at b = a² ≥ 0.
#[inline]
pub fn family(b: f64) -> Family {
    if b < SERIES_LIMIT {
        Family {
            s: Fn3 {
                v: horner(&S, b),
                d1: horner(&S_D1, b),
                d2: horner(&S_D2, b),
            },
            cf: Fn3 {
                v: horner(&CF, b),
                d1: horner(&CF_D1, b),
                d2: horner(&CF_D2, b),
            },
            e: Fn3 {
                v: horner(&E, b),
                d1: horner(&E_D1, b),
                d2: horner(&E_D2, b),
            },
        }
    } else {
        let a = b.sqrt();
        let (sn, cs) = a.sin_cos();
        let inv2b = 0.5 / b;
        let f0 = cs;
        let f1 = sn / a;
        let f2 = (1.0 - cs) / b;
        let f3 = (1.0 - f1) / b;
        let f0d = -0.5 * f1;
        let f1d = (f0 - f1) * inv2b;
        let f2d = (f1 - 2.0 * f2) * inv2b;
        let f3d = (f2 - 3.0 * f3) * inv2b;
        Family {
            s: Fn3 {
                v: f1,
                d1: f1d,
                d2: (f0d - 3.0 * f1d) * inv2b,
            },
            cf: Fn3 {
                v: f2,
                d1: f2d,
                d2: (f1d - 4.0 * f2d) * inv2b,
            },
            e: Fn3 {
                v: f3,
                d1: f3d,
                d2: (f2d - 5.0 * f3d) * inv2b,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn closed(b: f64) -> [f64; 3] {
        let a = b.sqrt();
        [a.sin() / a, (1.0 - a.cos()) / b, (a - a.sin()) / (a * b)]
    }

    #[test]
    fn series_matches_closed_form_and_is_continuous_at_switch() {
        for &b in &[1e-3, 0.1, 0.5, 1.0, 1.5, 1.999999, 2.0, 3.0, 10.0, 30.0] {
            let f = family(b);
            let c = closed(b);
            // The closed forms themselves cancel for small b (1 − cos a, a − sin a).
            let tol = 1e-15 / b.min(1.0);
            assert!((f.s.v - c[0]).abs() < 1e-14, "S at {b}");
            assert!((f.cf.v - c[1]).abs() < tol, "Cf at {b}");
            assert!((f.e.v - c[2]).abs() < tol / b.min(1.0).sqrt(), "E at {b}");
        }
        for &b in &[0.3, 1.99, 2.0, 9.0] {
            let (s, cf) = s_cf(b);
            assert_eq!((s, cf), (family(b).s, family(b).cf));
        }
        let lo = family(SERIES_LIMIT * (1.0 - 1e-15));
        let hi = family(SERIES_LIMIT);
        for (x, y) in [(lo.s, hi.s), (lo.cf, hi.cf), (lo.e, hi.e)] {
            assert!((x.v - y.v).abs() < 1e-15);
            assert!((x.d1 - y.d1).abs() < 1e-14);
            assert!((x.d2 - y.d2).abs() < 1e-13);
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        for &b in &[0.0, 0.3, 1.9, 2.5, 7.0, 20.0] {
            let eps = 1e-6;
            let (fp, fm, f0) = (family(b + eps), family((b - eps).max(0.0)), family(b));
            let den = if b == 0.0 { eps } else { 2.0 * eps };
            for (p, m, c) in [
                (fp.s, fm.s, f0.s),
                (fp.cf, fm.cf, f0.cf),
                (fp.e, fm.e, f0.e),
            ] {
                assert!(((p.v - m.v) / den - c.d1).abs() < 1e-7, "d1 at {b}");
                assert!(((p.d1 - m.d1) / den - c.d2).abs() < 1e-7, "d2 at {b}");
            }
        }
    }
}
