//! The robot a stage simulates, as a key input: one digest of every file the robot loader
//! reads, shared by every stage that loads the robot (collect, the expert and policy evals).

use std::path::PathBuf;

use serde_json::json;

use crate::config::schema::{ExpertKind, Observation};
use crate::config::Resolved;
use crate::engine::key::file_digest;
use crate::engine::stage::StageError;
use crate::robot::{RobotDescription, RobotError, StateLayout};

/// Where a stage's robot comes from: its folder and the experiment's `[robot] observation`
/// override, applied every time the robot is loaded (at plan time and in the stage).
#[derive(Debug, Clone)]
pub struct RobotSource {
    /// The robot folder.
    pub dir: PathBuf,
    /// The state layout in place of robot.toml's, when the experiment sets one.
    pub observation: Option<StateLayout>,
}

impl RobotSource {
    /// The experiment's robot.
    pub fn of(resolved: &Resolved) -> Self {
        Self {
            dir: robot_dir(resolved),
            observation: resolved.config.robot.observation.map(state_layout),
        }
    }

    /// Loads the description with the override applied.
    pub fn load(&self) -> Result<RobotDescription, RobotError> {
        let mut desc = RobotDescription::load(&self.dir)?;
        if let Some(layout) = self.observation {
            desc.observation = layout;
        }
        Ok(desc)
    }
}

/// The robot layer's layout for a config `observation`.
pub fn state_layout(o: Observation) -> StateLayout {
    match o {
        Observation::Generic => StateLayout::Generic,
        Observation::BoltUpstream => StateLayout::BoltUpstream,
        Observation::BoltHeading => StateLayout::BoltHeading,
    }
}

/// The robot folder an experiment names (`[robot] dir`, else `robots/<name>`).
pub fn robot_dir(resolved: &Resolved) -> PathBuf {
    PathBuf::from(resolved.config.robot.resolved_dir())
}

/// Loads the experiment's robot (so a bad robot, or an expert kind that cannot drive it, fails
/// before anything runs, naming the config line that chose it) and returns it with
/// `{file: blake3}` of every file the loader read.
pub fn load_robot(
    resolved: &Resolved,
) -> Result<(RobotDescription, serde_json::Value), StageError> {
    let source = RobotSource::of(resolved);
    let dir = &source.dir;
    let key = if resolved.config.robot.dir.is_some() {
        "robot.dir"
    } else {
        "robot.name"
    };
    let desc = source.load().map_err(|e| {
        format!(
            "{key} (set at {}) names robot folder {}: {e}",
            resolved.provenance.get(key),
            dir.display()
        )
    })?;
    let kind = resolved.config.expert.kind;
    if desc.feet.len() != kind.feet() {
        let drives: Vec<String> = ExpertKind::ALL
            .iter()
            .map(|k| format!("`{}` drives {}", k.as_str(), k.feet()))
            .collect();
        return Err(format!(
            "expert.kind (set at {}): expected an expert for a robot with {} feet, found `{}`, \
             which drives {} feet ({})",
            resolved.provenance.get("expert.kind"),
            desc.feet.len(),
            kind.as_str(),
            kind.feet(),
            drives.join(", "),
        )
        .into());
    }
    let mut files = serde_json::Map::new();
    for f in desc.input_files() {
        let digest = file_digest(&f).map_err(|e| format!("cannot read {}: {e}", f.display()))?;
        files.insert(f.display().to_string(), json!(digest));
    }
    Ok((desc, serde_json::Value::Object(files)))
}
