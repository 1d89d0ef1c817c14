//! Physics of the pneumatically actuated multisection continuum arm of
//! Torres, Nakajima & Godage (2018), shared by the `cc-arm` (integral
//! Lagrangian, [`Model::Integral`]) and `cog-arm` (lumped CoG masses,
//! [`Model::Cog`]) plugins. See docs/architecture.md, "The arm model", and docs/arm.md.
//!
//! ```
//! use physrc_arm::{Arm, ArmParams, Model};
//! let mut arm = Arm::new(ArmParams::default(), Model::Integral).unwrap();
//! let p = [300e3, 100e3, 100e3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
//! arm.step(&p, 0.0125).unwrap();
//! assert_eq!(arm.tips().len(), 9);
//! ```

// Dense small-matrix code reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

pub mod accuracy;
pub mod arm;
pub mod drive;
pub mod dynamics;
pub mod error;
pub mod forces;
pub mod hold;
pub mod integrator;
pub mod kinematics;
pub mod lift;
pub mod linalg;
pub mod linearize;
pub mod params;
#[cfg(feature = "plugin")]
pub mod plugin;
pub mod quadrature;
pub mod series;
pub mod snapshot;
pub mod statics;
pub mod stepper;
pub mod system;
pub mod tableau;

pub use arm::Arm;
pub use error::ArmError;
pub use params::{ArmParams, Model, MAX_SECTIONS};
