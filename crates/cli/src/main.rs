//! `predgait` command-line interface: argument parsing and output only; the
//! work is done by the library crates.

mod args;
mod model_cmd;
mod personalize_cmd;
mod simulate_cmd;
mod stats_cmd;
mod study_cmd;

use std::process::ExitCode;

const USAGE: &str = "\
predgait — predictive simulation of human gait

USAGE:
  predgait model inspect [MODEL.osim] [--json]
  predgait model eval [MODEL.osim] [--state STATE.json] [--limit-torques predsim|none] [--json]
  predgait model surrogates [MODEL.osim] [--tolerance M] [--samples N]
                            [--range NAME=LO:HI,...] [--json]
  predgait simulate [--model MODEL.osim] [--config SIM.toml] [--speed M_PER_S]
                    [--guess quasi-random|FILE.mot]... [--mesh N] [--max-iter K]
                    [--jobs J] [--personalization P.json --variant V] --out DIR
      several --guess (or a comma-separated list): each solved in DIR/guess-K/,
      the lowest-cost converged solution copied to DIR
  predgait personalize PARTICIPANT.toml --out DIR [--tables TABLES.toml]
  predgait stats spm-paired --a A.csv --b B.csv [--alpha 0.05] [--one-tailed] [--json]
  predgait stats shapley --values V.json [--json]
  predgait study run STUDY.toml [--workers N]
  predgait study status STUDY.toml [--json]
  predgait study submit STUDY.toml --slurm [--no-submit] [--partition P] [--time T]
                        [--cpus-per-task N] [--max-parallel K]
  predgait study task STUDY.toml [ID]       (ID defaults to $SLURM_ARRAY_TASK_ID)
  predgait study collect STUDY.toml
  predgait --help | --version

MODEL.osim defaults to the registry-shipped gait9dof18musc model
(models/registry/, fetched by scripts/fetch-models.sh).
SI units and radians throughout.";

fn main() -> ExitCode {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    match run(&argv) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("predgait: error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run(argv: &[String]) -> Result<(), String> {
    let first = argv.first().map(String::as_str);
    match first {
        None | Some("--help") | Some("-h") | Some("help") => {
            println!("{USAGE}");
            Ok(())
        }
        Some("--version") | Some("-V") => {
            println!("predgait {}", env!("CARGO_PKG_VERSION"));
            Ok(())
        }
        Some("model") => model_cmd::run(&argv[1..]),
        Some("stats") => stats_cmd::run(&argv[1..]),
        Some("simulate") => simulate_cmd::parse(&argv[1..]).and_then(|a| simulate_cmd::run(&a)),
        Some("personalize") => personalize_cmd::run(&argv[1..]),
        Some("study") => study_cmd::run(&argv[1..]),
        Some(other) => Err(format!("unknown command '{other}'\n\n{USAGE}")),
    }
}
