//! The checks of a call's pointer arguments, made on their addresses and lengths as
//! integers before any slice is made or any byte read: the address range a pointer and a
//! length span, overlap between ranges, and alignment.

use crate::codes::{E_MISALIGNED, E_OVERLAP};
use core::mem::{align_of, size_of};

/// The addresses `[start, end)` of `n` values of `T` at `p`, compared as integers (nothing
/// is read); `end` saturates, so a range that would wrap counts as reaching the top.
pub(crate) fn span<T>(p: *const T, n: usize) -> (usize, usize) {
    let start = p.addr();
    (
        start,
        start.saturating_add(n.saturating_mul(size_of::<T>())),
    )
}

/// Whether two non-empty address ranges share a byte.
pub(crate) fn overlap(a: (usize, usize), b: (usize, usize)) -> bool {
    a.0 < a.1 && b.0 < b.1 && a.0 < b.1 && b.0 < a.1
}

/// `Err(E_OVERLAP)` if an output range shares a byte with another output or an input.
pub(crate) fn disjoint(outputs: &[(usize, usize)], inputs: &[(usize, usize)]) -> Result<(), i32> {
    for (i, &o) in outputs.iter().enumerate() {
        let others = outputs[i + 1..].iter().chain(inputs);
        if others.into_iter().any(|&x| overlap(o, x)) {
            return Err(E_OVERLAP);
        }
    }
    Ok(())
}

/// `Err(E_MISALIGNED)` unless `p` (NULL allowed) is aligned for `T`.
pub(crate) fn aligned<T>(p: *const T) -> Result<(), i32> {
    if p.addr().is_multiple_of(align_of::<T>()) {
        Ok(())
    } else {
        Err(E_MISALIGNED)
    }
}
