//! Debian's sequential MUMPS for ipopt-src: headers (the sequential MPI stub
//! first) and libraries, with the system LAPACK/BLAS IPOPT also needs.
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:include=/usr/include/mumps_seq:/usr/include");
    println!("cargo:coinflags=MUMPS");
    for lib in ["dmumps_seq", "mumps_common_seq", "pord_seq", "mpiseq_seq", "lapack", "blas"] {
        println!("cargo:rustc-link-lib=dylib={lib}");
    }
}
