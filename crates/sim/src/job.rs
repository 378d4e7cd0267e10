//! One solve to run: a model, its settings, one guess, an output folder.

use crate::personalization::PersonalizationChoice;
use crate::solve_settings::SolveSettings;
use predgait_ocp::setup::SimulationSettings;
use std::path::Path;

/// A solve from one guess, every stage of its mesh continuation included,
/// written into `out`.
#[derive(Debug, Clone, Copy)]
pub struct Job<'a> {
    pub model: &'a Path,
    /// The problem's settings, a personalization already applied.
    pub settings: &'a SimulationSettings,
    pub solve: &'a SolveSettings,
    /// As given: "quasi-random", a motion file, or an earlier solution
    /// (solution.bin or the folder holding it).
    pub guess: &'a str,
    pub out: &'a Path,
    /// The personalization applied to `settings` (a child process applies it again).
    pub personalization: Option<&'a PersonalizationChoice>,
    /// No progress lines (IPOPT's iterations).
    pub quiet: bool,
    /// The folder of muscle-geometry surrogates the solves share
    /// ([`predgait_ocp::surrogate_cache`]); None: each solve fits its own.
    pub surrogate_cache: Option<&'a Path>,
}

impl<'a> Job<'a> {
    /// The same job with other settings, guess and folder (a stage or a guess of this one).
    pub fn with(&self, settings: &'a SimulationSettings, solve: &'a SolveSettings, guess: &'a str, out: &'a Path) -> Job<'a> {
        Job { settings, solve, guess, out, ..*self }
    }
}
