//! Building an expert from an experiment's `[expert]` section.

use std::sync::Arc;

use nalgebra::Vector3;

use super::biped::{BipedDcmExpert, BipedExpertOptions, BipedGait, GaitCommand};
use super::quadruped::foothold::VelocityCommand;
use super::quadruped::planner::{quadruped_gait, ContactPlanner};
use super::quadruped::{ExpertConfig, QuadrupedMpcExpert};
use super::Expert;
use crate::config::schema::{ExpertKind, ExpertSection};
use crate::gait::Gait;
use crate::robot::RobotDescription;

/// Why an expert could not be built.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// The gait is not one this expert knows.
    #[error("expert `{kind}` has no gait `{gait}` (known: {known})")]
    UnknownGait {
        /// Expert kind.
        kind: &'static str,
        /// Gait asked for.
        gait: String,
        /// Gaits available.
        known: String,
    },
    /// The expert rejected its configuration.
    #[error("{0}")]
    Expert(String),
    /// No expert of this kind exists for this robot yet.
    #[error("expert kind `{0}` is not available in this build")]
    Unavailable(&'static str),
}

/// The Go2 MPC configuration an `[expert]` section describes.
pub fn quadruped_config(
    desc: &RobotDescription,
    section: &ExpertSection,
    plan_switches: usize,
) -> Result<ExpertConfig, BuildError> {
    let mut cfg = ExpertConfig::for_robot(desc).map_err(|e| BuildError::Expert(e.to_string()))?;
    cfg.mpc.horizon = section.horizon_knots as usize;
    cfg.mpc.dt = section.knot_dt;
    cfg.mpc.mu = section.mu;
    cfg.replan_hz = section.replan_hz;
    let w = &section.weights;
    cfg.mpc.w_rpy = Vector3::from(w.orientation);
    cfg.mpc.w_pos = Vector3::from(w.position);
    cfg.mpc.w_omega = Vector3::from(w.angular_velocity);
    cfg.mpc.w_vel = Vector3::from(w.linear_velocity);
    cfg.mpc.w_force = w.force;
    // One more switch than the goals read, so switches passed between replans are covered.
    cfg.plan_switches = plan_switches + 1;
    Ok(cfg)
}

/// A named quadruped gait with the section's swing height.
pub fn quadruped_gait_for(section: &ExpertSection, name: &str) -> Result<Gait, BuildError> {
    let mut g = quadruped_gait(name, 4).ok_or_else(|| BuildError::UnknownGait {
        kind: ExpertKind::QuadrupedMpc.as_str(),
        gait: name.to_string(),
        known: ExpertKind::QuadrupedMpc.gaits().join(", "),
    })?;
    if !g.is_static() {
        g.swing_height = section.swing_height;
    }
    Ok(g)
}

/// What both the Go2 expert and its standalone planner are built from.
fn quadruped_parts(
    desc: &RobotDescription,
    section: &ExpertSection,
    gait: &str,
    command: [f64; 3],
    plan_switches: usize,
) -> Result<(ExpertConfig, Gait, VelocityCommand), BuildError> {
    let cfg = quadruped_config(desc, section, plan_switches)?;
    let g = quadruped_gait_for(section, gait)?;
    let cmd = VelocityCommand {
        vx: command[0],
        vy: command[1],
        yaw_rate: command[2],
    };
    Ok((cfg, g, cmd))
}

/// The expert of `section` for `desc`, starting in `gait` at `command`, publishing
/// `plan_switches` switches per foot.
pub fn build_expert(
    desc: &Arc<RobotDescription>,
    section: &ExpertSection,
    gait: &str,
    command: [f64; 3],
    plan_switches: usize,
) -> Result<Box<dyn Expert>, BuildError> {
    match section.kind {
        ExpertKind::QuadrupedMpc => {
            let (cfg, g, cmd) = quadruped_parts(desc, section, gait, command, plan_switches)?;
            let e = QuadrupedMpcExpert::new(desc.clone(), cfg, g, cmd)
                .map_err(|e| BuildError::Expert(e.to_string()))?;
            Ok(Box::new(e))
        }
        ExpertKind::BipedDcm => Ok(Box::new(biped_expert(desc, gait, command, plan_switches)?)),
    }
}

/// The Bolt DCM expert starting in `gait` (`walk`, `run`) at `command`, publishing
/// `plan_switches` + 1 switches per foot. The `[expert]` section's MPC fields (knots, weights,
/// μ, swing height) are quadruped settings and do not apply; the biped uses
/// [`BipedExpertOptions::default`] (UPSTREAM.md values).
pub fn biped_expert(
    desc: &Arc<RobotDescription>,
    gait: &str,
    command: [f64; 3],
    plan_switches: usize,
) -> Result<BipedDcmExpert, BuildError> {
    let g = BipedGait::parse(gait).ok_or_else(|| BuildError::UnknownGait {
        kind: ExpertKind::BipedDcm.as_str(),
        gait: gait.to_string(),
        known: ExpertKind::BipedDcm.gaits().join(", "),
    })?;
    let options = BipedExpertOptions {
        horizon: plan_switches + 1,
        ..BipedExpertOptions::default()
    };
    let schedule = vec![GaitCommand {
        t: 0.0,
        gait: g,
        vx: command[0],
        vy: command[1],
    }];
    let mut e = BipedDcmExpert::new(desc, options, schedule)
        .map_err(|e| BuildError::Expert(e.to_string()))?;
    e.set_command(command[0], command[1], command[2]);
    Ok(e)
}

/// The expert's contact planner alone (no MPC), for policies in closed loop.
pub fn build_planner(
    desc: &Arc<RobotDescription>,
    section: &ExpertSection,
    gait: &str,
    command: [f64; 3],
    plan_switches: usize,
) -> Result<ContactPlanner, BuildError> {
    match section.kind {
        ExpertKind::QuadrupedMpc => {
            let (cfg, g, cmd) = quadruped_parts(desc, section, gait, command, plan_switches)?;
            Ok(ContactPlanner::new(cfg, g, cmd, plan_switches + 1))
        }
        ExpertKind::BipedDcm => Err(BuildError::Unavailable("biped_dcm")),
    }
}
