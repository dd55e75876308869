//! gaitlab: learn multi-gait legged locomotion policies from MPC experts, declared as TOML
//! experiments. See `ARCHITECTURE.md` for the map and its invariants.

pub mod cli;
pub mod config;
pub mod dataset;
pub mod engine;
pub mod eval;
pub mod expert;
pub mod gait;
pub mod goal;
pub mod plot;
pub mod policy;
pub mod robot;
pub mod sim;
pub mod stages;
