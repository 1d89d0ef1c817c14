//! The physrc component face of the arm, shared by the `cc-arm` and
//! `cog-arm` plugin crates (feature `plugin`): the variable table, the
//! mapping of parameters onto [`ArmParams`], and [`export_arm!`], which
//! each plugin crate invokes once with its model.

use crate::params::{ArmParams, Model, MAX_DOF, MAX_SECTIONS};
use crate::Arm;
pub use physrc_abi;
use physrc_abi::{Causality, ComponentInfo, Role, Values, Variable};

// Value references. Parameters 0.., inputs 100.., outputs 200..
const SECTIONS: u32 = 0;
const QUAD_ORDER: u32 = 15;
/// f64 parameters: (value ref, name, unit, description).
const F64_PARAMS: [(u32, &str, &str, &str); 17] = [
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
    (
        16,
        "cog_beta",
        "1",
        "scale of each section's own inertia (cog-arm only)",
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
        16 => &mut p.cog_beta,
        17 => &mut p.max_step,
        18 => &mut p.tolerance,
        _ => unreachable!("value reference {vr} is not an f64 arm parameter"),
    }
}

/// The descriptor of an arm component.
pub fn info(model: Model, id: &str, name: &str, description: &str) -> ComponentInfo {
    let mut defaults = ArmParams::for_model(model);
    let mut variables = vec![
        Variable::i64("sections", SECTIONS, Causality::Parameter, defaults.sections as i64)
            .describe(&format!("number of sections N, 1..={MAX_SECTIONS}; arrays hold 3·{MAX_SECTIONS} values, those beyond 3N stay 0")),
        Variable::i64("quad_order", QUAD_ORDER, Causality::Parameter, defaults.quad_order as i64)
            .describe("Gauss-Legendre points per section for M and the Coriolis term"),
    ];
    for (vr, name, unit, description) in F64_PARAMS {
        variables.push(
            Variable::f64(name, vr, Causality::Parameter, *field(&mut defaults, vr))
                .unit(unit)
                .describe(description),
        );
    }
    variables.extend([
        Variable::f64s("pressure", PRESSURE, Causality::Input, &[0.0; MAX_DOF])
            .unit("Pa")
            .describe("PMA gauge pressures, section-major: pressure[3i + j] drives PMA j of section i"),
        Variable::f64s("tip", TIP, Causality::Output, &[0.0; MAX_DOF])
            .unit("m")
            .describe("tip position of each section in the base frame: tip[3i..3i+3] = (x, y, z) of section i"),
        Variable::f64s("q", Q, Causality::Output, &[0.0; MAX_DOF]).unit("m").describe("PMA length changes"),
        Variable::f64s("qdot", QDOT, Causality::Output, &[0.0; MAX_DOF]).unit("m/s").describe("PMA length rates"),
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
        let quad = params.i64(QUAD_ORDER);
        p.quad_order = usize::try_from(quad)
            .map_err(|_| format!("parameter 'quad_order' must be positive, got {quad}"))?;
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
        let n = self.pressures.len();
        self.pressures.copy_from_slice(&vars.f64s(PRESSURE)[..n]);
        self.arm.step(&self.pressures, h).map_err(|e| e.to_string())
    }

    pub fn write_outputs(&self, vars: &mut Values) {
        let n = self.pressures.len();
        vars.f64s_mut(TIP)[..n].copy_from_slice(self.arm.tips());
        vars.f64s_mut(Q)[..n].copy_from_slice(self.arm.q());
        vars.f64s_mut(QDOT)[..n].copy_from_slice(self.arm.qdot());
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
        let stats = self.arm.stats();
        out.extend([stats.accepted as f64, stats.evals as f64]);
    }

    pub fn load_state(&mut self, state: &[f64]) -> Result<(), String> {
        let n = self.arm.state_len();
        if state.len() != n + 2 {
            return Err(format!("state needs {} values, got {}", n + 2, state.len()));
        }
        let count = |i: usize, name: &str| {
            let v = state[n + i];
            if v.is_finite() && v >= 0.0 && v.fract() == 0.0 {
                Ok(v as u64)
            } else {
                Err(format!(
                    "state value {}: counter '{name}' must be a whole number >= 0, got {v}",
                    n + i
                ))
            }
        };
        let (accepted, evals) = (count(0, "steps")?, count(1, "rhs_evals")?);
        self.arm.set_state(&state[..n]).map_err(|e| e.to_string())?;
        self.arm.set_stats(crate::integrator::Stats {
            accepted,
            evals,
            ..Default::default()
        });
        Ok(())
    }
}

/// Define and export an arm plugin: `export_arm!(CcArm, Model::Integral, "cc-arm", "name", "description")`.
#[macro_export]
macro_rules! export_arm {
    ($ty:ident, $model:expr, $id:literal, $name:literal, $description:expr) => {
        pub struct $ty($crate::plugin::ArmInstance);

        impl $crate::plugin::physrc_abi::Component for $ty {
            fn info() -> $crate::plugin::physrc_abi::ComponentInfo {
                $crate::plugin::info($model, $id, $name, $description)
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

        $crate::plugin::physrc_abi::export_components!($ty);
    };
}
