//! Cache hints: ask the CPU to start loading memory that a batch is about to step, so that
//! the loads of the next cars overlap the arithmetic of the current ones. A hint never changes
//! a value and never faults; on targets without one it does nothing.

/// Bytes per cache line (x86-64 and most ARM cores).
pub const LINE: usize = 64;

/// Hint that the cache line holding `p` will be read soon (into L2 and the levels below it:
/// `prefetcht1`, which measured slightly faster than into L1 for a batch's next cars).
#[inline(always)]
pub fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `prefetcht1` is SSE, part of the x86-64 baseline every build targets; it reads no
    // data, cannot fault on any address, and changes no architectural state.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T1 }>(p.cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// [`prefetch`] every cache line of `values`.
#[inline(always)]
pub fn prefetch_slice<T>(values: &[T]) {
    prefetch_bytes(values.as_ptr().cast(), std::mem::size_of_val(values));
}

/// [`prefetch`] every cache line of the `len` bytes from `start` (an address range only: it is
/// never read).
#[inline(always)]
pub fn prefetch_bytes(start: *const u8, len: usize) {
    for offset in (0..len).step_by(LINE) {
        prefetch(start.wrapping_add(offset));
    }
}
