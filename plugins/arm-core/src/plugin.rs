//! The physrc component face of the arm: the variable tables of `cc-arm`
//! and `cog-arm` (each offering only the parameters that act on its model),
//! the mapping of parameters onto [`ArmParams`], and [`export_arms!`], which
//! the `arm` plugin crate invokes once to export both components.

use crate::params::{ArmParams, Model, MAX_SECTIONS};
use crate::snapshot::Counters;
use crate::Arm;
pub use physrc_abi;
use physrc_abi::{Causality, ComponentInfo, Role, Values, Variable};

// Value references. Parameters 0.., inputs 100.., outputs 200..
const SECTIONS: u32 = 0;
/// Integral model only: Gauss-Legendre points per section.
const QUAD_ORDER: u32 = 15;
/// COG model only: scale of each section's own inertia.
const COG_BETA: u32 = 16;
/// f64 parameters both models use: (value ref, name, unit, description).
const F64_PARAMS: [(u32, &str, &str, &str); 16] = [
    (1, "radius", "m", "PMA distance from the neutral axis"),
    (2, "length", "m", "unactuated section length L0"),
    (
        3,
        "mass",
        "kg",
        "mass of one section, uniform along its arc",
    ),
    (4, "twist", "rad", "twist between consecutive sections"),
    (
        5,
        "gravity",
        "m/s2",
        "gravity along the base +z axis (the arm hangs)",
    ),
    (6, "stiffness", "N/m", "stiffness k of one PMA"),
    (7, "damping", "N.s/m", "viscous damping d of one PMA"),
    (8, "l_min", "m", "lower end of the free PMA length change"),
    (9, "l_max", "m", "upper end of the free PMA length change"),
    (
        10,
        "wall_stiffness",
        "N/m",
        "stiffness of the smooth walls outside [l_min, l_max]",
    ),
    (
        11,
        "wall_onset",
        "m",
        "penetration over which the wall stiffness ramps up",
    ),
    (
        12,
        "p_deadzone",
        "Pa",
        "pressure dead zone: no force below it",
    ),
    (
        13,
        "p_max",
        "Pa",
        "pressure above which the force saturates",
    ),
    (
        14,
        "piston_radius",
        "m",
        "radius of the area the pressure acts on",
    ),
    (17, "max_step", "s", "largest internal integrator step"),
    (
        18,
        "tolerance",
        "1",
        "local error tolerance of the adaptive integrator (per 1 cm of mean displacement, 0.1 m/s of mean velocity of the arm's material)",
    ),
];
const PRESSURE: u32 = 100;
const TIP: u32 = 200;
const Q: u32 = 201;
const QDOT: u32 = 202;
const KINETIC: u32 = 203;
const POTENTIAL: u32 = 204;
const STEPS: u32 = 205;
const RHS_EVALS: u32 = 206;

fn field(p: &mut ArmParams, vr: u32) -> &mut f64 {
    match vr {
        1 => &mut p.radius,
        2 => &mut p.length,
        3 => &mut p.mass,
        4 => &mut p.twist,
        5 => &mut p.gravity,
        6 => &mut p.stiffness,
        7 => &mut p.damping,
        8 => &mut p.l_min,
        9 => &mut p.l_max,
        10 => &mut p.wall_stiffness,
        11 => &mut p.wall_onset,
        12 => &mut p.p_deadzone,
        13 => &mut p.p_max,
        14 => &mut p.piston_radius,
        17 => &mut p.max_step,
        18 => &mut p.tolerance,
        _ => unreachable!("value reference {vr} is not an f64 arm parameter"),
    }
}

/// The descriptor of an arm component: the shared parameters, then the one
/// that acts only on this model, then the arrays of 3 values per section.
pub fn info(model: Model, id: &str, name: &str, description: &str) -> ComponentInfo {
    let mut defaults = ArmParams::for_model(model);
    let mut variables = vec![Variable::i64(
        "sections",
        SECTIONS,
        Causality::Parameter,
        defaults.sections as i64,
    )
    .structural(1, MAX_SECTIONS as i64)
    .describe(&format!(
        "number of sections N, 1..={MAX_SECTIONS}; the arrays hold 3N values"
    ))];
    for (vr, name, unit, description) in F64_PARAMS {
        variables.push(
            Variable::f64(name, vr, Causality::Parameter, *field(&mut defaults, vr))
                .unit(unit)
                .describe(description),
        );
    }
    variables.push(match model {
        Model::Integral => Variable::i64(
            "quad_order",
            QUAD_ORDER,
            Causality::Parameter,
            defaults.quad_order as i64,
        )
        .describe("Gauss-Legendre points per section for M and the Coriolis term"),
        Model::Cog => Variable::f64(
            "cog_beta",
            COG_BETA,
            Causality::Parameter,
            defaults.cog_beta,
        )
        .unit("1")
        .describe("scale of each section's own inertia about its centre of gravity"),
    });
    let per_section = |name: &str, vr: u32, causality: Causality| {
        Variable::f64s(name, vr, causality, &[0.0; 3]).sized_by(SECTIONS)
    };
    variables.extend([
        per_section("pressure", PRESSURE, Causality::Input)
            .unit("Pa")
            .describe("PMA gauge pressures, section-major: pressure[3i + j] drives PMA j of section i"),
        per_section("tip", TIP, Causality::Output)
            .unit("m")
            .describe("tip position of each section in the base frame: tip[3i..3i+3] = (x, y, z) of section i"),
        per_section("q", Q, Causality::Output).unit("m").describe("PMA length changes"),
        per_section("qdot", QDOT, Causality::Output).unit("m/s").describe("PMA length rates"),
        Variable::f64("kinetic_energy", KINETIC, Causality::Output, 0.0).unit("J"),
        Variable::f64("potential_energy", POTENTIAL, Causality::Output, 0.0)
            .unit("J")
            .describe("gravity + elastic + wall energy"),
        // Cost counters for `physrc bench` (diagnostic; exact in f64 up to 2^53).
        Variable::f64("steps", STEPS, Causality::Output, 0.0)
            .describe("accepted internal integrator steps since initialization"),
        Variable::f64("rhs_evals", RHS_EVALS, Causality::Output, 0.0)
            .describe("integrator evaluations of M, C q̇ and G since initialization (accepted and rejected steps)"),
    ]);
    ComponentInfo {
        id: id.into(),
        name: name.into(),
        version: env!("CARGO_PKG_VERSION").into(),
        description: description.into(),
        role: Role::Model,
        deterministic: true,
        variables,
    }
}

/// A running arm with its pressure buffer.
pub struct ArmInstance {
    arm: Arm,
    pressures: Vec<f64>,
}

impl ArmInstance {
    pub fn build(model: Model, params: &Values) -> Result<ArmInstance, String> {
        let mut p = ArmParams::for_model(model);
        let sections = params.i64(SECTIONS);
        if !(1..=MAX_SECTIONS as i64).contains(&sections) {
            return Err(format!(
                "parameter 'sections' must be in 1..={MAX_SECTIONS}, got {sections}"
            ));
        }
        p.sections = sections as usize;
        match model {
            Model::Integral => {
                let quad = params.i64(QUAD_ORDER);
                p.quad_order = usize::try_from(quad)
                    .map_err(|_| format!("parameter 'quad_order' must be positive, got {quad}"))?;
            }
            Model::Cog => p.cog_beta = params.f64(COG_BETA),
        }
        for (vr, _, _, _) in F64_PARAMS {
            *field(&mut p, vr) = params.f64(vr);
        }
        let dof = p.dof();
        let arm = Arm::new(p, model).map_err(|e| e.to_string())?;
        Ok(ArmInstance {
            arm,
            pressures: vec![0.0; dof],
        })
    }

    pub fn step(&mut self, vars: &Values, h: f64) -> Result<(), String> {
        self.pressures.copy_from_slice(vars.f64s(PRESSURE));
        self.arm.step(&self.pressures, h).map_err(|e| e.to_string())
    }

    pub fn write_outputs(&self, vars: &mut Values) {
        vars.f64s_mut(TIP).copy_from_slice(self.arm.tips());
        vars.f64s_mut(Q).copy_from_slice(self.arm.q());
        vars.f64s_mut(QDOT).copy_from_slice(self.arm.qdot());
        let (kinetic, potential) = self.arm.energies();
        vars.f64s_mut(KINETIC)[0] = kinetic;
        vars.f64s_mut(POTENTIAL)[0] = potential;
        let stats = self.arm.stats();
        vars.f64s_mut(STEPS)[0] = stats.accepted as f64;
        vars.f64s_mut(RHS_EVALS)[0] = stats.evals as f64;
    }

    /// The arm's state, then the `steps` and `rhs_evals` counters.
    pub fn save_state(&self, out: &mut Vec<f64>) {
        out.extend(self.arm.state_vec());
        out.extend(Counters::of(self.arm.stats()).encode());
    }

    pub fn load_state(&mut self, state: &[f64]) -> Result<(), String> {
        let n = self.arm.state_len();
        if state.len() != n + Counters::LEN {
            return Err(format!(
                "state needs {} values, got {}",
                n + Counters::LEN,
                state.len()
            ));
        }
        let counters = Counters::decode(&state[n..], n)?;
        self.arm.set_state(&state[..n]).map_err(|e| e.to_string())?;
        self.arm.set_stats(counters.stats());
        Ok(())
    }
}

/// `cc-arm`'s descriptor text.
pub const CC_ARM: (&str, &str) = (
    "Soft continuum arm, integral-Lagrangian",
    "Pneumatic multisection soft continuum arm hanging from a fixed base (three sections by \
     default): constant-curvature sections, mass distributed along each arc (M and Coriolis \
     terms by Gauss-Legendre quadrature), linear PMA stiffness and damping, pressure dead zone \
     and saturation. Inputs are the PMA gauge pressures (Pa); outputs the tip of every section \
     in the base frame.",
);

/// `cog-arm`'s descriptor text.
pub const COG_ARM: (&str, &str) = (
    "Soft continuum arm, lumped centre-of-gravity masses",
    "The cc-arm kinematics, elasticity, damping and actuation, with each section's mass lumped \
     at its centre of gravity (self-terms scaled by cog_beta). Same statics as cc-arm, cheaper \
     dynamics.",
);

/// Define both arm components in the calling crate and export them as
/// its physrc entry (a trait impl must live beside its type, so the types
/// are made there): `physrc_arm::export_arms!();`.
#[macro_export]
macro_rules! export_arms {
    () => {
        $crate::export_arms!(@one CcArm, $crate::Model::Integral, "cc-arm", $crate::plugin::CC_ARM);
        $crate::export_arms!(@one CogArm, $crate::Model::Cog, "cog-arm", $crate::plugin::COG_ARM);
        $crate::plugin::physrc_abi::export_components!(CcArm, CogArm);
    };
    (@one $ty:ident, $model:expr, $id:literal, $text:expr) => {
        pub struct $ty($crate::plugin::ArmInstance);

        impl $crate::plugin::physrc_abi::Component for $ty {
            fn info() -> $crate::plugin::physrc_abi::ComponentInfo {
                $crate::plugin::info($model, $id, $text.0, $text.1)
            }
            fn build(
                params: &$crate::plugin::physrc_abi::Values,
                _start_time: f64,
            ) -> Result<Self, String> {
                $crate::plugin::ArmInstance::build($model, params).map($ty)
            }
            fn step(
                &mut self,
                vars: &$crate::plugin::physrc_abi::Values,
                _t: f64,
                h: f64,
            ) -> Result<(), String> {
                self.0.step(vars, h)
            }
            fn write_outputs(&self, vars: &mut $crate::plugin::physrc_abi::Values) {
                self.0.write_outputs(vars)
            }
            fn supports_state() -> bool {
                true
            }
            fn save_state(&self, out: &mut Vec<f64>) -> bool {
                self.0.save_state(out);
                true
            }
            fn load_state(&mut self, state: &[f64]) -> Result<(), String> {
                self.0.load_state(state)
            }
        }
    };
}
