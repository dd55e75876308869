//! Simulation of a robot on flat ground: actuation, state readout, contacts, pushes,
//! termination, and the episode loop with its [`Controller`] trait.
//!
//! Two physics backends sit behind one [`Simulator`] ([`Backend`]): rapier3d (f32, glam types
//! confined to `rapier_backend.rs`, `world.rs`, `contact.rs`, `convert.rs`) and the project's
//! own generalised-coordinate dynamics (`native/`). The simulator is built from our own
//! [`crate::robot`] model and knows nothing of experts or policies.

mod actuation;
mod backend;
mod contact;
mod convert;
mod episode;
mod native;
mod options;
mod push;
mod rapier_backend;
mod simulator;
mod stand;
mod state;
mod termination;
mod world;

pub use actuation::Actuation;
pub use backend::Backend;
pub use episode::{
    run_episode, state_vectors, Controller, EpisodeOptions, EpisodeOutcome, TraceSample,
};
pub use options::SimOptions;
pub use push::{random_pushes, Push, PushDirection, PushDistribution, PushRate};
pub use simulator::Simulator;
pub use stand::{standing_feedforward, PdHoldController, PdTrajectoryController};
pub use state::RobotState;
pub use termination::{TerminationLimits, TerminationReason};

/// Errors of the simulation layer.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A setting is out of range.
    #[error("simulation option `{key}`: expected {expected}, got {got}")]
    Option {
        /// The option's name.
        key: &'static str,
        /// What is accepted.
        expected: &'static str,
        /// What was given.
        got: String,
    },
    /// A vector has the wrong length.
    #[error("{what}: expected {expected}, got {got}")]
    Dimension {
        /// Which vector.
        what: &'static str,
        /// Expected size.
        expected: String,
        /// Given size.
        got: String,
    },
    /// A name does not match any link of the robot.
    #[error("unknown link `{link}` (links: {known})")]
    UnknownLink {
        /// The name asked for.
        link: String,
        /// The names available.
        known: String,
    },
    /// NaN or infinity where a finite value is required.
    #[error("non-finite values in {0}")]
    NonFinite(&'static str),
    /// The robot cannot be turned into a rapier multibody.
    #[error("cannot build the simulation: {0}")]
    Build(String),
    /// An invariant of this module broke (a bug).
    #[error("internal simulator error: {0}")]
    Internal(&'static str),
}
