//! Predictive gait simulation as an optimal-control problem (seed eq. 1–3,
//! PredSim formulation): implicit skeletal and muscle dynamics, Radau IIA
//! direct collocation, exact sparse derivatives by dual numbers with column
//! coloring, solved by IPOPT.

pub mod bounds;
pub mod collocation;
pub mod evaluate;
pub mod hyper_dual;
pub mod names;
pub mod opensim_files;
pub mod point;
pub mod results;
pub mod setup;
pub mod slow_twitch;
pub mod solution_file;
pub mod solve;
pub mod sparsity;
pub mod specific_tension;
pub mod surrogate_cache;
pub mod transcription;
