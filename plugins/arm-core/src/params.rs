//! Physical constants and solver settings of the arm, with the defaults of
//! docs/arm.md (Torres, Nakajima & Godage 2018; Godage et al. 2016), and their
//! validation.

use crate::error::ArmError;

/// Largest number of sections the fixed-size workspaces are sized for.
pub const MAX_SECTIONS: usize = 4;
/// Largest number of joint variables (3 PMAs per section).
pub const MAX_DOF: usize = 3 * MAX_SECTIONS;
/// Largest Gauss–Legendre order accepted.
pub const MAX_QUAD_ORDER: usize = 16;

/// Which mass distribution the dynamics uses (the integral and centre-of-gravity models of docs/architecture.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// `cc-arm`: mass spread uniformly along each section's arc; M and the
    /// Coriolis term are integrated along the arc by Gauss–Legendre.
    Integral,
    /// `cog-arm`: each section's mass lumped at its centre of gravity
    /// (Godage et al. 2019), optionally with the self-terms scaled by β.
    Cog,
}

/// Every constant of the arm model. All lengths in m, masses in kg,
/// pressures in Pa (gauge), forces in N, times in s.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmParams {
    /// Number of serially attached sections (default 3). 1..=MAX_SECTIONS.
    pub sections: usize,
    /// Radial distance of the PMAs from the neutral axis (default 0.0125 m).
    pub radius: f64,
    /// Unactuated section length L0 (paper §II-A: 0.15 m).
    pub length: f64,
    /// Mass of one section, uniform along its arc (paper §II-A: 0.13 kg).
    pub mass: f64,
    /// Twist about the local z axis between consecutive sections
    /// (paper §II-A: 60° joint offset = π/3).
    pub twist: f64,
    /// Gravitational acceleration along the base +z axis: the arm hangs
    /// (default 9.81 m/s²).
    pub gravity: f64,
    /// Stiffness of one PMA (default 1550 N/m, i.e. 0.065 m at 500 kPa above
    /// the dead zone on an 8 mm piston).
    pub stiffness: f64,
    /// Viscous damping of one PMA, D = d·I (default 100 N·s/m; it sets the
    /// arm's memory).
    pub damping: f64,
    /// Lower end of the free PMA length change (default −0.01 m).
    pub l_min: f64,
    /// Upper end of the free PMA length change (default 0.075 m).
    pub l_max: f64,
    /// Final stiffness of the walls outside [l_min, l_max] (safeguard, not
    /// part of normal motion; 1e5 N/m ≈ 65 × the PMA stiffness).
    pub wall_stiffness: f64,
    /// Penetration over which the wall stiffness ramps linearly from 0 to
    /// `wall_stiffness` (the wall force is C¹, its energy C²; 1 mm).
    pub wall_onset: f64,
    /// Pressure dead zone: below it a PMA does not extend (paper §II-B: 100 kPa).
    pub p_deadzone: f64,
    /// Pressure above which the force saturates (paper §II-B: 600 kPa).
    pub p_max: f64,
    /// Radius of the area the pressure acts on (paper §III-B: r = 8 mm).
    pub piston_radius: f64,
    /// Gauss–Legendre points per section for M and the Coriolis term of the
    /// integral model (5: M within 1e-5 of the exact integral even at the
    /// extreme bends allowed by the walls; see the `dynamics` tests).
    pub quad_order: usize,
    /// Scale of each section's own (relative-motion) inertia in the CoG model
    /// (1 = plain lumped mass). Ignored by the integral model.
    pub cog_beta: f64,
    /// Local error tolerance of the adaptive integrator, relative to 1 cm of
    /// mean displacement and 0.1 m/s of mean velocity of the arm's material
    /// (see `integrator`).
    pub tolerance: f64,
    /// Largest internal step of the integrator (s).
    pub max_step: f64,
}

impl Default for ArmParams {
    fn default() -> Self {
        Self {
            sections: 3,
            radius: 0.0125,
            length: 0.15,
            mass: 0.13,
            twist: std::f64::consts::FRAC_PI_3,
            gravity: 9.81,
            stiffness: 1550.0,
            damping: 100.0,
            l_min: -0.01,
            l_max: 0.075,
            wall_stiffness: 1e5,
            wall_onset: 1e-3,
            p_deadzone: 100e3,
            p_max: 600e3,
            piston_radius: 8e-3,
            quad_order: 5,
            cog_beta: 1.0,
            tolerance: DEFAULT_TOLERANCE,
            max_step: DEFAULT_MAX_STEP,
        }
    }
}

/// Default step cap (s): 0.025 before the hybrid method; 0.03 saves 5–10 %
/// of the evaluations at τ ≥ 2 s within the accuracy bound (docs/arm-profile.md).
pub const DEFAULT_MAX_STEP: f64 = 0.03;
/// Default local error tolerance (integral model): the loosest at which the
/// paper sweep's capacities and NARMA errors lie within one standard error
/// of a converged run (tolerance 1e-7, same seeds). 1e-3 does not: C_3 at
/// τ = 0.25 s moved 1.3 standard errors (docs/convergence/README.md); see
/// the `accuracy` test for the trajectory error it buys.
pub const DEFAULT_TOLERANCE: f64 = 3e-4;
/// Default local error tolerance of the CoG model (see [`ArmParams::for_model`]).
pub const DEFAULT_TOLERANCE_COG: f64 = 1.2e-4;

impl ArmParams {
    /// Defaults for a model. Same physics; the lumped-mass model gets an ~8×
    /// tighter integrator tolerance because its modes are stiffer (M
    /// eigenvalues down to 5e-4 kg, undamped modes up to ~270 Hz vs 95 Hz):
    /// at 3e-4 its worst readout node on the paper input was 1.3e-3 off.
    pub fn for_model(model: Model) -> Self {
        match model {
            Model::Integral => Self::default(),
            Model::Cog => Self {
                tolerance: DEFAULT_TOLERANCE_COG,
                ..Self::default()
            },
        }
    }

    /// Number of joint variables (= number of pressure inputs), 3N.
    pub fn dof(&self) -> usize {
        3 * self.sections
    }

    /// Checks every field; the error names the field and what is wrong.
    pub fn validate(&self) -> Result<(), ArmError> {
        let bad =
            |field: &'static str, reason: String| Err(ArmError::InvalidParam { field, reason });
        if self.sections == 0 || self.sections > MAX_SECTIONS {
            return bad(
                "sections",
                format!("must be in 1..={MAX_SECTIONS}, got {}", self.sections),
            );
        }
        let positive: [(&'static str, f64); 11] = [
            ("tolerance", self.tolerance),
            ("radius", self.radius),
            ("length", self.length),
            ("mass", self.mass),
            ("stiffness", self.stiffness),
            ("wall_stiffness", self.wall_stiffness),
            ("wall_onset", self.wall_onset),
            ("piston_radius", self.piston_radius),
            ("max_step", self.max_step),
            ("cog_beta", self.cog_beta),
            ("p_max", self.p_max),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, format!("must be finite and > 0, got {v}"));
            }
        }
        let non_negative: [(&'static str, f64); 3] = [
            ("gravity", self.gravity),
            ("damping", self.damping),
            ("p_deadzone", self.p_deadzone),
        ];
        for (field, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, format!("must be finite and >= 0, got {v}"));
            }
        }
        if !self.twist.is_finite() {
            return bad("twist", format!("must be finite, got {}", self.twist));
        }
        if !(self.l_min.is_finite()
            && self.l_max.is_finite()
            && self.l_min < 0.0
            && self.l_max > 0.0)
        {
            return bad(
                "l_min/l_max",
                format!(
                    "need l_min < 0 < l_max (both finite), got [{}, {}]",
                    self.l_min, self.l_max
                ),
            );
        }
        if self.l_min <= -self.length {
            return bad(
                "l_min",
                format!("must be > -length ({}), got {}", -self.length, self.l_min),
            );
        }
        if self.p_max <= self.p_deadzone {
            return bad(
                "p_max",
                format!(
                    "must exceed p_deadzone ({}), got {}",
                    self.p_deadzone, self.p_max
                ),
            );
        }
        if self.quad_order == 0 || self.quad_order > MAX_QUAD_ORDER {
            return bad(
                "quad_order",
                format!("must be in 1..={MAX_QUAD_ORDER}, got {}", self.quad_order),
            );
        }
        Ok(())
    }

    /// Largest PMA force, π r_p² (p_max − p_dz) (N).
    pub fn max_force(&self) -> f64 {
        std::f64::consts::PI
            * self.piston_radius
            * self.piston_radius
            * (self.p_max - self.p_deadzone)
    }
}
