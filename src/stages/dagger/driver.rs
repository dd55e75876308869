//! The controller of a DAgger round episode: the policy acts, the expert runs alongside on the
//! same visited states and its action is recorded as the label; the applied torque mixes the
//! two as `β τ_expert + (1 − β) τ_policy`.

use crate::eval::PolicyController;
use crate::policy::ActionKind;
use crate::sim::{Actuation, Controller, RobotState};

use crate::stages::collect::recorder::Recorder;
use crate::stages::collect::segments::{segment_at, Segment};

/// Policy in closed loop, expert recording beside it.
pub struct DaggerDriver<'a> {
    /// Runs the expert on every tick's state and writes (state, expert action, goals) rows.
    pub recorder: Recorder<'a>,
    policy: PolicyController,
    segments: &'a [Segment],
    segment: Option<usize>,
    beta: f64,
    /// The policy's action as the simulator would turn it into torques.
    policy_actuation: Actuation,
    torque_limits: Vec<f64>,
    expert_tau: Vec<f64>,
    policy_out: Vec<f64>,
    policy_tau: Vec<f64>,
}

impl<'a> DaggerDriver<'a> {
    /// `recorder` wraps the expert steered through `segments`; `policy` starts on the first
    /// segment's command and gait. `kp`/`kd` are the PD gains a `"pd"` policy's targets use.
    pub fn new(
        recorder: Recorder<'a>,
        policy: PolicyController,
        segments: &'a [Segment],
        beta: f64,
        action: ActionKind,
        gains: (&[f64], &[f64]),
        torque_limits: Vec<f64>,
    ) -> Self {
        let n = torque_limits.len();
        let policy_actuation = match action {
            ActionKind::Torque => Actuation::Torque,
            ActionKind::Pd => Actuation::Pd {
                kp: gains.0.to_vec(),
                kd: gains.1.to_vec(),
            },
        };
        Self {
            recorder,
            policy,
            segments,
            segment: None,
            beta,
            policy_actuation,
            torque_limits,
            expert_tau: vec![0.0; n],
            policy_out: vec![0.0; n],
            policy_tau: vec![0.0; n],
        }
    }

    /// The recorded rows.
    pub fn into_rows(self) -> crate::dataset::DatasetWriter {
        self.recorder.writer
    }

    /// Points the policy at the segment active at `t`, as the recorder does for the expert.
    fn steer_policy(&mut self, t: f64) -> Result<(), String> {
        let i = segment_at(self.segments, t);
        if self.segment != Some(i) {
            let s = &self.segments[i];
            self.policy.set_command([s.vx, s.vy, 0.0]);
            if self.segment.is_some() {
                self.policy
                    .request_switch(t, &s.gait)
                    .map_err(|e| e.to_string())?;
            }
            self.segment = Some(i);
        }
        Ok(())
    }
}

impl Controller for DaggerDriver<'_> {
    fn reset(&mut self, state: &RobotState) {
        self.recorder.reset(state);
        self.policy.reset(state);
    }

    fn act(&mut self, state: &RobotState, command: &mut [f64]) -> Result<(), String> {
        self.steer_policy(state.t)?;
        // The label: the expert on the state the mixed controller reached.
        self.recorder.act(state, &mut self.expert_tau)?;
        if self.beta >= 1.0 {
            command.copy_from_slice(&self.expert_tau);
            return Ok(());
        }
        self.policy.act(state, &mut self.policy_out)?;
        // The simulator steps once per control tick (checked by the stage), so the torque a
        // PD target produces now is the torque the physics would apply for it.
        self.policy_actuation.torques(
            &self.policy_out,
            state.joint_positions(),
            state.joint_velocities(),
            &self.torque_limits,
            &mut self.policy_tau,
        );
        if self.beta <= 0.0 {
            command.copy_from_slice(&self.policy_tau);
            return Ok(());
        }
        for (i, c) in command.iter_mut().enumerate() {
            let expert = self.expert_tau[i].clamp(-self.torque_limits[i], self.torque_limits[i]);
            *c = self.beta * expert + (1.0 - self.beta) * self.policy_tau[i];
        }
        Ok(())
    }
}
