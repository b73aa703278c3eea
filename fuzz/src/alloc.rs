//! A counting allocator: the peak of what the current thread allocates while a closure runs, so a
//! target can bound it by the input's size (a length field must not make a decoder allocate what
//! the input does not hold). Shared by the fuzz binaries and tests/fuzz_corpus.rs, each of which
//! installs [`Counting`] as its global allocator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Forwards to [`System`], counting the bytes live on each thread and their peak.
pub struct Counting;

thread_local! {
    static NOW: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn add(n: isize) {
    // `try_with`: allocations during thread teardown are forwarded uncounted.
    let _ = NOW.try_with(|now| {
        let v = now.get() + n;
        now.set(v);
        let _ = PEAK.try_with(|p| p.set(p.get().max(v)));
    });
}

// SAFETY: every call is forwarded to `System` with the same layout and pointer; the counters are
// const-initialised thread-locals of `Cell<isize>` (no allocation, no destructor), only statistics.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        add(layout.size() as isize);
        // SAFETY: forwarded as received.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        add(-(layout.size() as isize));
        // SAFETY: forwarded as received; `ptr` came from `alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        add(new_size as isize - layout.size() as isize);
        // SAFETY: forwarded as received.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Runs `f` and returns the peak of the bytes this thread had allocated beyond what was live
/// before it (what `f` returns is dropped inside).
pub fn peak_during<R>(f: impl FnOnce() -> R) -> usize {
    let before = NOW.with(Cell::get);
    PEAK.with(|p| p.set(before));
    drop(f());
    (PEAK.with(Cell::get) - before).max(0) as usize
}

/// Runs `f` and panics if it allocated more than `base + per_byte * len` bytes at its peak.
pub fn bounded<R>(what: &str, len: usize, base: usize, per_byte: usize, f: impl FnOnce() -> R) {
    let peak = peak_during(f);
    let limit = base.saturating_add(per_byte.saturating_mul(len));
    assert!(peak <= limit, "{what}: an input of {len} bytes allocated {peak} bytes (bound {limit})");
}
