//! The FFI side of a Rust plugin, reached only through
//! [`export_components!`](crate::export_components). One module per job:
//! [`tables`] builds the static descriptor tables, [`instance`] holds an
//! instance's state and the call guard, [`access`] is the one generic
//! get/set, [`calls`] the lifecycle functions, [`snapshot`] the state
//! snapshots.

mod access;
mod calls;
mod instance;
mod snapshot;
mod tables;

pub use tables::Built;

use crate::component::Component;
use crate::ffi;
use std::panic::catch_unwind;
use std::ptr;

/// Implemented by the export macro for each listed component type, giving
/// the generic FFI functions access to that type's static tables.
pub trait Exported: Component {
    fn built() -> &'static Built;
}

/// Factory lookup used by the macro: the component table of `C`, or NULL if
/// building its descriptor panicked.
pub fn component_ptr<C: Exported>() -> *const ffi::physrc_component_t {
    catch_unwind(|| C::built().component()).unwrap_or(ptr::null())
}

/// Export the listed [`Component`] types as this library's physrc entry.
///
/// ```ignore
/// physrc_abi::export_components!(DelayLine, RandomInput);
/// ```
#[macro_export]
macro_rules! export_components {
    ($($component:ty),+ $(,)?) => {
        $(
            impl $crate::export::Exported for $component {
                fn built() -> &'static $crate::export::Built {
                    static CELL: ::std::sync::OnceLock<$crate::export::Built> = ::std::sync::OnceLock::new();
                    CELL.get_or_init($crate::export::Built::new::<$component>)
                }
            }
        )+

        #[no_mangle]
        pub extern "C" fn physrc_get_entry() -> *const $crate::ffi::physrc_entry_t {
            extern "C" fn component_count() -> u32 {
                [$($crate::export::component_ptr::<$component> as fn() -> _),+].len() as u32
            }
            extern "C" fn component(index: u32) -> *const $crate::ffi::physrc_component_t {
                let table = [$($crate::export::component_ptr::<$component> as fn() -> _),+];
                match table.get(index as usize) {
                    Some(get) => get(),
                    None => ::std::ptr::null(),
                }
            }
            static ENTRY: $crate::ffi::physrc_entry_t = $crate::ffi::physrc_entry_t {
                struct_size: ::std::mem::size_of::<$crate::ffi::physrc_entry_t>() as u32,
                abi_version: $crate::ffi::physrc_version_t {
                    major: $crate::ffi::PHYSRC_ABI_MAJOR,
                    minor: $crate::ffi::PHYSRC_ABI_MINOR,
                    patch: $crate::ffi::PHYSRC_ABI_PATCH,
                },
                component_count: Some(component_count),
                component: Some(component),
            };
            &ENTRY
        }
    };
}
