//! Test support shared by the tests of the aphri crates. Not published: it
//! is a dev-dependency only.
//!
//! [`CountingAllocator`] counts the heap allocations made on each thread,
//! so that a test can prove a hot path allocates nothing. A global
//! allocator is per binary, so each test binary that measures installs it
//! itself, and only there (the other tests keep the system allocator):
//!
//! ```
//! use aphri_testkit::{CountingAllocator, allocations_in};
//!
//! #[global_allocator]
//! static GLOBAL: CountingAllocator = CountingAllocator;
//!
//! # fn main() {
//! let n = allocations_in(|| vec![1u8; 16]);
//! assert_eq!(n, 1);
//! assert_eq!(allocations_in(|| 2 + 2), 0);
//! # }
//! ```
//!
//! [`svg`] reads the figures aphri-plot writes, as the tests check them;
//! [`csv::Table`] reads the CSVs the project writes.
//! [`plant`] (feature `plant`, on by default) is the test plant of the
//! controller's tests and benches.
//!
//! Without the `#[global_allocator]` line the counter stays at zero, and
//! [`allocations_in`] would prove nothing: [`counting_is_installed`] tells.

// Test support: a failed set-up is the test's failure report.
#[cfg(feature = "plant")]
#[allow(clippy::unwrap_used, missing_docs)]
pub mod plant;
#[allow(clippy::unwrap_used)]
pub mod svg;

pub mod csv;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_one() {
    // `try_with`: the allocator can be called while thread-locals are
    // being torn down at thread exit; those allocations are not counted.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

/// A global allocator that forwards to [`System`] and counts, per thread,
/// the calls that obtain memory (`alloc`, `alloc_zeroed`, `realloc`).
#[derive(Debug, Default, Clone, Copy)]
pub struct CountingAllocator;

// SAFETY: every call is forwarded unchanged to the system allocator, which
// upholds the `GlobalAlloc` contract; counting touches only a thread-local
// integer and never allocates.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: the caller's contract is the one `System.alloc` requires.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from this allocator, i.e. from `System`.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        // SAFETY: `ptr` came from `System` with `layout`; the caller
        // guarantees `new_size` is valid for it.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Allocations counted on this thread so far.
pub fn allocation_count() -> usize {
    ALLOCATIONS.with(Cell::get)
}

/// Heap allocations made on this thread while `f` runs. Its result is
/// dropped after the count is taken, so freeing it is not part of `f`.
pub fn allocations_in<T>(f: impl FnOnce() -> T) -> usize {
    let before = allocation_count();
    let result = std::hint::black_box(f());
    let n = allocation_count() - before;
    drop(result);
    n
}

/// Whether [`CountingAllocator`] is this binary's global allocator: a
/// measurement made without it would always read zero.
pub fn counting_is_installed() -> bool {
    allocations_in(|| std::hint::black_box(Box::new(0u64))) > 0
}
