//! Stopping a run cleanly on SIGINT or SIGTERM: the first signal sets a
//! flag (no new trials start, those in flight finish and are recorded), a
//! second one exits at once with [`INTERRUPTED_EXIT`].

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Exit status of a run stopped by SIGINT or SIGTERM.
pub const INTERRUPTED_EXIT: i32 = 130;

/// The flag set by SIGINT/SIGTERM: workers stop taking jobs and the trials
/// in flight finish. A second signal exits at once (status 130); the trial
/// log stays resumable either way.
pub fn install_interrupt_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // Order matters: the shutdown is armed by the flag the next line sets.
        let _ = signal_hook::flag::register_conditional_shutdown(
            signal,
            INTERRUPTED_EXIT,
            Arc::clone(&flag),
        );
        let _ = signal_hook::flag::register(signal, Arc::clone(&flag));
    }
    flag
}
