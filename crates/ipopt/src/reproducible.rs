//! Make a solve reproducible: the same problem takes the same IPOPT path in
//! every run.
//!
//! Run-to-run variation sits below IPOPT's linear solver (Debian's MUMPS):
//! the SCOTCH fill-reducing ordering MUMPS picks by default runs threaded
//! (SCOTCH 7), and multithreaded OpenBLAS
//! kernels may sum in a different order. Measured on BCN_CP1 (25 intervals,
//! the same problem): 204–247 iterations from run to run with threaded
//! SCOTCH, 224 in every run with one SCOTCH thread, at the same speed. The
//! libraries are reached at run time; one that is not loaded is left alone.

use std::os::raw::{c_char, c_int, c_void};
use std::sync::OnceLock;

extern "C" {
    fn dlsym(handle: *mut c_void, symbol: *const c_char) -> *mut c_void;
}

/// glibc's RTLD_DEFAULT: search the global symbol scope.
const RTLD_DEFAULT: *mut c_void = std::ptr::null_mut();

fn symbol(name: &std::ffi::CStr) -> Option<*mut c_void> {
    // SAFETY: dlsym with a NUL-terminated name only looks the symbol up.
    let f = unsafe { dlsym(RTLD_DEFAULT, name.as_ptr()) };
    (!f.is_null()).then_some(f)
}

static OPENBLAS: OnceLock<bool> = OnceLock::new();

/// OpenBLAS threads for IPOPT's linear solver: `PREDGAIT_BLAS_THREADS`
/// when set (a positive integer), else 1.
pub fn blas_threads() -> usize {
    std::env::var("PREDGAIT_BLAS_THREADS").ok().and_then(|v| v.trim().parse::<usize>().ok()).filter(|&n| n > 0).unwrap_or(1)
}

/// Set OpenBLAS's thread count (once per process, [`blas_threads`]), if
/// OpenBLAS is loaded. Returns whether it was found.
pub fn single_threaded_blas() -> bool {
    *OPENBLAS.get_or_init(|| match symbol(c"openblas_set_num_threads") {
        Some(f) => {
            // SAFETY: OpenBLAS's `void openblas_set_num_threads(int)`.
            let set: extern "C" fn(c_int) = unsafe { std::mem::transmute(f) };
            set(blas_threads() as c_int);
            true
        }
        None => false,
    })
}

/// Run SCOTCH's ordering on one thread: SCOTCH 7 reads
/// `SCOTCH_PTHREAD_NUMBER` when MUMPS asks it for an ordering, and its
/// threaded ordering differs from run to run. A value the user set is kept.
pub fn single_threaded_ordering() {
    if std::env::var_os("SCOTCH_PTHREAD_NUMBER").is_none() {
        std::env::set_var("SCOTCH_PTHREAD_NUMBER", "1");
    }
}

static PREPARED: std::sync::Once = std::sync::Once::new();

/// Both, once per process, before the first solve (the environment is
/// written before any solve can read it, also when solves run in parallel
/// threads).
pub fn prepare() {
    PREPARED.call_once(|| {
        single_threaded_ordering();
        single_threaded_blas();
    });
}
