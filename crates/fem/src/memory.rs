//! Process memory: giving freed heap memory back to the system before a large allocation
//! (the allocator keeps what a phase freed for reuse, which would otherwise add to the peak
//! of the next phase).

/// Returns the heap's free memory to the operating system (glibc's `malloc_trim`); a no-op
/// elsewhere.
#[allow(unsafe_code)]
pub fn release_free_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        extern "C" {
            fn malloc_trim(pad: usize) -> i32;
        }
        // SAFETY: malloc_trim only releases free pages of the allocator's own heap; it
        // takes no pointers and is safe to call at any time.
        unsafe {
            malloc_trim(0);
        }
    }
}
