//! Model-predictive experts: quadruped convex MPC and biped DCM stepper.
pub mod biped;
