//! Errors of the biped expert.

/// What can go wrong in the biped expert.
#[derive(Debug, thiserror::Error)]
pub enum BipedError {
    /// The stepper QP could not be set up (a bug in the fixed structure).
    #[error("DCM stepper QP setup: {0}")]
    Setup(String),
    /// clarabel did not reach a solution.
    #[error("DCM stepper QP at t = {t:.3} s: solver status {status}")]
    Solve {
        /// Time in the step, seconds.
        t: f64,
        /// clarabel's status.
        status: String,
    },
    /// The robot description lacks something the expert needs.
    #[error("robot `{robot}`: {what}")]
    Robot {
        /// Robot name.
        robot: String,
        /// What is missing or wrong.
        what: String,
    },
    /// A simulation call failed.
    #[error("simulation: {0}")]
    Sim(#[from] crate::sim::SimError),
}
