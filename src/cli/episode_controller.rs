//! What the `episode` command runs: a controller that can report statistics afterwards, and
//! the expert a robot gets when no experiment file names one.

use crate::config::schema::{ExpertKind, ExpertSection};
use crate::robot::RobotDescription;
use crate::sim::Controller;

/// A controller plus what it can report after the episode.
pub trait EpisodeController {
    /// The controller to run.
    fn as_controller(&mut self) -> &mut dyn Controller;
    /// Statistics to report (e.g. MPC solve times), if any.
    fn stats(&self) -> Option<serde_json::Value> {
        None
    }
}

/// The expert section a robot uses when no experiment file says otherwise.
pub fn default_expert_section(desc: &RobotDescription) -> ExpertSection {
    let mut section = ExpertSection::default();
    if desc.feet.len() == 2 {
        section.kind = ExpertKind::BipedDcm;
    }
    section
}
