//! Controllers the `episode` command can run, by name.

use std::sync::Arc;

use super::episode_cmd::EpisodeArgs;
use super::CliError;
use crate::config::schema::{ExpertKind, ExpertSection};
use crate::expert::{build_expert, Expert};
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

struct ExpertController(Box<dyn Expert>);

impl EpisodeController for ExpertController {
    fn as_controller(&mut self) -> &mut dyn Controller {
        self.0.as_mut()
    }
    fn stats(&self) -> Option<serde_json::Value> {
        Some(self.0.stats())
    }
}

/// Names accepted by `--controller`.
pub const CONTROLLERS: &[&str] = &["stand", "expert"];

/// The expert section a robot uses when no experiment file says otherwise.
pub fn default_expert_section(desc: &RobotDescription) -> ExpertSection {
    let mut section = ExpertSection::default();
    if desc.feet.len() == 2 {
        section.kind = ExpertKind::BipedDcm;
    }
    section
}

/// Builds the controller `args.controller` for `desc`.
pub fn build(
    desc: &Arc<RobotDescription>,
    args: &EpisodeArgs,
    switches: &[(f64, String)],
) -> Result<Box<dyn EpisodeController>, CliError> {
    match args.controller.as_str() {
        "stand" => {
            if !switches.is_empty() {
                return Err(CliError::Input("--switch needs --controller expert".into()));
            }
            Ok(Box::new(Plain(PdHoldController::stand(desc))))
        }
        "expert" => {
            let section = default_expert_section(desc);
            let default_gait = if desc.feet.len() == 2 { "walk" } else { "trot" };
            let gait = args.gait.as_deref().unwrap_or(default_gait);
            let mut e = build_expert(desc, &section, gait, [args.vx, args.vy, args.yaw_rate], 1)
                .map_err(|e| CliError::Input(e.to_string()))?;
            for (t, g) in switches {
                e.request_gait(*t, g)
                    .map_err(|m| CliError::Input(format!("--switch {t}:{g}: {m}")))?;
            }
            Ok(Box::new(ExpertController(e)))
        }
        other => Err(CliError::Input(format!(
            "unknown controller `{other}` for robot {} (known: {})",
            desc.name,
            CONTROLLERS.join(", ")
        ))),
    }
}
