//! Model-predictive experts: quadruped convex MPC and biped DCM stepper.

pub mod biped;
mod build;
mod interface;
pub mod quadruped;
mod snapshot;
pub mod solve_times;

pub use build::{
    biped_expert, build_expert, build_planner, quadruped_config, quadruped_gait_for, BuildError,
};
pub use interface::Expert;
pub use snapshot::ExpertSnapshot;
