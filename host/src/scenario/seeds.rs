//! Content hashing and seeds: the scenario's hash over everything that
//! decides results, and each trial's seed from (scenario seed, point,
//! trial) alone, so results do not depend on thread count, order,
//! sharding or resumption.

use super::{Point, Scenario};

/// The parts of a scenario file that do not decide results.
pub const UNHASHED: &[&str] = &[
    "output",
    "sweep",
    "name",
    "description",
    "run",
    "dump",
    "report",
];

/// The content hash of a scenario's TOML table, as 16 hex digits.
pub(super) fn content_hash(raw: &toml::Table) -> String {
    let mut hashed = raw.clone();
    for key in UNHASHED {
        hashed.remove(*key);
    }
    format!(
        "{:016x}",
        fnv1a(
            serde_json::to_string(&hashed)
                .unwrap_or_default()
                .as_bytes()
        )
    )
}

impl Scenario {
    /// The seed of trial `trial` at `point`: a function of the scenario
    /// seed (the point's, when the grid sweeps `seed`), the point's other
    /// values and the trial index only, so it does not depend on thread
    /// count, order, sharding or resumption.
    pub fn trial_seed(&self, point: &Point, trial: u32) -> u64 {
        let mut h = fnv1a(point.seed_label().as_bytes()) ^ point.spec.seed.rotate_left(17);
        h ^= (trial as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        physrc_prng::splitmix64(&mut h)
    }
}

/// FNV-1a, 64 bit: a stable content hash (not for security).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}
