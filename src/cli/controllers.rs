//! Controllers the `episode` command can run, by name.

use std::sync::Arc;

use super::episode_args::EpisodeArgs;
use super::episode_controller::{default_expert_section, EpisodeController};
use super::trained_policy::ShadowedPolicy;
use super::CliError;
use crate::eval::EpisodeSpec;
use crate::expert::{build_expert, Expert};
use crate::robot::RobotDescription;
use crate::sim::{Actuation, Controller, PdHoldController};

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
pub const CONTROLLERS: &[&str] = &["stand", "expert", "policy"];

/// The gait an episode starts with when `--gait` is not given.
fn default_gait(desc: &RobotDescription) -> &'static str {
    if desc.feet.len() == 2 {
        "walk"
    } else {
        "trot"
    }
}

/// Builds the controller `args.controller` for `desc`, with the actuation its commands need.
pub fn build(
    desc: &Arc<RobotDescription>,
    args: &EpisodeArgs,
    switches: &[(f64, String)],
) -> Result<(Box<dyn EpisodeController>, Actuation), CliError> {
    if args.controller != "policy"
        && (args.policy.is_some() || args.shadow_expert || args.expert_drives)
    {
        return Err(CliError::Input(
            "--policy, --shadow-expert and --expert-drives need --controller policy".into(),
        ));
    }
    let torque = Actuation::Torque;
    match args.controller.as_str() {
        "stand" => {
            if !switches.is_empty() {
                return Err(CliError::Input("--switch needs --controller expert".into()));
            }
            Ok((Box::new(Plain(PdHoldController::stand(desc))), torque))
        }
        "policy" => {
            let dir = args.policy.as_ref().ok_or_else(|| {
                CliError::Input(
                    "--controller policy needs --policy DIR (e.g. \
                     results/quadruped_ood/policies/con_seed0)"
                        .into(),
                )
            })?;
            let spec = EpisodeSpec {
                grid: "cli".into(),
                gait: args
                    .gait
                    .clone()
                    .unwrap_or_else(|| default_gait(desc).into()),
                vx: args.vx,
                vy: args.vy,
                speed: crate::eval::command_polar::polar_of(args.vx, args.vy).0,
                direction_deg: crate::eval::command_polar::polar_of(args.vx, args.vy).1,
                episode: 0,
                seconds: args.seconds,
                switches: switches.to_vec(),
                pushes: Vec::new(),
            };
            let (c, actuation) =
                ShadowedPolicy::build(desc, dir, &spec, args.shadow_expert, args.expert_drives)?;
            Ok((Box::new(c), actuation))
        }
        "expert" => {
            let section = default_expert_section(desc);
            let gait = args.gait.as_deref().unwrap_or(default_gait(desc));
            let mut e = build_expert(desc, &section, gait, [args.vx, args.vy, args.yaw_rate], 1)
                .map_err(|e| CliError::Input(e.to_string()))?;
            for (t, g) in switches {
                e.request_gait(*t, g)
                    .map_err(|m| CliError::Input(format!("--switch {t}:{g}: {m}")))?;
            }
            Ok((Box::new(ExpertController(e)), torque))
        }
        other => Err(CliError::Input(format!(
            "unknown controller `{other}` for robot {} (known: {})",
            desc.name,
            CONTROLLERS.join(", ")
        ))),
    }
}
