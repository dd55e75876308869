//! Bolt (point-footed biped) expert: the reactive_planners DCM step-location and step-timing QP
//! (clarabel, every control tick), swing-foot trajectories re-targeted to the moving step, a
//! centroidal force controller through the stance leg and per-phase impedance control.
//!
//! Public API:
//! - [`BipedGait`], [`GaitParams`]: walk/run timing, DCM frequency and bounds (Bolt's step
//!   timing lives here, not in `crate::gait`).
//! - [`DcmStepper`] (`new`, `solve(&StepperInput) -> Result<StepSolution, BipedError>`) and
//!   [`nominal_offset`]: the QP and its periodic-gait nominal values.
//! - [`SwingTrajectory`]: quintic swing to a moving target with a fixed apex.
//! - [`CentroidalController`], [`ImpedanceGains`]: stance force and joint torques.
//! - [`BipedDcmExpert`]: the `sim::Controller`, with [`GaitCommand`] schedules and a published
//!   plan ([`BipedDcmExpert::switches`], [`BipedDcmExpert::switches_at`],
//!   [`BipedDcmExpert::phase`]); also a [`crate::expert::Expert`] (`set_command`,
//!   `request_gait` walk ↔ run at any time, taking over at the next touchdown, `goal_switches`,
//!   `gait_phase`, `stats`, and `snapshot`/`restore` of its [`StepState`] for restarts).
//! - [`run_grid`], [`GridRow`]: survival and velocity error over a command grid;
//!   [`switch_sequences`] (Table II walk/run sequences) and [`polar_walk`] (36 directions).

mod as_expert;
mod centroidal;
mod controller;
mod dcm_stepper;
mod error;
mod gait;
mod grid;
mod impedance;
mod step_state;
mod swing;

pub use centroidal::{CentroidalController, CentroidalGains, CentroidalTarget};
pub use controller::{BipedDcmExpert, BipedExpertOptions, GaitCommand};
pub use dcm_stepper::{nominal_offset, DcmStepper, StepSolution, StepperInput, StepperWeights};
pub use error::BipedError;
pub use gait::{BipedGait, GaitParams};
pub use grid::{
    grid_commands, polar_walk, run_expert_episode, run_grid, sample_sequence, switch_sequences,
    GridRow, PolarRow, SequenceRow,
};
pub use impedance::ImpedanceGains;
pub use step_state::StepState;
pub use swing::SwingTrajectory;
