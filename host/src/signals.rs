//! Names of signals and of how a child process ended, in one place for the
//! run's workers, the conformance checker and the library probe. The
//! numbers come from `libc`, so the names are right on every Unix (SIGBUS
//! is 7 on Linux, 10 on macOS).

/// The signal's name ("SIGSEGV"), or "unknown signal".
pub fn name(signal: i32) -> &'static str {
    #[cfg(unix)]
    {
        const NAMES: &[(i32, &str)] = &[
            (libc::SIGHUP, "SIGHUP"),
            (libc::SIGINT, "SIGINT"),
            (libc::SIGQUIT, "SIGQUIT"),
            (libc::SIGILL, "SIGILL"),
            (libc::SIGTRAP, "SIGTRAP"),
            (libc::SIGABRT, "SIGABRT"),
            (libc::SIGBUS, "SIGBUS"),
            (libc::SIGFPE, "SIGFPE"),
            (libc::SIGKILL, "SIGKILL"),
            (libc::SIGSEGV, "SIGSEGV"),
            (libc::SIGPIPE, "SIGPIPE"),
            (libc::SIGALRM, "SIGALRM"),
            (libc::SIGTERM, "SIGTERM"),
            (libc::SIGXCPU, "SIGXCPU"),
            (libc::SIGXFSZ, "SIGXFSZ"),
            (libc::SIGSYS, "SIGSYS"),
        ];
        NAMES
            .iter()
            .find(|(n, _)| *n == signal)
            .map_or("unknown signal", |(_, name)| name)
    }
    #[cfg(not(unix))]
    {
        let _ = signal;
        "unknown signal"
    }
}

/// The signal that ended a process, if one did.
pub fn of(status: &std::process::ExitStatus) -> Option<i32> {
    #[cfg(unix)]
    {
        std::os::unix::process::ExitStatusExt::signal(status)
    }
    #[cfg(not(unix))]
    {
        let _ = status;
        None
    }
}

/// What a signal usually means for a trial, where it says more than its name.
fn meaning(signal: i32) -> &'static str {
    #[cfg(unix)]
    {
        match signal {
            libc::SIGKILL => ": killed from outside, e.g. by the out-of-memory killer",
            libc::SIGXCPU => ": CPU time limit",
            _ => "",
        }
    }
    #[cfg(not(unix))]
    {
        let _ = signal;
        ""
    }
}

/// "crashed with signal 11 (SIGSEGV)" or "exited with status 3".
pub fn describe_exit(status: &std::process::ExitStatus) -> String {
    if let Some(sig) = of(status) {
        return format!("crashed with signal {sig} ({}{})", name(sig), meaning(sig));
    }
    match status.code() {
        Some(c) => format!("exited with status {c}"),
        None => "ended abnormally".into(),
    }
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;
    use std::os::unix::process::ExitStatusExt;

    #[test]
    fn signals_are_named_by_their_platform_numbers() {
        assert_eq!(name(libc::SIGSEGV), "SIGSEGV");
        assert_eq!(name(libc::SIGBUS), "SIGBUS");
        assert_eq!(name(12345), "unknown signal");
        let signalled = std::process::ExitStatus::from_raw;
        assert_eq!(
            describe_exit(&signalled(libc::SIGABRT)),
            format!("crashed with signal {} (SIGABRT)", libc::SIGABRT)
        );
        assert!(describe_exit(&signalled(libc::SIGKILL)).contains("(SIGKILL: killed from outside"));
        assert_eq!(describe_exit(&signalled(3 << 8)), "exited with status 3");
    }
}
