//! Colours: the viridis map for heat maps (with a log or linear scale),
//! readable text on a cell, and a categorical palette for lines.

use plotters::style::RGBColor;

/// Viridis, sampled at 0, 0.125, …, 1.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// Viridis at `t` in [0, 1] (clamped).
pub fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + f * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Black on light colours, white on dark ones.
pub fn text_on(c: RGBColor) -> RGBColor {
    let luminance = 0.299 * c.0 as f64 + 0.587 * c.1 as f64 + 0.114 * c.2 as f64;
    if luminance > 140.0 {
        RGBColor(0, 0, 0)
    } else {
        RGBColor(255, 255, 255)
    }
}

/// Grey for cells without a value.
pub const MISSING: RGBColor = RGBColor(220, 220, 220);

/// A categorical palette (Tableau 10).
pub fn palette(i: usize) -> RGBColor {
    const P: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    let (r, g, b) = P[i % P.len()];
    RGBColor(r, g, b)
}

/// A colour scale over the finite values of a map: log10 or linear.
#[derive(Debug, Clone, Copy)]
pub struct Scale {
    pub log: bool,
    /// Range in transformed units (decades when `log`).
    pub lo: f64,
    pub hi: f64,
}

impl Scale {
    pub fn fit(values: impl Iterator<Item = f64>, log: bool) -> Scale {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values {
            if let Some(x) = transform(v, log) {
                lo = lo.min(x);
                hi = hi.max(x);
            }
        }
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        } else if hi - lo < 1e-12 {
            // One value: show it at the bottom of a short range.
            let pad = if log || lo == 0.0 {
                1.0
            } else {
                0.5 * lo.abs()
            };
            hi = lo + pad;
        }
        Scale { log, lo, hi }
    }

    /// Position of `v` in [0, 1], or None for values the scale cannot show.
    pub fn position(&self, v: f64) -> Option<f64> {
        transform(v, self.log).map(|x| ((x - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0))
    }
}

/// log10 for a log scale (positive values only), identity otherwise.
pub fn transform(v: f64, log: bool) -> Option<f64> {
    if !v.is_finite() || (log && v <= 0.0) {
        None
    } else if log {
        Some(v.log10())
    } else {
        Some(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_ends_and_missing_values() {
        let s = Scale::fit([1e-4, 1e-2, f64::NAN, 0.0].into_iter(), true);
        assert_eq!((s.lo, s.hi), (-4.0, -2.0));
        assert_eq!(s.position(1e-3), Some(0.5));
        assert_eq!(s.position(0.0), None);
        let flat = Scale::fit([2.0, 2.0].into_iter(), false);
        assert!(flat.lo == 2.0 && flat.hi > 2.0);
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
    }
}
