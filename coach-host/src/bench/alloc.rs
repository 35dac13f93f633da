//! A global allocator that counts heap allocations, to prove a code path allocates nothing.
//!
//! [`CountingAllocator`] forwards every request to [`std::alloc::System`] and counts each
//! allocation and reallocation (frees are not counted), once for the whole process and once for
//! the calling thread. A binary or test opts in with
//!
//! ```ignore
//! #[global_allocator]
//! static ALLOCATOR: coach_host::bench::alloc::CountingAllocator = coach_host::bench::alloc::CountingAllocator;
//! ```
//!
//! The `coach` binary does. Without it installed the counts stay at 0, which [`installed`] tells
//! apart from a path that truly allocates nothing. Counting starts with the first call to
//! [`installed`]; until then an allocation costs one relaxed load more than [`System`]'s (counting
//! on every allocation slowed whole simulated matches by a third).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

static PROCESS_ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
static COUNTING: AtomicBool = AtomicBool::new(false);

thread_local! {
    // Const-initialised and without a destructor, so touching it never allocates or registers
    // anything: safe to use from inside the allocator.
    static THREAD_ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

/// [`System`], counting allocations; install it with `#[global_allocator]`.
#[derive(Clone, Copy, Debug, Default)]
pub struct CountingAllocator;

fn count() {
    if !COUNTING.load(Ordering::Relaxed) {
        return;
    }
    PROCESS_ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    // During thread teardown the slot may be gone; such allocations count for the process only.
    let _ = THREAD_ALLOCATIONS.try_with(|n| n.set(n.get().wrapping_add(1)));
}

// The workspace denies `unsafe_code`; this impl is its one exception, as `GlobalAlloc` can only
// be implemented unsafely.
// SAFETY: every method forwards its arguments unchanged to `System`, which upholds the
// `GlobalAlloc` contract; the counting touches only an atomic and a const thread-local `Cell`,
// neither of which allocates, unwinds or touches the memory handed out.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller's guarantees on `layout` are passed on to `System` as they are.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from this allocator, that is from `System`, with this `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: `ptr` came from `System` with `layout`; the caller guarantees `new_size`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Allocations made by the whole process so far (0 unless [`CountingAllocator`] is installed).
pub fn process_allocations() -> u64 {
    PROCESS_ALLOCATIONS.load(Ordering::Relaxed)
}

/// Allocations made by the calling thread so far (0 unless [`CountingAllocator`] is installed).
pub fn thread_allocations() -> u64 {
    THREAD_ALLOCATIONS.try_with(Cell::get).unwrap_or(0)
}

/// Starts counting, and says whether [`CountingAllocator`] is this process's global allocator:
/// whether an allocation shows in the counts.
pub fn installed() -> bool {
    COUNTING.store(true, Ordering::Relaxed);
    let before = thread_allocations();
    drop(std::hint::black_box(Box::new(std::hint::black_box(0u64))));
    thread_allocations() != before
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_stay_put_without_the_allocator() {
        // coach-host's unit tests run on the default allocator.
        assert!(!installed());
        assert_eq!(thread_allocations(), 0);
        assert_eq!(process_allocations(), 0);
    }
}
