//! The command line (clap derive): the top-level commands, dispatch, and the
//! value parsers the commands' arguments share. Each command's arguments are
//! defined next to its code (`*_cmd.rs`).

use crate::{evaluate_cmd, model_cmd, personalize_cmd, simulate_cmd, stats_cmd, study_cmd};
use clap::{Parser, Subcommand};

/// predgait — predictive simulation of human gait
#[derive(Parser, Debug)]
#[command(
    name = "predgait",
    version,
    after_help = "MODEL.osim defaults to the registry-shipped gait9dof18musc model (models/registry/, fetched by \
                  scripts/fetch-models.sh; PREDGAIT_DEFAULT_MODEL overrides it). SI units and radians throughout."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Inspect a model, evaluate it at a state, fit muscle-path surrogates
    #[command(subcommand)]
    Model(model_cmd::ModelCommand),
    /// A predictive simulation from a model, written to a folder
    Simulate(simulate_cmd::SimulateArgs),
    /// The cost terms and physics of the problem at a given trajectory (predgait's or PredSim's)
    Evaluate(evaluate_cmd::EvaluateArgs),
    /// The seed's eight models of a participant from a clinical exam
    Personalize(personalize_cmd::PersonalizeArgs),
    /// The study's statistics as standalone commands
    #[command(subcommand)]
    Stats(stats_cmd::StatsCommand),
    /// The eight-model study from one STUDY.toml: local runs, Slurm job arrays, report
    #[command(subcommand)]
    Study(study_cmd::StudyCommand),
}

/// How a command that ran ended (errors are `Err`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Done: a simulation converged, a study has a converged solve per model (exit 0).
    Done,
    /// Ran to its end with results, but a simulation did not converge or a
    /// study's model has no converged solve (exit 3).
    NotConverged,
}

/// The exit codes (README, "Exit codes").
pub const EXIT_ERROR: u8 = 2;
pub const EXIT_NOT_CONVERGED: u8 = predgait_formats::summary::NOT_CONVERGED_EXIT as u8;

pub fn run(command: &Command) -> Result<Outcome, String> {
    let done = |r: Result<(), String>| r.map(|()| Outcome::Done);
    match command {
        Command::Model(c) => done(model_cmd::run(c)),
        Command::Simulate(a) => simulate_cmd::run(a),
        Command::Evaluate(a) => done(evaluate_cmd::run(a)),
        Command::Personalize(a) => done(personalize_cmd::run(a)),
        Command::Stats(c) => done(stats_cmd::run(c)),
        Command::Study(c) => study_cmd::run(c),
    }
}

/// A positive finite number.
pub fn positive_number(s: &str) -> Result<f64, String> {
    s.parse::<f64>().ok().filter(|x| *x > 0.0 && x.is_finite()).ok_or_else(|| "expected a positive number".to_string())
}

/// A positive walking or running speed (m/s), within predgait-sim's limit.
pub fn walking_speed(s: &str) -> Result<f64, String> {
    positive_number(s).and_then(predgait_sim::config::speed_limit)
}

/// A number in the open interval (0, 1).
pub fn open_unit_interval(s: &str) -> Result<f64, String> {
    s.parse::<f64>().ok().filter(|x| *x > 0.0 && *x < 1.0).ok_or_else(|| "expected a number in (0, 1)".to_string())
}

/// An integer ≥ `MIN`.
pub fn at_least<const MIN: usize>(s: &str) -> Result<usize, String> {
    s.parse::<usize>().ok().filter(|n| *n >= MIN).ok_or_else(|| format!("expected an integer ≥ {MIN}"))
}

/// A non-negative `i32` (IPOPT's integer options).
pub fn non_negative_i32(s: &str) -> Result<i32, String> {
    s.parse::<i32>().ok().filter(|n| *n >= 0).ok_or_else(|| "expected a non-negative integer".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn command_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn value_parsers() {
        assert_eq!(positive_number("1.5"), Ok(1.5));
        for bad in ["0", "-1", "inf", "NaN", "x", ""] {
            assert!(positive_number(bad).is_err(), "{bad}");
        }
        assert_eq!(open_unit_interval("0.05"), Ok(0.05));
        assert!(open_unit_interval("1").is_err() && open_unit_interval("0").is_err());
        assert_eq!(at_least::<2>("2"), Ok(2));
        assert!(at_least::<2>("1").is_err() && at_least::<1>("-1").is_err());
        assert_eq!(non_negative_i32("0"), Ok(0));
        assert!(non_negative_i32("-3").is_err());
    }
}
