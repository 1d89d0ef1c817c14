//! Panics at the C boundary: a panic must never unwind into the caller's C
//! frames (that aborts the process), so every side of the ABI that runs
//! Rust behind an `extern "C"` function runs it through [`contain`].

use std::any::Any;
use std::panic::{catch_unwind, AssertUnwindSafe};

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

/// Run `body`, turning a panic into `Err` with its message. The caller
/// decides what a panic leaves usable (the export layer and the FMU import
/// poison the instance: FATAL from then on).
pub fn contain<T>(body: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(body)).map_err(|payload| panic_message(&*payload))
}
