//! Controllers the `episode` command can run, by name.

use super::episode_cmd::EpisodeArgs;
use super::CliError;
use crate::robot::RobotDescription;
use crate::sim::{Controller, PdHoldController};

/// A controller plus what it can report after the episode.
pub trait EpisodeController {
    /// The controller to run.
    fn as_controller(&mut self) -> &mut dyn Controller;
    /// Statistics to report (e.g. MPC solve times), if any.
    fn stats(&self) -> Option<serde_json::Value> {
        None
    }
}

struct Plain<C: Controller>(C);

impl<C: Controller> EpisodeController for Plain<C> {
    fn as_controller(&mut self) -> &mut dyn Controller {
        &mut self.0
    }
}

/// Names accepted by `--controller`.
pub const CONTROLLERS: &[&str] = &["stand"];

/// Builds the controller `args.controller` for `desc`.
pub fn build(
    desc: &RobotDescription,
    args: &EpisodeArgs,
    switches: &[(f64, String)],
) -> Result<Box<dyn EpisodeController>, CliError> {
    let _ = switches;
    match args.controller.as_str() {
        "stand" => Ok(Box::new(Plain(PdHoldController::stand(desc)))),
        other => Err(CliError::Input(format!(
            "unknown controller `{other}` for robot {} (known: {})",
            desc.name,
            CONTROLLERS.join(", ")
        ))),
    }
}
