//! A trained policy in closed loop: observation from the simulated state, goal blocks from the
//! same contact planner the expert uses (no MPC solve), action from the MLP.

use std::sync::Arc;

use crate::config::schema::ExpertSection;
use crate::dataset::{DatasetSchema, SampleState};
use crate::goal::{write_blocks, FootSwitch, GoalBlock, GoalInputs};
use crate::policy::{ActionKind, Policy};
use crate::robot::{RobotDescription, StateLayout};
use crate::sim::{Actuation, Controller, RobotState};

use super::goal_planner::GoalPlanner;
use super::grid::EpisodeSpec;
use super::observation::{state_width, write_state_features};

/// Why a policy controller cannot be assembled.
#[derive(Debug, thiserror::Error)]
pub enum PolicyControllerError {
    /// The checkpoint's input layout is not what this observation builder writes.
    #[error("policy inputs do not match the observation: {0}")]
    Layout(String),
    /// A gait the planner does not know.
    #[error("unknown gait `{0}`")]
    Gait(String),
    /// The expert's contact planner could not be built for the start.
    #[error("contact planner: {0}")]
    Planner(String),
}

/// Where a closed-loop policy starts: gait, command and the gait switches known in advance.
pub struct PolicyStart<'a> {
    /// Gait at the start.
    pub gait: &'a str,
    /// Commanded (vx, vy, yaw rate).
    pub command: [f64; 3],
    /// Gait switches (time, gait).
    pub switches: &'a [(f64, String)],
}

impl<'a> PolicyStart<'a> {
    /// The start of an eval grid's episode: its gait, command and switches.
    pub fn of(spec: &'a EpisodeSpec) -> Self {
        Self {
            gait: &spec.gait,
            command: [spec.vx, spec.vy, 0.0],
            switches: &spec.switches,
        }
    }
}

/// A policy in closed loop from `start`, with its goal blocks built online by the expert's
/// contact planner, and the actuation its actions need.
pub fn policy_controller(
    desc: &Arc<RobotDescription>,
    expert: &ExpertSection,
    policy: Policy,
    blocks: &[GoalBlock],
    action: ActionKind,
    schema: &DatasetSchema,
    start: &PolicyStart<'_>,
) -> Result<(PolicyController, Actuation), PolicyControllerError> {
    let cmd = start.command;
    // The planner publishes at least one switch per foot (the contact flags need it).
    let k = GoalBlock::switches_read(blocks).max(1);
    let planner = GoalPlanner::build(desc, expert, start.gait, cmd, k)
        .map_err(|e| PolicyControllerError::Planner(e.to_string()))?;
    let actuation = match action {
        ActionKind::Pd => Actuation::Pd {
            kp: desc.policy_kp.clone(),
            kd: desc.policy_kd.clone(),
        },
        ActionKind::Torque => Actuation::Torque,
    };
    let controller = PolicyController::new(
        policy,
        planner,
        schema,
        blocks.to_vec(),
        cmd,
        start.switches,
    )?;
    Ok((controller, actuation))
}

/// Policy + planner, one per episode.
pub struct PolicyController {
    policy: Policy,
    planner: GoalPlanner,
    blocks: Vec<GoalBlock>,
    contact_k: usize,
    gaits: Vec<String>,
    command: [f64; 3],
    layout: StateLayout,
    n_state: usize,
    sample: SampleState,
    switches: Vec<Vec<FootSwitch>>,
    obs: Vec<f64>,
    action: Vec<f64>,
}

impl PolicyController {
    /// Assembles the controller and checks that the policy's stored input names are the
    /// schema's state features followed by `blocks`' goal features, in order.
    pub fn new(
        policy: Policy,
        planner: impl Into<GoalPlanner>,
        schema: &DatasetSchema,
        blocks: Vec<GoalBlock>,
        command: [f64; 3],
        switches: &[(f64, String)],
    ) -> Result<Self, PolicyControllerError> {
        let mut expected: Vec<String> = schema
            .policy_state_features()
            .into_iter()
            .map(|f| f.name)
            .collect();
        let goal = schema
            .goal_features(&blocks)
            .map_err(|e| PolicyControllerError::Layout(e.to_string()))?;
        expected.extend(goal.into_iter().map(|f| f.name));
        let got: Vec<String> = policy
            .input_layout()
            .groups()
            .iter()
            .map(|g| g.name.clone())
            .collect();
        if got != expected {
            return Err(PolicyControllerError::Layout(format!(
                "checkpoint has {} inputs [{}...], observation (state layout `{}`) has {} [{}...]",
                got.len(),
                got.iter().take(3).cloned().collect::<Vec<_>>().join(", "),
                schema.state_layout().name(),
                expected.len(),
                expected
                    .iter()
                    .take(3)
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        let nf = schema.n_feet();
        let mut planner = planner.into();
        for (t, g) in switches {
            planner
                .request_switch(*t, g, nf)
                .map_err(PolicyControllerError::Gait)?;
        }
        let contact_k = GoalBlock::switches_read(&blocks);
        let layout = schema.state_layout();
        let n_state = state_width(layout, schema.n_joints(), nf);
        let width = policy.input_width();
        let out = policy.output_width();
        Ok(Self {
            policy,
            planner,
            blocks,
            contact_k,
            gaits: schema.gaits().to_vec(),
            command,
            layout,
            n_state,
            sample: SampleState::zeros(schema.n_joints(), nf),
            switches: vec![Vec::new(); nf],
            obs: vec![0.0; width],
            action: vec![0.0; out],
        })
    }

    /// Changes the commanded velocity (the velocity block and the planner's) from the next
    /// tick: a DAgger episode follows its segments' commands.
    pub fn set_command(&mut self, command: [f64; 3]) {
        self.command = command;
        self.planner.set_command(command);
    }

    /// Requests a gait switch at `t` (the planner switches at its next cycle boundary).
    pub fn request_switch(&mut self, t: f64, gait: &str) -> Result<(), PolicyControllerError> {
        let nf = self.switches.len();
        self.planner
            .request_switch(t, gait, nf)
            .map_err(PolicyControllerError::Gait)
    }

    /// The observation of the last tick (for tests and debugging).
    pub fn observation(&self) -> &[f64] {
        &self.obs
    }
}

impl Controller for PolicyController {
    fn act(&mut self, state: &RobotState, command: &mut [f64]) -> Result<(), String> {
        self.planner.update(state)?;
        // At least one switch per foot: the planned contact of the state layout reads it.
        self.planner
            .switches(state, self.contact_k.max(1), &mut self.switches);
        self.sample.fill_from(state).map_err(|e| e.to_string())?;
        self.sample
            .set_planned_contact(&self.switches)
            .map_err(|e| e.to_string())?;
        write_state_features(self.layout, &self.sample, &mut self.obs[..self.n_state]);
        let (gait, phase) = self.planner.gait_phase(state.t);
        let gait_index = self
            .gaits
            .iter()
            .position(|g| g == gait)
            .ok_or_else(|| format!("policy was not trained on gait `{gait}`"))?;
        let inputs = GoalInputs {
            switches: &self.switches,
            command: self.command,
            gait_index,
            n_gaits: self.gaits.len(),
            phase,
            base_orientation: state.base_orientation(),
        };
        write_blocks(&self.blocks, &inputs, &mut self.obs, self.n_state)
            .map_err(|e| e.to_string())?;
        self.policy
            .try_act(&self.obs, &mut self.action)
            .map_err(|e| e.to_string())?;
        command.copy_from_slice(&self.action);
        Ok(())
    }
}
