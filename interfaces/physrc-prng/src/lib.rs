//! `physrc-prng`: the one pseudo-random number generator of physrc, used by
//! the seeded plugins (`random-input`, `esn`), the host (trial weights, the
//! checker's drive signals) and the tests (synthetic data, the ABI fuzzer).
//!
//! The generator is xoshiro256** (Blackman & Vigna, 2018): 256 bits of state,
//! period 2^256 − 1, passes BigCrush and PractRand, and four 64-bit words of
//! state are easy to snapshot. A 64-bit seed is expanded to the 256-bit state
//! with splitmix64, as the authors recommend. splitmix64 is a bijective mixer
//! of an arithmetic sequence, so distinct seeds give unrelated starting points
//! in the 2^256 cycle: overlap between streams of any practical length has
//! negligible probability, which is what "different seeds give independent
//! streams" means here.
//!
//! The stream is fixed by this file alone (no dependency whose algorithm
//! could change under us), so a seed reproduces the same numbers forever;
//! the tests pin it to the published reference outputs.

/// One step of splitmix64: advances `state` and returns the next output.
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// splitmix64 as a small generator of its own: for test data, call
/// sequences and drive signals, where 64 bits of state are plenty and a
/// stream that can be restarted from any seed is all that is needed.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        splitmix64(&mut self.0)
    }

    /// Uniform on [0, 1) from the top 53 bits.
    pub fn next_f64(&mut self) -> f64 {
        to_unit(self.next_u64())
    }
}

/// splitmix64's output for one key without keeping a stream: a value that
/// depends only on `key`, so any position can be regenerated on its own.
pub fn mix(key: u64) -> u64 {
    let mut state = key;
    splitmix64(&mut state)
}

/// The top 53 bits of `bits` as a uniform number in [0, 1).
pub fn to_unit(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Number of f64 words [`Xoshiro256StarStar::save`] writes.
pub const STATE_WORDS: usize = 8;

/// xoshiro256** generator.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Xoshiro256StarStar {
    s: [u64; 4],
}

impl Xoshiro256StarStar {
    /// The generator for a 64-bit seed (any value, including 0).
    pub fn seed_from_u64(seed: u64) -> Self {
        let mut sm = seed;
        let s = [
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
        ];
        // splitmix64 is a bijection on its counter, so four consecutive
        // outputs are never all zero; the all-zero state (a fixed point) is
        // unreachable from a seed.
        Xoshiro256StarStar { s }
    }

    /// The generator for a signed seed, as plugins receive it; the bits are
    /// reinterpreted, so −1 and u64::MAX give the same stream.
    pub fn seed_from_i64(seed: i64) -> Self {
        Self::seed_from_u64(seed as u64)
    }

    /// A generator with this exact state, or `None` for the all-zero state
    /// (which would output zeros forever).
    pub fn from_state(s: [u64; 4]) -> Option<Self> {
        if s == [0; 4] {
            None
        } else {
            Some(Xoshiro256StarStar { s })
        }
    }

    pub fn state(&self) -> [u64; 4] {
        self.s
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform on [0, 1) with 53 random bits: every multiple of 2^-53 in
    /// [0, 1) is equally likely. The top bits are used because they are the
    /// generator's best.
    pub fn next_f64(&mut self) -> f64 {
        to_unit(self.next_u64())
    }

    /// Uniform on [low, high). Requires finite `low < high` with finite
    /// `high − low` (callers validate their parameters).
    pub fn uniform(&mut self, low: f64, high: f64) -> f64 {
        debug_assert!(low < high && (high - low).is_finite());
        loop {
            let x = low + (high - low) * self.next_f64();
            // Rounding can land exactly on `high` when the draw is within an
            // ulp of 1; redraw (probability ≈ 2^-53) so the interval stays
            // half-open without biasing the rest of it.
            if x < high {
                return x;
            }
        }
    }

    /// Append the state as [`STATE_WORDS`] f64 words, each an exact integer
    /// holding 32 bits (high half first). Integers, not `f64::from_bits`, so
    /// a snapshot never contains NaN payloads or infinities that an
    /// intermediate layer might canonicalize or reject.
    pub fn save(&self, out: &mut Vec<f64>) {
        for w in self.s {
            out.push((w >> 32) as f64);
            out.push((w & 0xffff_ffff) as f64);
        }
    }

    /// Restore a state written by [`save`](Self::save).
    pub fn load(words: &[f64]) -> Result<Self, String> {
        if words.len() != STATE_WORDS {
            return Err(format!(
                "PRNG state has {} words, expected {STATE_WORDS}",
                words.len()
            ));
        }
        let mut s = [0u64; 4];
        for (i, pair) in words.chunks_exact(2).enumerate() {
            let mut w = 0u64;
            for &half in pair {
                if !((0.0..4_294_967_296.0).contains(&half) && half.fract() == 0.0) {
                    return Err(format!("PRNG state word {half} is not a 32-bit integer"));
                }
                w = (w << 32) | half as u64;
            }
            s[i] = w;
        }
        Self::from_state(s).ok_or_else(|| "PRNG state is all zero".to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_matches_reference() {
        // First outputs of splitmix64 from state 0 (Vigna's splitmix64.c).
        let mut s = 0;
        assert_eq!(splitmix64(&mut s), 0xe220_a839_7b1d_cdaf);
        assert_eq!(splitmix64(&mut s), 0x6e78_9e6a_a1b9_65f4);
        assert_eq!(splitmix64(&mut s), 0x06c4_5d18_8009_454f);
    }

    #[test]
    fn xoshiro_matches_reference() {
        // Outputs of the reference xoshiro256starstar.c from state {1, 2, 3, 4}.
        let expected: [u64; 10] = [
            11520,
            0,
            1509978240,
            1215971899390074240,
            1216172134540287360,
            607988272756665600,
            16172922978634559625,
            8476171486693032832,
            10595114339597558777,
            2904607092377533576,
        ];
        let mut r = Xoshiro256StarStar::from_state([1, 2, 3, 4]).unwrap();
        for e in expected {
            assert_eq!(r.next_u64(), e);
        }
    }

    #[test]
    fn seeding_through_splitmix_matches_other_implementations() {
        // Seed 42 expanded by splitmix64, as in other published ports.
        let mut r = Xoshiro256StarStar::seed_from_u64(42);
        assert_eq!(r.next_u64(), 1546998764402558742);
        assert_eq!(r.next_u64(), 6990951692964543102);
        assert_eq!(r.next_u64(), 12544586762248559009);
    }

    #[test]
    fn zero_state_is_rejected() {
        assert!(Xoshiro256StarStar::from_state([0; 4]).is_none());
        assert!(Xoshiro256StarStar::load(&[0.0; STATE_WORDS]).is_err());
    }

    #[test]
    fn f64_range_and_uniform_bounds() {
        let mut r = Xoshiro256StarStar::seed_from_u64(7);
        for _ in 0..10_000 {
            let x = r.next_f64();
            assert!((0.0..1.0).contains(&x));
            let y = r.uniform(-3.0, -2.5);
            assert!((-3.0..-2.5).contains(&y));
        }
    }

    #[test]
    fn save_load_round_trip_continues_identically() {
        let mut a = Xoshiro256StarStar::seed_from_i64(-5);
        for _ in 0..17 {
            a.next_u64();
        }
        let mut words = Vec::new();
        a.save(&mut words);
        assert_eq!(words.len(), STATE_WORDS);
        let mut b = Xoshiro256StarStar::load(&words).unwrap();
        assert_eq!(a, b);
        for _ in 0..100 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
        assert!(Xoshiro256StarStar::load(&words[1..]).is_err());
        words[3] = 0.5;
        assert!(Xoshiro256StarStar::load(&words).is_err());
    }
}
