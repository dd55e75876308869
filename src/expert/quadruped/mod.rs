//! Go2 expert: gait schedule -> footholds -> single-rigid-body convex MPC -> 1 kHz whole-body
//! torques. Pure-math parts (footholds, MPC, swing splines, published plan) have no robot-model
//! dependency.

pub mod foothold;
pub mod plan;
pub mod reference;
pub mod srb_mpc;
pub mod swing;
