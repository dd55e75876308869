//! Which physics engine steps the robot, and the one dispatch point between them.

use std::str::FromStr;

use nalgebra::{DVector, Vector3};
use serde::{Deserialize, Serialize};

use super::native::NativeBackend;
use super::options::SimOptions;
use super::rapier_backend::RapierBackend;
use super::state::RobotState;
use super::SimError;
use crate::robot::RobotDescription;

/// The physics engine behind [`super::Simulator`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Backend {
    /// rapier3d multibody (f32, reduced coordinates).
    #[default]
    Rapier,
    /// The project's own dynamics: CRBA/RNEA in f64, one factorisation per step, contact-space
    /// Gauss–Seidel with Coulomb friction (`src/sim/native/`).
    Native,
}

impl Backend {
    /// Every backend, for listings and errors.
    pub const ALL: [Backend; 2] = [Backend::Rapier, Backend::Native];

    /// Its name in TOML and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Rapier => "rapier",
            Backend::Native => "native",
        }
    }
}

impl FromStr for Backend {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Backend::ALL
            .into_iter()
            .find(|b| b.name() == s)
            .ok_or_else(|| format!("unknown physics backend `{s}` (expected rapier or native)"))
    }
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The engine of one simulator.
pub(crate) enum Physics {
    Rapier(Box<RapierBackend>),
    Native(Box<NativeBackend>),
}

impl Physics {
    /// Builds the engine `options.backend` names.
    pub fn new(desc: &RobotDescription, options: &SimOptions) -> Result<Self, SimError> {
        Ok(match options.backend {
            Backend::Rapier => Physics::Rapier(Box::new(RapierBackend::new(desc, options)?)),
            Backend::Native => Physics::Native(Box::new(NativeBackend::new(desc, options)?)),
        })
    }

    /// Puts the robot exactly at (q, v).
    pub fn set_state(&mut self, q: &DVector<f64>, v: &DVector<f64>) -> Result<(), SimError> {
        match self {
            Physics::Rapier(p) => p.set_state(q, v),
            Physics::Native(p) => {
                p.set_state(q, v);
                Ok(())
            }
        }
    }

    /// One step with joint torques and world forces at body centres of mass.
    pub fn step(
        &mut self,
        torques: &[f64],
        forces: &[(usize, Vector3<f64>)],
    ) -> Result<(), SimError> {
        match self {
            Physics::Rapier(p) => {
                p.step(torques, forces);
                Ok(())
            }
            Physics::Native(p) => p.step(torques, forces),
        }
    }

    /// Writes the state after the last step (or reset) into `s`.
    pub fn read_state(&self, s: &mut RobotState, dt: f64, after_step: bool) {
        match self {
            Physics::Rapier(p) => p.read_state(s, dt, after_step),
            Physics::Native(p) => p.read_state(s, after_step),
        }
    }

    /// Gauss–Seidel sweeps of the last contact solve (native backend only).
    pub fn solver_sweeps(&self) -> Option<usize> {
        match self {
            Physics::Rapier(_) => None,
            Physics::Native(p) => Some(p.solver_sweeps()),
        }
    }
}
