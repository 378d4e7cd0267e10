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
//!
//! Machine-to-machine variation: OpenBLAS picks its kernels by CPU at load
//! time, and its AVX-512 kernels (`Cooperlake`, on an AMD EPYC with AVX-512)
//! round MUMPS's dense updates differently from its AVX2 ones (`Haswell`,
//! whose path is the one measured on AVX2-only machines). The IPOPT path from a
//! quasi-random guess is sensitive to that rounding: gait1018 at 1.2 m/s
//! reached 2273.853 with the AVX-512 kernels and 1662.193 with the AVX2
//! ones (docs/benchmarks.md). [`pinned_blas_kernels`] names the
//! environment that makes OpenBLAS load its AVX2 kernels on every machine
//! that has AVX2 and FMA.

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

/// The environment variable OpenBLAS reads at load time for its kernels.
pub const BLAS_CORE_TYPE_VARIABLE: &str = "OPENBLAS_CORETYPE";

/// The kernels predgait pins OpenBLAS to: its AVX2 and FMA ones.
pub const BLAS_CORE_TYPE: &str = "Haswell";

/// The variable and value a process must start with for OpenBLAS to load
/// [`BLAS_CORE_TYPE`]'s kernels: None when the variable is set already (the
/// user's choice, or a process started so) or the CPU lacks AVX2 or FMA
/// (those kernels would not run; OpenBLAS then picks its own, and a solve's
/// path may differ from other machines').
///
/// OpenBLAS reads it once, when the library is loaded, before `main`: a
/// program sets it by starting itself again with it (the CLI), an
/// extension module before it is imported (the Python package).
pub fn pinned_blas_kernels() -> Option<(&'static str, &'static str)> {
    if std::env::var_os(BLAS_CORE_TYPE_VARIABLE).is_some() {
        return None;
    }
    cpu_runs_pinned_kernels().then_some((BLAS_CORE_TYPE_VARIABLE, BLAS_CORE_TYPE))
}

#[cfg(target_arch = "x86_64")]
fn cpu_runs_pinned_kernels() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

#[cfg(not(target_arch = "x86_64"))]
fn cpu_runs_pinned_kernels() -> bool {
    false
}

/// The kernels the loaded OpenBLAS runs (`openblas_get_corename`, e.g.
/// "Haswell"), None when OpenBLAS is not loaded.
pub fn blas_core_name() -> Option<String> {
    let f = symbol(c"openblas_get_corename")?;
    // SAFETY: OpenBLAS's `char *openblas_get_corename(void)` returns a
    // static NUL-terminated string.
    let name: extern "C" fn() -> *const c_char = unsafe { std::mem::transmute(f) };
    let p = name();
    // SAFETY: as above; checked for null.
    (!p.is_null()).then(|| unsafe { std::ffi::CStr::from_ptr(p) }.to_string_lossy().into_owned())
}

/// What to tell the user when a process runs OpenBLAS's own kernels where
/// the pinned ones would run: the variable unset (so not started with the
/// pin, e.g. a Rust program using the library) on a CPU with AVX2 and FMA,
/// and OpenBLAS loaded with other kernels. None otherwise.
pub fn unpinned_kernels_note() -> Option<String> {
    unpinned_note(pinned_blas_kernels().is_some(), blas_core_name().as_deref())
}

fn unpinned_note(pin_applies: bool, core: Option<&str>) -> Option<String> {
    let core = core?;
    (pin_applies && !core.eq_ignore_ascii_case(BLAS_CORE_TYPE)).then(|| {
        format!(
            "OpenBLAS runs its {core} kernels: a solve's path may differ from other machines' (start the process with \
             {BLAS_CORE_TYPE_VARIABLE}={BLAS_CORE_TYPE}, as the predgait CLI does)"
        )
    })
}

/// Start this program again, with the same arguments, in the environment
/// [`pinned_blas_kernels`] names (Unix `exec`), when it names one. Returns
/// when it names none, or with the error when the restart failed (the
/// program then goes on with the kernels OpenBLAS picked).
#[cfg(unix)]
pub fn restart_with_pinned_blas() -> Option<std::io::Error> {
    use std::os::unix::process::CommandExt;
    let (variable, value) = pinned_blas_kernels()?;
    let exe = match std::env::current_exe() {
        Ok(exe) => exe,
        Err(e) => return Some(e),
    };
    let mut args = std::env::args_os();
    let arg0 = args.next().unwrap_or_else(|| exe.clone().into_os_string());
    Some(std::process::Command::new(&exe).arg0(arg0).args(args).env(variable, value).exec())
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

#[cfg(test)]
mod tests {
    use super::unpinned_note;

    #[test]
    fn a_process_on_its_own_kernels_where_the_pin_applies_is_told() {
        let note = unpinned_note(true, Some("Cooperlake")).unwrap();
        assert!(note.contains("Cooperlake") && note.contains("OPENBLAS_CORETYPE=Haswell"), "{note}");
        // Pinned already, the pin not applying (a chosen kernel, a CPU without AVX2), or no OpenBLAS.
        assert_eq!(unpinned_note(true, Some("Haswell")), None);
        assert_eq!(unpinned_note(false, Some("Cooperlake")), None);
        assert_eq!(unpinned_note(true, None), None);
    }
}
