//! Checks of numeric command-line values shared by several subcommands, so
//! an absurd value is one clear line, never a panic further down.

use anyhow::bail;
use std::time::Duration;

/// The longest duration accepted anywhere (30 days): long enough for any
/// trial or check, short enough that a deadline `now + limit` never
/// overflows the clock.
pub const MAX_SECONDS: f64 = 30.0 * 24.0 * 3600.0;

/// `s` seconds as a duration, for the option or key named `what`.
pub fn seconds(what: &str, s: f64) -> anyhow::Result<Duration> {
    if !(s.is_finite() && s > 0.0) {
        bail!("{what} must be a number of seconds > 0, got {s}");
    }
    if s > MAX_SECONDS {
        bail!("{what} must be at most {MAX_SECONDS} s (30 days), got {s:e}");
    }
    Ok(Duration::from_secs_f64(s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_refuse_nonsense_without_panicking() {
        assert_eq!(seconds("--x", 1.5).unwrap(), Duration::from_millis(1500));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e300, MAX_SECONDS * 2.0] {
            let e = seconds("--x", bad).unwrap_err().to_string();
            assert!(e.starts_with("--x must be"), "{e}");
        }
    }
}
