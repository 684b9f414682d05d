//! Software prefetch hints shared by the solvers: both look up particles in an order the
//! hardware prefetchers cannot guess (a candidate pair, the next event), and know which
//! ones a few steps ahead.
//!
//! A prefetch only asks the cache to load a line. It never faults, reads nothing
//! observable and changes no result; where the target has no prefetch instruction, these
//! functions do nothing.

/// Asks the cache for the line holding the first byte of `value`: all of it for values
/// that never straddle two cache lines.
#[inline(always)]
pub(crate) fn line<T>(value: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        // SAFETY: a prefetch is only a hint; the pointer comes from a reference.
        unsafe { _mm_prefetch::<_MM_HINT_T0>((value as *const T).cast::<i8>()) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
}

/// [`line`] for `slice[index]`, without the bounds check: a hot loop that knows its index
/// is in bounds pays nothing for proving it again, and an index out of bounds only wastes
/// the hint.
#[inline(always)]
pub(crate) fn element<T>(slice: &[T], index: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let at = slice.as_ptr().wrapping_add(index).cast::<i8>();
        // SAFETY: a prefetch is only a hint and never faults, whatever the address.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(at) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (slice, index);
}

/// Asks the cache for the lines holding the first and the last byte of `value`: all of it
/// for values of at most one cache line, wherever they sit.
#[inline(always)]
pub(crate) fn object<T>(value: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let first = (value as *const T).cast::<i8>();
        let last = first.wrapping_add(core::mem::size_of::<T>().saturating_sub(1));
        // SAFETY: a prefetch is only a hint; both pointers lie within the referenced value.
        unsafe {
            _mm_prefetch::<_MM_HINT_T0>(first);
            _mm_prefetch::<_MM_HINT_T0>(last);
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
}
