//! The simulator settings a simulating stage (collect, eval) runs with, from `[sim]`.

use crate::config::schema::{PhysicsBackend, SimSection};
use crate::sim::{Backend, SimOptions};

/// Default simulator settings with the experiment's physics backend.
pub fn sim_options(section: &SimSection) -> SimOptions {
    SimOptions {
        backend: match section.backend {
            PhysicsBackend::Rapier => Backend::Rapier,
            PhysicsBackend::Native => Backend::Native,
        },
        ..SimOptions::default()
    }
}
