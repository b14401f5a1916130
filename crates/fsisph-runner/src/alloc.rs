//! The allocator setting the apps make at start-up: glibc's malloc gives large freed blocks
//! back to the system instead of keeping them in its heap.
//!
//! glibc serves an allocation of more than `M_MMAP_THRESHOLD` bytes with its own `mmap` and
//! unmaps it when it is freed, but it raises that threshold to the size of every such block
//! freed (up to 32 MiB). After the first step frees its per-step scratch arrays (pair sums,
//! summation densities, the new interface fields, …), those arrays come from the heap, whose
//! freed space glibc keeps, so the resident set holds the largest mix of them ever seen. A
//! fixed threshold of 128 KiB (glibc's initial value) keeps every per-particle array on its
//! own mapping. Measured at 256² (2-D, 1 thread, `perf_step`, 2026-12-21): the peak resident
//! set falls from 1 036 to 1 008 B per particle for classic SPH, 1 605 to 1 390 for PSPH and
//! 2 428 to 2 213 for FSISPH (two materials) at the same array sizes, with no measurable
//! change in speed: a fresh mapping costs one page fault per 4 KiB, ~1 ms per 16 MB array,
//! against steps of seconds at the sizes where it matters (docs/performance.md).

/// Fix glibc's mmap threshold at 128 KiB (see the module documentation), unless the user set
/// `MALLOC_MMAP_THRESHOLD_` (which glibc reads itself, and which then wins). Returns whether
/// the setting was made: false on other C libraries and platforms, where it does nothing.
/// Call it at the start of `main`, before any allocation worth the name.
pub fn release_large_blocks() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        if std::env::var_os("MALLOC_MMAP_THRESHOLD_").is_some() {
            return false;
        }
        // glibc's <malloc.h>: `int mallopt(int param, int value)`, M_MMAP_THRESHOLD = -3.
        unsafe extern "C" {
            fn mallopt(param: std::ffi::c_int, value: std::ffi::c_int) -> std::ffi::c_int;
        }
        const M_MMAP_THRESHOLD: std::ffi::c_int = -3;
        // SAFETY: `mallopt` has exactly this signature in every glibc (the cfg restricts the
        // call to Linux with glibc, whose libc every Rust binary there links), takes plain
        // integers, touches no memory of ours and takes malloc's own lock, so it is sound at
        // any time and from any thread; 128 KiB lies inside the range glibc accepts for this
        // parameter (0 to 32 MiB on 64-bit), and glibc reports a refusal by returning 0.
        unsafe { mallopt(M_MMAP_THRESHOLD, 128 * 1024) == 1 }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}

#[cfg(test)]
mod tests {
    /// On glibc the setting is accepted (mallopt returns 1) unless the environment already
    /// set it; elsewhere it reports that nothing was done.
    #[test]
    fn the_setting_is_accepted_where_it_applies() {
        let applies = cfg!(all(target_os = "linux", target_env = "gnu"))
            && std::env::var_os("MALLOC_MMAP_THRESHOLD_").is_none();
        assert_eq!(super::release_large_blocks(), applies);
    }
}
