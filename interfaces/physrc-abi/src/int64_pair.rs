//! How a 64-bit integer travels through FMI 2.0, whose Integer has 32 bits:
//! as two Integers, `hi` and `lo`. The FMU export (model description and
//! adapter) and the FMU import share these functions so the two sides
//! cannot disagree. Why a pair: docs/architecture.md, "64-bit integers in
//! FMI 2.0".

/// The high half: the value shifted right by 32 bits (arithmetic), so a
/// value that fits 32 bits has `hi` = 0, or -1 when it is negative.
pub fn hi(v: i64) -> i32 {
    (v >> 32) as i32
}

/// The low half: the low 32 bits read as a signed Integer, so a value that
/// fits 32 bits is its own `lo`.
pub fn lo(v: i64) -> i32 {
    v as i32
}

/// The value of a pair: `hi * 2^32 + (lo as unsigned 32 bits)`.
pub fn join(hi: i32, lo: i32) -> i64 {
    (i64::from(hi) << 32) | i64::from(lo as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_value_round_trips_and_small_values_read_as_themselves() {
        for v in [
            0,
            1,
            -1,
            42,
            -5,
            i32::MAX as i64,
            i32::MIN as i64,
            1 << 31,
            5452235275680117675,
            i64::MIN,
            i64::MAX,
        ] {
            assert_eq!(join(hi(v), lo(v)), v, "{v}");
        }
        assert_eq!((hi(42), lo(42)), (0, 42));
        assert_eq!((hi(-5), lo(-5)), (-1, -5));
        assert_eq!((hi(1 << 32), lo(1 << 32)), (1, 0));
    }
}
