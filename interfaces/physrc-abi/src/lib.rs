//! physrc-abi: the plugin ABI of physrc, from both sides.
//!
//! * [`ffi`] is the `#[repr(C)]` mirror of `interfaces/include/physrc.h`, used
//!   by the host to load plugins and by anyone writing raw FFI.
//! * The rules every side of the ABI applies, written once: [`lifecycle`]
//!   (legal calls per state), [`dimension`] (the 1.1 length rule), [`raw`]
//!   (pointer-and-count arrays), [`contain`] (no panic crosses into C),
//!   [`Status`], and [`fmi_numbering`] (how an exported FMU numbers
//!   variables). The caller's side (loading a library, typed calls on an
//!   instance) is the `physrc-abi-host` crate.
//! * [`Component`] + [`export_components!`] let a plugin be written in safe
//!   Rust: implement the trait (physics only), list the types in the macro,
//!   and the crate provides the entry symbol, the descriptor tables, the
//!   lifecycle state machine, argument checking and panic containment.
//!
//! ```ignore
//! physrc_abi::export_components!(DelayLine);
//! ```

pub mod c_descriptor;
mod component;
pub mod dimension;
#[doc(hidden)]
pub mod export;
pub mod ffi;
pub mod fmi_numbering;
pub mod int64_pair;
pub mod lifecycle;
mod panic;
pub mod raw;
mod types;
mod values;

pub use component::{Component, ComponentInfo, Variable};
pub use panic::{contain, panic_message};
pub use types::{Causality, Role, Status, VarType};
pub use values::{Layout, Scalar, Slot, Structure, Values};
