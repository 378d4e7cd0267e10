//! Links the system IPOPT (Debian: `coinor-libipopt-dev`, 3.11.9) via pkg-config,
//! or, with the `ipopt-src` feature, IPOPT 3.14 built from source by that crate.

const HINT: &str = "install coinor-libipopt-dev: apt-get install -y coinor-libipopt-dev libopenblas-dev pkg-config";

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_IPOPT_SRC").is_some() {
        // IPOPT 3.14 compiled by the ipopt-src dependency (linked statically).
        println!("cargo:version=3.14.16");
        println!("cargo:rustc-env=PREDGAIT_IPOPT_VERSION=3.14.16");
        return;
    }
    println!("cargo:rerun-if-env-changed=PKG_CONFIG_PATH");
    match pkg_config::Config::new().atleast_version("3.11").probe("ipopt") {
        Ok(lib) => {
            // Exposed to dependents as DEP_IPOPT_VERSION and to this crate as IPOPT_VERSION.
            println!("cargo:version={}", lib.version);
            println!("cargo:rustc-env=PREDGAIT_IPOPT_VERSION={}", lib.version);
        }
        Err(e) => {
            let one_line = e.to_string().replace('\n', " ");
            println!("cargo:warning=IPOPT not found via pkg-config: {HINT} ({one_line})");
            panic!("\n\nIPOPT (pkg-config package `ipopt`) not found: {e}\n{HINT}\n\n");
        }
    }
}
