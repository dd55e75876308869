//! One sample's values in the dataset's layout, filled from a simulator state without allocating.

use super::{DatasetError, DatasetSchema};
use crate::goal::{planned_contact, tilt_quaternion, to_heading, FootSwitch};
use crate::sim::RobotState;

/// The state part of a row, in the schema's units and frames.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleState {
    /// Base frame origin height in world, m.
    pub base_z: f64,
    /// Base orientation (base to world), `[x, y, z, w]`.
    pub base_quat: [f64; 4],
    /// Base orientation relative to its heading frame (roll and pitch only), `[x, y, z, w]`.
    pub base_tilt: [f64; 4],
    /// Unit gravity direction in the base frame.
    pub gravity_b: [f64; 3],
    /// Base linear velocity in the base frame, m/s.
    pub base_lin_vel_b: [f64; 3],
    /// Base angular velocity in the base frame, rad/s.
    pub base_ang_vel_b: [f64; 3],
    /// Joint angles, rad.
    pub q: Vec<f64>,
    /// Joint rates, rad/s.
    pub dq: Vec<f64>,
    /// Foot positions relative to the base origin, in the base frame, m.
    pub feet_b: Vec<[f64; 3]>,
    /// Foot positions relative to the base origin, in world axes, m.
    pub feet_w: Vec<[f64; 3]>,
    /// Foot positions relative to the base origin, in the base's heading frame, m.
    pub feet_h: Vec<[f64; 3]>,
    /// Contact flags per foot.
    pub contact: Vec<bool>,
    /// Planned contact per foot (the plan's, not the sensor's; see
    /// [`SampleState::set_planned_contact`]).
    pub plan_contact: Vec<bool>,
}

impl SampleState {
    /// A zero state (identity orientation) for `n_joints` joints and `n_feet` feet.
    pub fn zeros(n_joints: usize, n_feet: usize) -> Self {
        Self {
            base_z: 0.0,
            base_quat: [0.0, 0.0, 0.0, 1.0],
            base_tilt: [0.0, 0.0, 0.0, 1.0],
            gravity_b: [0.0, 0.0, -1.0],
            base_lin_vel_b: [0.0; 3],
            base_ang_vel_b: [0.0; 3],
            q: vec![0.0; n_joints],
            dq: vec![0.0; n_joints],
            feet_b: vec![[0.0; 3]; n_feet],
            feet_w: vec![[0.0; 3]; n_feet],
            feet_h: vec![[0.0; 3]; n_feet],
            contact: vec![false; n_feet],
            plan_contact: vec![false; n_feet],
        }
    }

    /// Overwrites `self` from a simulator state; the joint and foot counts must match.
    pub fn fill_from(&mut self, state: &RobotState) -> Result<(), DatasetError> {
        let qj = state.joint_positions();
        let vj = state.joint_velocities();
        check("q", self.q.len(), qj.len())?;
        check("dq", self.dq.len(), vj.len())?;
        check("feet_b", self.feet_b.len(), state.foot_pos.len())?;
        check("contact", self.contact.len(), state.contact.len())?;
        let p = state.base_position();
        let r = state.base_orientation();
        let qv = r.quaternion().coords; // nalgebra stores [i, j, k, w]
        self.base_z = p.z;
        self.base_quat = [qv.x, qv.y, qv.z, qv.w];
        self.base_tilt = tilt_quaternion(&r);
        let g = state.gravity_in_base();
        self.gravity_b = [g.x, g.y, g.z];
        let v = state.base_linear_velocity_local();
        self.base_lin_vel_b = [v.x, v.y, v.z];
        let w = state.base_angular_velocity_local();
        self.base_ang_vel_b = [w.x, w.y, w.z];
        self.q.copy_from_slice(qj);
        self.dq.copy_from_slice(vj);
        check("feet_w", self.feet_w.len(), state.foot_pos.len())?;
        check("feet_h", self.feet_h.len(), state.foot_pos.len())?;
        let rinv = r.inverse();
        for (((dst, dst_w), dst_h), pf) in self
            .feet_b
            .iter_mut()
            .zip(self.feet_w.iter_mut())
            .zip(self.feet_h.iter_mut())
            .zip(&state.foot_pos)
        {
            let fw = pf - p;
            *dst_w = [fw.x, fw.y, fw.z];
            *dst_h = to_heading(&r, &fw);
            let fb = rinv * fw;
            *dst = [fb.x, fb.y, fb.z];
        }
        self.contact.copy_from_slice(&state.contact);
        Ok(())
    }

    /// Sets the planned contact of every foot from the published plan (`switches[foot]`): on
    /// the ground while its next switch is a lift-off (reactive_planners' `contact_phase`).
    /// A foot the plan says nothing about keeps its measured flag. Call after
    /// [`SampleState::fill_from`].
    pub fn set_planned_contact(
        &mut self,
        switches: &[Vec<FootSwitch>],
    ) -> Result<(), DatasetError> {
        check("plan_contact", self.plan_contact.len(), switches.len())?;
        for ((dst, plan), &measured) in self
            .plan_contact
            .iter_mut()
            .zip(switches)
            .zip(&self.contact)
        {
            *dst = planned_contact(plan).unwrap_or(measured);
        }
        Ok(())
    }

    /// A new sample state from a simulator state.
    pub fn from_state(state: &RobotState) -> Self {
        let mut s = Self::zeros(state.joint_positions().len(), state.foot_pos.len());
        // Dimensions come from `state` itself, so the fill cannot fail.
        let _ = s.fill_from(state);
        s
    }
}

fn check(field: &'static str, expected: usize, got: usize) -> Result<(), DatasetError> {
    if expected == got {
        Ok(())
    } else {
        Err(DatasetError::RowWidth {
            field,
            expected,
            got,
        })
    }
}

/// Everything one row holds; `qpd_*` is derived from `tau` and the schema's gains by the writer.
#[derive(Debug, Clone, Copy)]
pub struct RowValues<'a> {
    /// Rollout id (unique per rollout, nominal or perturbed).
    pub rollout: u32,
    /// Index of the (vx, vy, T, gait) segment within the rollout.
    pub segment: u32,
    /// Time since the rollout start, s.
    pub t: f64,
    /// Index of the active gait in the schema's gait names.
    pub gait: usize,
    /// Whether the rollout restarted from a perturbed state.
    pub perturbed: bool,
    /// Measured state.
    pub state: &'a SampleState,
    /// Expert joint torques, N·m, joint order.
    pub tau: &'a [f64],
    /// Goal features of every stored block, concatenated in schema order
    /// (as [`crate::goal::write_blocks`] writes them).
    pub goals: &'a [f64],
}

impl RowValues<'_> {
    /// Checks every length against the schema's joint, foot, gait and goal counts.
    pub(crate) fn check(&self, schema: &DatasetSchema) -> Result<(), DatasetError> {
        let (n_joints, n_feet) = (schema.n_joints(), schema.n_feet());
        check("state.q", n_joints, self.state.q.len())?;
        check("state.dq", n_joints, self.state.dq.len())?;
        check("state.feet_b", n_feet, self.state.feet_b.len())?;
        check("state.contact", n_feet, self.state.contact.len())?;
        check("state.feet_w", n_feet, self.state.feet_w.len())?;
        check("state.feet_h", n_feet, self.state.feet_h.len())?;
        check("state.plan_contact", n_feet, self.state.plan_contact.len())?;
        check("tau", n_joints, self.tau.len())?;
        check("goals", schema.goal_width(), self.goals.len())?;
        if self.gait >= schema.gaits().len() {
            return Err(DatasetError::UnknownGait {
                gait: format!("index {}", self.gait),
                known: schema.gaits().to_vec(),
            });
        }
        Ok(())
    }
}
