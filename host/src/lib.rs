//! physrc: the co-simulation host. It loads plugins through the C ABI in
//! `interfaces/`, drives them through a trial's phases, fits the linear
//! readout and scores it. It knows nothing of arm physics.

/// A line on stderr for the user, like `eprintln!`, except that a closed or
/// full stderr (`physrc run … 2>&1 | head`) is ignored instead of panicking:
/// progress a reader stopped reading must not stop the work.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}
pub(crate) use say;

pub mod catalog;
pub mod check;
pub mod cli;
pub mod experiment;
pub mod files;
pub mod fmi;
pub mod ipc;
pub mod metrics;
pub mod plugin;
pub mod readout;
pub mod recorded;
pub mod report;
pub mod run;
pub mod scenario;
pub mod signals;
