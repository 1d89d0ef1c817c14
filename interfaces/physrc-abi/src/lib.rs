//! physrc-abi: the plugin ABI of physrc, from both sides.
//!
//! * [`ffi`] is the `#[repr(C)]` mirror of `interfaces/include/physrc.h`, used
//!   by the host to load plugins and by anyone writing raw FFI.
//! * [`Component`] + [`export_components!`] let a plugin be written in safe
//!   Rust: implement the trait (physics only), list the types in the macro,
//!   and the crate provides the entry symbol, the descriptor tables, the
//!   lifecycle state machine, argument checking and panic containment.
//!
//! ```ignore
//! physrc_abi::export_components!(DelayLine);
//! ```

mod component;
#[doc(hidden)]
pub mod export;
pub mod ffi;
pub mod int64_pair;
pub mod lifecycle;
mod panic;
mod types;
mod values;

pub use component::{Component, ComponentInfo, Variable};
pub use panic::panic_message;
pub use types::{Causality, Role, Status, VarType};
pub use values::{Layout, Scalar, Slot, Structure, Values};
