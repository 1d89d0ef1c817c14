//! Arrays passed across the ABI as a pointer and a count. One rule for
//! every side (the export layer, the host, the FMU adapter, the FMU import):
//! a count of 0 is the empty array whatever the pointer, and NULL with a
//! non-zero count is refused, never dereferenced.

/// The `n` elements at `p`, or `None` for NULL with `n > 0`.
///
/// # Safety
/// A non-NULL `p` points to `n` initialized elements valid for `'a`.
pub unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    match (n, p.is_null()) {
        (0, _) => Some(&[]),
        (_, true) => None,
        _ => Some(std::slice::from_raw_parts(p, n)),
    }
}

/// As [`slice`], for an array the callee writes.
///
/// # Safety
/// A non-NULL `p` points to `n` elements valid for writes for `'a`, aliased
/// by nothing else.
pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    match (n, p.is_null()) {
        (0, _) => Some(&mut []),
        (_, true) => None,
        _ => Some(std::slice::from_raw_parts_mut(p, n)),
    }
}
