//! Evaluation: grids of commanded episodes, trained policies in closed loop, the paper's metrics.

pub mod command_polar;
pub mod goal_planner;
pub mod grid;
pub mod metrics;
pub mod observation;
pub mod open_loop;
pub mod policy_controller;

pub use goal_planner::GoalPlanner;
pub use grid::{expand_grid, EpisodeSpec};
pub use metrics::{in_range, scaled_error};
pub use policy_controller::{
    policy_controller, PolicyController, PolicyControllerError, PolicyStart,
};
