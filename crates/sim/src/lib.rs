//! Predictive simulation as a library: what `predgait simulate` does,
//! without the binary.
//!
//! - [`config`]: SIM.toml ([`predgait_formats::SimConfig`]) resolved into the
//!   problem's [`SimulationSettings`](predgait_ocp::setup::SimulationSettings)
//!   and the solve's [`SolveSettings`], and back into settings.toml;
//! - [`strategy`]: the named solve strategies (IPOPT settings per problem class);
//! - [`personalization`]: a personalized variant's parameters applied;
//! - [`mesh_solve`]: one IPOPT solve on one mesh, every output file written;
//! - [`simulate`]: several guesses and mesh continuation around it, run by an
//!   [`executor`] (this process, or child `predgait simulate` processes);
//! - [`evaluate`]: the problem's cost and physics at a given trajectory
//!   (predgait's or PredSim's), compared with PredSim's own figures;
//! - [`stall`]: the watchdog that kills a child's solve stuck in one iteration;
//! - [`progress`]: where the progress lines go.
//!
//! ```no_run
//! use predgait_sim::{config, executor::InProcess, progress::Console, simulate::Simulation};
//! let (settings, solve) = config::read_config("examples/predsim-cp-2d.toml".as_ref())?;
//! let sim = Simulation {
//!     model: "BCN_CP1_PredSim.osim".into(),
//!     settings: predgait_ocp::setup::SimulationSettings { speed: 1.124, ..settings },
//!     solve,
//!     guesses: vec!["quasi-random".into()],
//!     out: "out/bcn".into(),
//!     jobs: 1,
//!     personalization: None,
//!     quiet: false,
//!     force: false,
//!     surrogate_cache: None,
//! };
//! let summary = sim.run(&InProcess, &Console)?;
//! println!("{} after {} iterations: {}", summary.status, summary.iterations, summary.objective);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod config;
pub mod error;
pub mod evaluate;
pub mod executor;
pub mod job;
pub mod mesh_solve;
pub mod motion_tables;
pub mod output_folder;
pub mod personalization;
mod plot;
pub mod progress;
pub mod simulate;
pub mod solve_settings;
pub mod stall;
pub mod strategy;

pub use error::SimError;
pub use simulate::Simulation;
pub use solve_settings::SolveSettings;
