//! `predgait` command-line interface: argument parsing and output only; the
//! work is done by the library crates.

mod cli;
mod evaluate_cmd;
mod model_cmd;
mod personalize_cmd;
mod simulate_cmd;
mod stats_cmd;
mod study_cmd;

use clap::{CommandFactory, Parser};
use std::process::ExitCode;

fn main() -> ExitCode {
    // The same OpenBLAS kernels on every machine, so that a solve takes the
    // same IPOPT path everywhere (predgait_ipopt::reproducible).
    #[cfg(unix)]
    if let Some(e) = predgait_ipopt::reproducible::restart_with_pinned_blas() {
        eprintln!(
            "predgait: note: could not restart with OpenBLAS's {} kernels ({e}); solves run on the kernels it picked",
            predgait_ipopt::reproducible::BLAS_CORE_TYPE
        );
    }
    // Without arguments: the overview, as `--help` (exit 0).
    if std::env::args_os().len() <= 1 {
        let _ = cli::Cli::command().print_help();
        return ExitCode::SUCCESS;
    }
    // A closed standard output (`predgait model inspect | head -1`) ends the
    // process as it ends other Unix tools, instead of a panic in println!.
    #[cfg(unix)]
    // SAFETY: restoring a signal's default disposition at start-up, before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // Usage errors exit 2 (clap's), --help and --version 0.
    let args = cli::Cli::parse();
    match cli::run(&args.command) {
        Ok(cli::Outcome::Done) => ExitCode::SUCCESS,
        Ok(cli::Outcome::NotConverged) => ExitCode::from(cli::EXIT_NOT_CONVERGED),
        Err(e) => {
            eprintln!("{}{e}", predgait_sim::executor::ERROR_PREFIX);
            ExitCode::from(cli::EXIT_ERROR)
        }
    }
}
