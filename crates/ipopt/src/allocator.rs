//! The C allocator's settings for IPOPT's linear solver.
//!
//! MUMPS (Fortran `ALLOCATE`, i.e. `malloc`) allocates its factor and
//! contribution-block workspace at every factorization and frees it
//! after. glibc serves blocks above its mmap threshold (128 KiB, rising
//! to at most 32 MiB) with fresh `mmap`s and returns them to the kernel on
//! `free`, and the top of its heap beyond the trim threshold likewise.
//! Every factorization then touches pages the kernel has to fault in and
//! zero again: in a 2D solve's 100-interval stage 1.4 s of system time in
//! IPOPT's linear solver.
//!
//! [`keep_freed_memory`] makes glibc serve every block from its heaps and
//! keep what is freed for the next allocation. The arithmetic is
//! unchanged (a solve's `solution.bin` is the same to the bit), the
//! wall time of a 2D solve about 10 % lower (docs/benchmarks.md). The
//! price: the process's resident memory does not shrink after a solve; it
//! stays at its peak until the process ends.

/// glibc's `mallopt` parameters (`malloc.h`).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
mod glibc {
    use std::os::raw::c_int;

    extern "C" {
        pub fn mallopt(param: c_int, value: c_int) -> c_int;
    }

    /// Free memory at the top of the heap above which `free` returns it.
    pub const M_TRIM_THRESHOLD: c_int = -1;
    /// The most blocks served by `mmap` at one time.
    pub const M_MMAP_MAX: c_int = -4;
}

static KEPT: std::sync::OnceLock<bool> = std::sync::OnceLock::new();

/// Once per process: no `mmap`ped blocks, and the heap trimmed only above
/// 2 GiB of free memory at its top. Returns whether glibc took both
/// settings (false elsewhere than on Linux with glibc, where nothing is
/// changed).
pub fn keep_freed_memory() -> bool {
    *KEPT.get_or_init(|| {
        #[cfg(all(target_os = "linux", target_env = "gnu"))]
        {
            // SAFETY: mallopt only changes the allocator's parameters; it
            // returns 1 on success.
            unsafe { glibc::mallopt(glibc::M_MMAP_MAX, 0) == 1 && glibc::mallopt(glibc::M_TRIM_THRESHOLD, i32::MAX) == 1 }
        }
        #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
        false
    })
}

#[cfg(test)]
mod tests {
    #[test]
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    fn glibc_takes_the_settings_and_large_blocks_still_allocate() {
        assert!(super::keep_freed_memory());
        // A block above glibc's largest mmap threshold (32 MiB) now comes
        // from the heap; it must still be served, written and freed.
        let n = 64 << 20;
        let mut v = vec![0u8; n];
        v[n - 1] = 1;
        assert_eq!(v.iter().filter(|&&b| b != 0).count(), 1);
        drop(v);
        let w = vec![1u8; n];
        assert_eq!(w[n / 2], 1);
    }
}
