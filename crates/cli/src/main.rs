//! `predgait` command-line interface: argument parsing and output only; the
//! work is done by the library crates.

mod cli;
mod model_cmd;
mod personalize_cmd;
mod simulate_cmd;
mod stats_cmd;
mod study_cmd;

use clap::{CommandFactory, Parser};
use std::process::ExitCode;

fn main() -> ExitCode {
    // Without arguments: the overview, as `--help` (exit 0).
    if std::env::args_os().len() <= 1 {
        let _ = cli::Cli::command().print_help();
        return ExitCode::SUCCESS;
    }
    // Usage errors exit 2 (clap's), --help and --version 0.
    let args = cli::Cli::parse();
    match cli::run(&args.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("predgait: error: {e}");
            ExitCode::from(2)
        }
    }
}
