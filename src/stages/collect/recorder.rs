//! The controller collection runs: the expert, steered through the rollout's segments, with
//! every control tick's (state, action, goals) written into a dataset buffer.

use std::sync::Arc;

use crate::dataset::{DatasetSchema, DatasetWriter, RowValues, SampleState};
use crate::expert::{Expert, ExpertSnapshot};
use crate::goal::{FootSwitch, GoalInputs};
use crate::sim::{Controller, RobotState};

use super::action_noise::TorqueNoise;
use super::segments::{segment_at, Segment};

/// A state worth restarting from on the nominal rollout: any tick for an expert that hands its
/// internal state over, a gait-cycle start for one that is rebuilt fresh.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Time, s.
    pub t: f64,
    /// Configuration.
    pub q: nalgebra::DVector<f64>,
    /// Velocity.
    pub v: nalgebra::DVector<f64>,
    /// Feet a perturbation keeps fixed (the expert's active contacts).
    pub contact: Vec<bool>,
    /// The expert's internal state there.
    pub expert: ExpertSnapshot,
    /// The command the expert was following (mid-ramp or settled), if it ramps.
    pub followed: Option<[f64; 3]>,
}

/// Wraps an expert: applies segment commands and gait switches, records rows.
pub struct Recorder<'a> {
    expert: Box<dyn Expert>,
    segments: &'a [Segment],
    schema: Arc<DatasetSchema>,
    torque_limits: Vec<f64>,
    /// Rows of this rollout.
    pub writer: DatasetWriter,
    rollout: u32,
    perturbed: bool,
    sample_every: usize,
    tick: usize,
    segment: Option<usize>,
    sample: SampleState,
    switches: Vec<Vec<FootSwitch>>,
    goals: Vec<f64>,
    tau: Vec<f64>,
    contact_horizon: usize,
    last_phase: f64,
    snapshot_every: Option<f64>,
    last_snapshot: f64,
    /// Restart points found on the way (only when `snapshot_every` is set).
    pub snapshots: Vec<Snapshot>,
    /// Error raised inside `act` (ends the episode as a controller failure).
    pub error: Option<String>,
    /// Noise on the applied (not the recorded) torques.
    noise: Option<TorqueNoise>,
    /// A restart's followed command: the expert resumes it instead of ramping from rest.
    resume: Option<[f64; 3]>,
}

impl<'a> Recorder<'a> {
    /// A recorder for one rollout.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        expert: Box<dyn Expert>,
        segments: &'a [Segment],
        schema: Arc<DatasetSchema>,
        torque_limits: Vec<f64>,
        rollout: u32,
        perturbed: bool,
        sample_every: usize,
        contact_horizon: usize,
        snapshot_every: Option<f64>,
    ) -> Self {
        let nj = schema.n_joints();
        let nf = schema.n_feet();
        let goal_width = schema.goal_width();
        Self {
            expert,
            segments,
            writer: DatasetWriter::new(schema.clone()),
            schema,
            torque_limits,
            rollout,
            perturbed,
            sample_every: sample_every.max(1),
            tick: 0,
            segment: None,
            sample: SampleState::zeros(nj, nf),
            switches: vec![Vec::new(); nf],
            goals: vec![0.0; goal_width],
            tau: vec![0.0; nj],
            contact_horizon,
            last_phase: 0.0,
            snapshot_every,
            last_snapshot: 0.0,
            snapshots: Vec::new(),
            error: None,
            noise: None,
            resume: None,
        }
    }

    /// Restarts the expert's command ramp at `followed` (a snapshot's) rather than at rest, so
    /// that a restarted expert tracks what the recorded velocity goal says it tracks.
    pub fn resuming(mut self, followed: Option<[f64; 3]>) -> Self {
        self.resume = followed;
        self
    }

    /// Adds `noise` to every applied torque; the recorded action stays the expert's.
    pub fn with_noise(mut self, noise: Option<TorqueNoise>) -> Self {
        self.noise = noise;
        self
    }

    /// Points the expert at the segment active at `t` (command and gait), once per segment.
    fn steer(&mut self, t: f64) -> Result<(), String> {
        let i = segment_at(self.segments, t);
        if self.segment != Some(i) {
            let s = &self.segments[i];
            self.expert.set_command([s.vx, s.vy, 0.0]);
            if self.segment.is_some() {
                self.expert.request_gait(t, &s.gait)?;
            }
            self.segment = Some(i);
        }
        Ok(())
    }

    fn record(&mut self, state: &RobotState, command: &[f64]) -> Result<(), String> {
        let (gait, phase) = self.expert.gait_phase(state.t);
        let gait_index = self
            .schema
            .gait_index(gait)
            .ok_or_else(|| format!("expert runs gait `{gait}`, which the dataset does not list"))?;
        self.expert
            .goal_switches(state, self.contact_horizon, &mut self.switches);
        let seg = &self.segments[self.segment.unwrap_or(0)];
        let inputs = GoalInputs {
            switches: &self.switches,
            command: [seg.vx, seg.vy, 0.0],
            gait_index,
            n_gaits: self.schema.gaits().len(),
            phase,
            base_orientation: state.base_orientation(),
        };
        crate::goal::write_blocks(&self.schema.spec().goal_blocks, &inputs, &mut self.goals, 0)
            .map_err(|e| e.to_string())?;
        self.sample.fill_from(state).map_err(|e| e.to_string())?;
        self.sample
            .set_planned_contact(&self.switches)
            .map_err(|e| e.to_string())?;
        for (i, t) in self.tau.iter_mut().enumerate() {
            // The torque the physics will apply: the simulator clamps the same way.
            *t = command[i].clamp(-self.torque_limits[i], self.torque_limits[i]);
        }
        let row = RowValues {
            rollout: self.rollout,
            segment: self.segment.unwrap_or(0) as u32,
            t: state.t,
            gait: gait_index,
            perturbed: self.perturbed,
            state: &self.sample,
            tau: &self.tau,
            goals: &self.goals,
        };
        self.writer.push_row(&row).map_err(|e| e.to_string())
    }

    fn maybe_snapshot(&mut self, state: &RobotState) {
        let Some(every) = self.snapshot_every else {
            return;
        };
        let (_, phase) = self.expert.gait_phase(state.t);
        // A gait cycle starts where the phase wraps; a fresh expert started there at phase 0
        // plans the same contact sequence as the nominal one. An expert that hands its state
        // over restarts anywhere.
        let wrapped = phase + 1e-9 < self.last_phase;
        self.last_phase = phase;
        if state.t - self.last_snapshot < every - 1e-9 {
            return;
        }
        let expert = self.expert.snapshot();
        if wrapped || expert.restarts_anywhere() {
            self.last_snapshot = state.t;
            self.snapshots.push(Snapshot {
                t: state.t,
                q: state.q.clone(),
                v: state.v.clone(),
                contact: self.expert.restart_contacts(state),
                expert,
                followed: self.expert.followed_command(),
            });
        }
    }
}

impl Controller for Recorder<'_> {
    fn reset(&mut self, state: &RobotState) {
        if let Err(e) = self.steer(state.t) {
            self.error = Some(e);
        }
        self.expert.reset(state);
        if let Some(c) = self.resume {
            self.expert.resume_followed_command(c);
        }
        self.last_snapshot = state.t;
        self.last_phase = self.expert.gait_phase(state.t).1;
    }

    fn act(&mut self, state: &RobotState, command: &mut [f64]) -> Result<(), String> {
        if let Some(e) = &self.error {
            return Err(e.clone());
        }
        self.steer(state.t)?;
        self.maybe_snapshot(state);
        self.expert.act(state, command)?;
        if self.tick.is_multiple_of(self.sample_every) {
            self.record(state, command)?;
        }
        if let Some(n) = self.noise.as_mut() {
            n.apply(command);
        }
        self.tick += 1;
        Ok(())
    }
}
