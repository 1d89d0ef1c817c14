//! The text of a caught panic, for the export layer's FATAL status and for
//! the host's own panic reports.

use std::any::Any;

/// The message a panic carried (`&str` or `String` payload), or a stand-in.
pub fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}
