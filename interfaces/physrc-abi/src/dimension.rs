//! The ABI 1.1 length rule (`physrc.h`, "Structural parameters and array
//! lengths"), written once for the export layer, the host's descriptors and
//! the FMU adapter: a sized array has `factor × value` elements and its
//! start values repeat with period `factor`.

/// The length of an array of `factor` elements per unit of a structural
/// parameter whose value is `value` (a value below 0 gives no elements; the
/// range check that refuses it is the caller's).
pub fn length(factor: usize, value: i64) -> usize {
    factor * usize::try_from(value).unwrap_or(0)
}

/// `length` start values: element `i` is `start[i % factor]`, so any start
/// array of at least `factor` values (one block, or the table's values at
/// another length) gives the same result.
pub fn repeat<T: Copy>(start: &[T], factor: usize, length: usize) -> Vec<T> {
    let period = factor.max(1);
    (0..length).map(|i| start[i % period]).collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn lengths_follow_the_parameter_and_starts_repeat_with_the_factor() {
        assert_eq!(super::length(3, 4), 12);
        assert_eq!(super::length(3, -1), 0);
        assert_eq!(super::repeat(&[1, 2, 3], 3, 7), [1, 2, 3, 1, 2, 3, 1]);
        assert_eq!(super::repeat(&[1, 2, 3, 1, 2, 3], 3, 3), [1, 2, 3]);
    }
}
