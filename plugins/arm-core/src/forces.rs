//! Non-inertial generalized forces on the PMA lengths: springs, walls and
//! pressure actuation (damping is the constant D = d·I).

use crate::params::ArmParams;

/// Elastic + wall model of one PMA.
#[derive(Clone, Copy, Debug)]
pub struct Springs {
    k: f64,
    l_min: f64,
    l_max: f64,
    kw: f64,
    onset: f64,
}

impl Springs {
    /// From the arm parameters.
    pub fn new(p: &ArmParams) -> Self {
        Self {
            k: p.stiffness,
            l_min: p.l_min,
            l_max: p.l_max,
            kw: p.wall_stiffness,
            onset: p.wall_onset,
        }
    }

    /// Wall penetration δ ≥ 0 and its sign (+1 above l_max, −1 below l_min).
    #[inline(always)]
    fn penetration(&self, l: f64) -> (f64, f64) {
        if l > self.l_max {
            (l - self.l_max, 1.0)
        } else if l < self.l_min {
            (self.l_min - l, -1.0)
        } else {
            (0.0, 0.0)
        }
    }

    /// Restoring force K(l) = k l + wall(l) (N), and its derivative dK/dl.
    /// The wall force is k_w δ²/(2 δ_s) for δ ≤ δ_s and k_w (δ − δ_s/2) beyond:
    /// its stiffness ramps linearly over the onset δ_s, so it is C¹.
    #[inline(always)]
    pub fn force(&self, l: f64) -> (f64, f64) {
        let (d, sign) = self.penetration(l);
        if d == 0.0 {
            return (self.k * l, self.k);
        }
        let (f, kd) = if d <= self.onset {
            (
                self.kw * d * d / (2.0 * self.onset),
                self.kw * d / self.onset,
            )
        } else {
            (self.kw * (d - 0.5 * self.onset), self.kw)
        };
        (self.k * l + sign * f, self.k + kd)
    }

    /// Elastic energy ½ k l² plus the wall energy (J).
    pub fn energy(&self, l: f64) -> f64 {
        let (d, _) = self.penetration(l);
        let wall = if d <= self.onset {
            self.kw * d * d * d / (6.0 * self.onset)
        } else {
            self.kw * (self.onset * self.onset / 6.0 + 0.5 * d * (d - self.onset))
        };
        0.5 * self.k * l * l + wall
    }

    /// Wall part of the energy only (J).
    pub fn wall_energy(&self, l: f64) -> f64 {
        self.energy(l) - 0.5 * self.k * l * l
    }
}

/// PMA force from gauge pressure: π r_p² clamp(p − p_dz, 0, p_max − p_dz).
#[inline]
pub fn actuation_force(p: &ArmParams, pressure: f64) -> f64 {
    let area = std::f64::consts::PI * p.piston_radius * p.piston_radius;
    area * (pressure - p.p_deadzone).clamp(0.0, p.p_max - p.p_deadzone)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_force_is_gradient_of_energy_and_continuous() {
        let s = Springs::new(&ArmParams::default());
        // Not exactly at l_min/l_max: the stiffness has a kink there (FD is O(e) off).
        for &l in &[
            -0.02, -0.0105, -0.0099, 0.0, 0.05, 0.0751, 0.0755, 0.076, 0.08,
        ] {
            let e = 1e-7;
            let fd = (s.energy(l + e) - s.energy(l - e)) / (2.0 * e);
            let (f, k) = s.force(l);
            assert!(
                (fd - f).abs() < 1e-5 * (1.0 + f.abs()),
                "l = {l}: {fd} vs {f}"
            );
            let kd = (s.force(l + e).0 - s.force(l - e).0) / (2.0 * e);
            assert!((kd - k).abs() < 1e-3 * k, "l = {l}: {kd} vs {k}");
        }
        // Force and stiffness are continuous at the wall onsets.
        for &w in &[-0.01, 0.075, -0.011, 0.076] {
            let (a, ka) = s.force(w - 1e-12);
            let (b, kb) = s.force(w + 1e-12);
            assert!(
                (a - b).abs() < 1e-6 && (ka - kb).abs() < 1e-3,
                "jump at {w}"
            );
        }
    }

    #[test]
    fn actuation_has_dead_zone_and_saturation() {
        let p = ArmParams::default();
        assert_eq!(actuation_force(&p, 50e3), 0.0);
        assert_eq!(actuation_force(&p, 100e3), 0.0);
        let f = actuation_force(&p, 600e3);
        assert!((f - std::f64::consts::PI * 64e-6 * 500e3).abs() < 1e-9);
        assert_eq!(actuation_force(&p, 900e3), f);
        // Default stiffness: 0.065 m extension at 500 kPa above the dead zone (docs/arm.md).
        assert!((f / p.stiffness - 0.065).abs() < 1e-3);
    }
}
