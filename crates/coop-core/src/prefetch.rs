//! Cache prefetch hints: a batch of simulations (the learning
//! environment's) asks for the memory of the next copy while it steps this
//! one, so that copy's map rows arrive from the last-level cache during
//! work instead of stalling it. A hint changes no value.

/// Asks for the cache lines of `s` to be brought into the second-level
/// cache. Nothing on targets without a prefetch hint.
#[inline]
pub(crate) fn prefetch<T>(s: &[T]) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T1};
        let (start, bytes) = (s.as_ptr() as *const i8, std::mem::size_of_val(s));
        let mut at = 0;
        while at < bytes {
            // SAFETY: a prefetch never faults, whatever the address (this
            // one lies inside `s`), and SSE is part of every x86_64 target.
            unsafe { _mm_prefetch::<_MM_HINT_T1>(start.wrapping_add(at)) };
            at += 64;
        }
        // The last line, where `s` does not start on one.
        if bytes > 0 {
            // SAFETY: as above.
            unsafe { _mm_prefetch::<_MM_HINT_T1>(start.wrapping_add(bytes - 1)) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = s;
}
