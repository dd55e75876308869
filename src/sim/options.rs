//! Simulation settings: step size, solver effort, contact stiffness, actuation mode.

use serde::{Deserialize, Serialize};

use super::actuation::Actuation;
use super::backend::Backend;

/// How the simulator integrates and actuates the robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimOptions {
    /// The physics engine.
    pub backend: Backend,
    /// Physics step, seconds (1 kHz by default, as upstream).
    pub dt: f64,
    /// rapier solver iterations (substeps) per step. Each costs a mass-matrix factorisation;
    /// stance and trotting behave the same at 1..8 (see BENCHMARKS.md), so 1 is the default.
    /// The native backend factorises once per step and iterates its contact solve to
    /// convergence, so it ignores this.
    pub solver_iterations: usize,
    /// Natural frequency (Hz) of the foot–ground contact spring; stiffer = less penetration.
    /// Both backends act on it only once a contact penetrates (a soft step, as Box2D's).
    pub contact_frequency: f64,
    /// Damping ratio of the foot–ground contact spring.
    pub contact_damping_ratio: f64,
    /// Ground friction coefficient; `None` takes the robot description's.
    pub friction: Option<f64>,
    /// Whether links of the robot collide with each other.
    pub self_collision: bool,
    /// How controller commands turn into torques.
    pub actuation: Actuation,
    /// Whether the ground plane exists (off for fixed-base tests hanging in the air).
    pub ground: bool,
    /// Whether revolute joints stop at their URDF position range (the robot's hard stops).
    /// Without them a leg can be driven through its own body by a bounded torque.
    pub joint_limits: bool,
    /// Gravity in the world frame (m/s²). Tilting it stands in for an inclined ground in tests;
    /// the experts plan with 9.81 m/s² along −z, so experiments keep the default.
    pub gravity: [f64; 3],
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            backend: Backend::default(),
            dt: 0.001,
            solver_iterations: 1,
            contact_frequency: 300.0,
            contact_damping_ratio: 5.0,
            friction: None,
            self_collision: false,
            actuation: Actuation::Torque,
            ground: true,
            joint_limits: true,
            gravity: [0.0, 0.0, -crate::robot::GRAVITY],
        }
    }
}
