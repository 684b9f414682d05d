//! Transparent huge pages for the solvers' large per-particle arrays (Linux). A candidate
//! or an event reads particles in an order no hardware prefetcher can follow, so at
//! N = 10⁶ and above most reads also miss the TLB: with 4 KiB pages the arrays span tens
//! of thousands of pages, with 2 MiB pages a few dozen.
//!
//! Where the kernel's transparent huge pages are in `madvise` mode (a common default),
//! memory gets huge pages only where a program asks for them; in `always` mode it gets them
//! anyway, and in `never` mode not at all. The request is a hint: it changes no result, and
//! a kernel that refuses it leaves the memory as it was.

/// The size of a huge page on x86-64 and aarch64 Linux.
#[cfg(target_os = "linux")]
const HUGE_PAGE: usize = 2 << 20;

/// A vector of `len` copies of `value` whose memory is, where the platform allows, asked
/// to be backed by huge pages before it is first written (so that the first touch already
/// faults them in). Only vectors of at least a few huge pages ask.
pub(crate) fn filled<T: Clone>(len: usize, value: T) -> Vec<T> {
    let mut v = Vec::with_capacity(len);
    advise(&mut v);
    v.resize(len, value);
    v
}

/// Asks for huge pages for the whole capacity of `v`, which should not have been written
/// yet; a no-op off Linux and for small vectors.
pub(crate) fn advise<T>(v: &mut Vec<T>) {
    #[cfg(target_os = "linux")]
    {
        let bytes = v.capacity() * core::mem::size_of::<T>();
        let start = v.as_mut_ptr() as usize;
        // The huge pages wholly inside the allocation; the ends stay in small pages.
        let first = start.next_multiple_of(HUGE_PAGE);
        let end = (start + bytes) / HUGE_PAGE * HUGE_PAGE;
        if end >= first + 2 * HUGE_PAGE {
            // SAFETY: the range lies within memory this vector owns; the advice changes
            // how the kernel backs it, not its contents or its validity, and an error only
            // means the advice is not taken.
            unsafe {
                libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = v;
}
