//! Go2 expert: gait schedule -> footholds -> single-rigid-body convex MPC -> 1 kHz whole-body
//! torques. Pure-math parts (footholds, MPC, swing splines, published plan) have no robot-model
//! dependency; `whole_body`, `controller` and `grid` need the robot model and simulator.

mod as_expert;
pub mod centroidal;
pub mod controller;
pub mod foothold;
pub mod grid;
pub mod plan;
pub mod planner;
pub mod reference;
pub mod srb_mpc;
pub mod swing;
pub mod switch_trials;
pub mod whole_body;

pub use controller::{ExpertConfig, ExpertError, QuadrupedMpcExpert};
