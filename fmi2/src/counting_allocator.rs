//! A counting global allocator for the test and benchmark binaries that link an FMU's
//! functions in: the heap each thread holds and the allocations it made.

/// Defines the process's global allocator, the system's counting the heap bytes
/// each thread holds, and `live_bytes_on_this_thread()`, so a test can prove
/// that freeing instances returns everything they and their FMU states took;
/// and `allocations_on_this_thread()`, the allocations made so far, so a test
/// or a benchmark can prove that a stretch of calls allocates nothing.
#[macro_export]
macro_rules! counting_allocator {
    () => {
        mod heap_count {
            use std::alloc::{GlobalAlloc, Layout, System};
            use std::cell::Cell;

            pub struct CountingAllocator;

            thread_local! {
                static LIVE_BYTES: Cell<isize> = const { Cell::new(0) };
                static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
            }

            fn count(delta: isize) {
                let _ = LIVE_BYTES.try_with(|b| b.set(b.get() + delta));
                if delta > 0 {
                    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
                }
            }

            #[allow(dead_code)]
            pub fn allocations_on_this_thread() -> u64 {
                ALLOCATIONS.with(|n| n.get())
            }

            pub fn live_bytes_on_this_thread() -> isize {
                LIVE_BYTES.with(|b| b.get())
            }

            // SAFETY: forwards to the system allocator and only counts.
            unsafe impl GlobalAlloc for CountingAllocator {
                unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
                    let p = unsafe { System.alloc(layout) };
                    if !p.is_null() {
                        count(layout.size() as isize);
                    }
                    p
                }
                unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
                    let p = unsafe { System.alloc_zeroed(layout) };
                    if !p.is_null() {
                        count(layout.size() as isize);
                    }
                    p
                }
                unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
                    unsafe { System.dealloc(ptr, layout) };
                    count(-(layout.size() as isize));
                }
                unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
                    let p = unsafe { System.realloc(ptr, layout, new_size) };
                    if !p.is_null() {
                        count(new_size as isize - layout.size() as isize);
                    }
                    p
                }
            }

            #[global_allocator]
            static ALLOCATOR: CountingAllocator = CountingAllocator;
        }
        #[allow(unused_imports)]
        use heap_count::{allocations_on_this_thread, live_bytes_on_this_thread};
    };
}
