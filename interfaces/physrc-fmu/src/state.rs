//! The byte format of an FMU state (fmi3GetFMUState / fmi2GetFMUstate and
//! their serialized form), checked when it is read back so that junk, a
//! truncated blob, a flipped byte or another FMU's state is refused instead
//! of being handed to the plugin. Layout and reasons: docs/architecture.md
//! ("FMU states").
//!
//! All integers little-endian:
//!
//! | bytes | content                                              |
//! |-------|------------------------------------------------------|
//! | 8     | magic `PHYSRCST`                                     |
//! | 4     | format version (1)                                   |
//! | 4     | n, length of the instantiation token                 |
//! | n     | the FMU's instantiation token (UTF-8)                |
//! | 1     | the adapter state the snapshot was taken in          |
//! | 8     | the FMU's time (f64)                                 |
//! | 8     | m, length of the plugin's own state bytes            |
//! | m     | the plugin's state bytes                             |
//! | 8     | FNV-1a 64 of every byte before it                    |

use crate::adapter::Phase;

pub const MAGIC: &[u8; 8] = b"PHYSRCST";
pub const VERSION: u32 = 1;
/// Bytes of a state with an empty token and no plugin bytes.
const FIXED: usize = 8 + 4 + 4 + 1 + 8 + 8 + 8;

/// FNV-1a, 64 bits. Every step is a bijection of the running hash, so any
/// single changed byte changes the result.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn phase_code(p: Phase) -> u8 {
    match p {
        Phase::Instantiated => 1,
        Phase::Initialization => 2,
        Phase::Step => 3,
        Phase::StepFailed => 4,
        Phase::Terminated => 5,
        // Snapshots are taken only in the states above (see sequence.rs).
        Phase::Configuration | Phase::Error | Phase::Broken => 0,
    }
}

fn phase_of(code: u8) -> Option<Phase> {
    Some(match code {
        1 => Phase::Instantiated,
        2 => Phase::Initialization,
        3 => Phase::Step,
        4 => Phase::StepFailed,
        5 => Phase::Terminated,
        _ => return None,
    })
}

/// Encode a snapshot.
pub fn encode(token: &str, phase: Phase, time: f64, plugin: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(FIXED + token.len() + plugin.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(token.len() as u32).to_le_bytes());
    out.extend_from_slice(token.as_bytes());
    out.push(phase_code(phase));
    out.extend_from_slice(&time.to_le_bytes());
    out.extend_from_slice(&(plugin.len() as u64).to_le_bytes());
    out.extend_from_slice(plugin);
    let sum = fnv1a(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

/// A snapshot read back.
pub struct Decoded<'a> {
    pub phase: Phase,
    pub time: f64,
    pub plugin: &'a [u8],
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes"))
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"))
}

/// Check and decode `bytes` as a state of the FMU with instantiation token
/// `token`; the error is the reason, phrased to follow "the FMU state …".
pub fn decode<'a>(bytes: &'a [u8], token: &str) -> Result<Decoded<'a>, String> {
    let n = bytes.len();
    if n < 8 || &bytes[..8] != MAGIC {
        return Err(format!(
            "does not start with the physrc state magic {:?} ({n} bytes): not a state of a physrc FMU",
            std::str::from_utf8(MAGIC).expect("ASCII")
        ));
    }
    if n < FIXED {
        return Err(format!(
            "is truncated: {n} bytes, shorter than the {FIXED}-byte minimum"
        ));
    }
    let version = u32_at(bytes, 8);
    if version != VERSION {
        return Err(format!(
            "has format version {version}; this FMU reads version {VERSION}"
        ));
    }
    let token_len = u32_at(bytes, 12) as usize;
    let Some(after_token) = 16usize.checked_add(token_len).filter(|e| e + 17 <= n) else {
        return Err(format!(
            "is truncated: {n} bytes, too short for its {token_len}-byte token"
        ));
    };
    let plugin_len = u64_at(bytes, after_token + 9);
    let expected = (after_token as u64 + 17)
        .checked_add(plugin_len)
        .and_then(|e| e.checked_add(8));
    match expected {
        Some(e) if e == n as u64 => {}
        Some(e) if e > n as u64 => {
            return Err(format!("is truncated: {n} bytes, its header declares {e}"))
        }
        Some(e) => {
            return Err(format!(
                "has {} bytes after its end ({n} bytes, its header declares {e})",
                n as u64 - e
            ))
        }
        None => return Err(format!("declares an impossible length {plugin_len}")),
    }
    let stored = u64_at(bytes, n - 8);
    let computed = fnv1a(&bytes[..n - 8]);
    if stored != computed {
        return Err(format!(
            "fails its checksum (stored {stored:016x}, computed {computed:016x}): the bytes were altered"
        ));
    }
    let theirs = String::from_utf8_lossy(&bytes[16..after_token]);
    if theirs != token {
        return Err(format!(
            "belongs to the FMU with instantiation token {theirs}, not this FMU ({token})"
        ));
    }
    let phase = phase_of(bytes[after_token])
        .ok_or_else(|| format!("records an unknown FMU state code {}", bytes[after_token]))?;
    let time = f64::from_le_bytes(
        bytes[after_token + 1..after_token + 9]
            .try_into()
            .expect("8 bytes"),
    );
    Ok(Decoded {
        phase,
        time,
        plugin: &bytes[after_token + 17..n - 8],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOKEN: &str = "{0123}";

    #[test]
    fn a_state_round_trips() {
        let b = encode(TOKEN, Phase::Step, 0.25, &[1, 2, 3]);
        let d = decode(&b, TOKEN).unwrap();
        assert_eq!(
            (d.phase, d.time, d.plugin),
            (Phase::Step, 0.25, &[1u8, 2, 3][..])
        );
    }

    #[test]
    fn every_flipped_byte_and_every_truncation_is_refused() {
        let b = encode(TOKEN, Phase::Step, 0.25, &[9; 40]);
        for i in 0..b.len() {
            let mut c = b.clone();
            c[i] ^= 0x10;
            assert!(decode(&c, TOKEN).is_err(), "flip at {i} accepted");
        }
        for len in 0..b.len() {
            assert!(
                decode(&b[..len], TOKEN).is_err(),
                "truncation to {len} accepted"
            );
        }
    }

    #[test]
    fn junk_and_another_fmus_state_are_refused_with_reasons() {
        let junk = decode(b"junk junk junk junk j", TOKEN).err().unwrap();
        assert!(junk.contains("not a state of a physrc FMU"), "{junk}");
        let other = encode("{other}", Phase::Step, 0.0, &[]);
        let e = decode(&other, TOKEN).err().unwrap();
        assert!(e.contains("instantiation token {other}"), "{e}");
    }
}
