//! predgait's study pipeline (seed: "Outcome measures and statistical analysis"):
//!
//! - configuration: [`study_config`] (the study TOML), [`participant`] (the study's part of a
//!   participant TOML), both read through `predgait-formats`;
//! - execution: [`store`] (the result store, atomic per solve), [`executor`] (personalize / simulate
//!   as subprocesses through their CLI contracts), [`runner`] (local workers, Slurm tasks, status),
//!   [`variants`] (variants that are the same model, solved once), [`schedule`] (the order of a
//!   local run's solves), [`slurm`] (sbatch job-array script);
//! - measured and predicted gait: [`dofs`], [`gait_cycle`], [`gait_events`] (GRF),
//!   [`marker_events`] (Zeni et al. 2008), [`walking_speed`], [`ik_check`], [`predicted`];
//! - statistics: [`agreement`] (RMSD, Pearson r, median/IQR, MID), [`spm`] (SPM1D paired t-test with
//!   random-field-theory inference, numerically equal to spm1d 0.4), [`shapley`](mod@shapley);
//! - [`analysis`] (all of it from the store) and [`report`] (HTML/SVG, CSV, JSON).
//!
//! Supporting modules: [`rft`] (1D RFT for t fields), [`special`] (Student t distribution functions),
//! [`error`], [`svg`].

pub mod agreement;
pub mod analysis;
pub mod dofs;
pub mod error;
pub mod executor;
pub mod gait_cycle;
pub mod gait_events;
pub mod ik_check;
pub mod inputs;
pub mod marker_events;
pub mod participant;
pub mod predicted;
pub mod report;
pub mod rft;
pub mod runner;
pub mod schedule;
pub mod shapley;
pub mod slurm;
pub mod special;
pub mod spm;
pub mod store;
pub mod study_config;
pub mod svg;
pub mod variants;
pub mod walking_speed;

pub use error::{Sample, StatsError};
pub use shapley::{shapley, EightModels, PairContributions, ShapleyResult};
pub use spm::{ttest_paired, Cluster, SpmInference, SpmT};
