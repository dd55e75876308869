//! The rapier world holding one robot on flat ground: step, state readout, state reset.

use std::sync::Arc;

use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;

use super::actuation::Actuation;
use super::contact::normal_impulse;
use super::convert::*;
use super::options::SimOptions;
use super::push::Push;
use super::state::RobotState;
use super::world::{build_world, BuiltWorld};
use super::SimError;
use crate::robot::RobotDescription;

/// A physics simulation of one robot; owns its rapier world (one per episode, not shared).
pub struct Simulator {
    desc: Arc<RobotDescription>,
    options: SimOptions,
    world: BuiltWorld,
    t: f64,
    pushes: Vec<Push>,
    /// Body index receiving each push, resolved once.
    push_bodies: Vec<usize>,
    torques: Vec<f64>,
    last_torques: Vec<f64>,
    state: RobotState,
}

impl Simulator {
    /// Builds the world for a robot at its nominal pose (`q0` of the description), at rest.
    pub fn new(desc: Arc<RobotDescription>, options: SimOptions) -> Result<Self, SimError> {
        if !(options.dt > 0.0 && options.dt <= 0.01) {
            return Err(SimError::Option {
                key: "dt",
                expected: "a step in (0, 0.01] s",
                got: options.dt.to_string(),
            });
        }
        if options.solver_iterations == 0 {
            return Err(SimError::Option {
                key: "solver_iterations",
                expected: "at least 1",
                got: "0".into(),
            });
        }
        let n_joints = desc.model.n_joints();
        if let Actuation::Pd { kp, kd } = &options.actuation {
            if kp.len() != n_joints || kd.len() != n_joints {
                return Err(SimError::Option {
                    key: "actuation.kp/kd",
                    expected: "one gain per joint",
                    got: format!(
                        "{} kp and {} kd for {} joints",
                        kp.len(),
                        kd.len(),
                        n_joints
                    ),
                });
            }
        }
        let world = build_world(&desc, &options)?;
        let floating = world.floating;
        let n_feet = world.feet.len();
        let state = RobotState::zeros(desc.model.nq(), desc.model.nv(), n_feet, floating);
        let mut sim = Self {
            options,
            world,
            t: 0.0,
            pushes: Vec::new(),
            push_bodies: Vec::new(),
            torques: vec![0.0; n_joints],
            last_torques: vec![0.0; n_joints],
            state,
            desc,
        };
        let q0 = sim.desc.nominal_q();
        let v0 = DVector::zeros(sim.desc.model.nv());
        sim.set_state(&q0, &v0)?;
        Ok(sim)
    }

    /// The robot being simulated.
    pub fn description(&self) -> &Arc<RobotDescription> {
        &self.desc
    }

    /// The settings in force.
    pub fn options(&self) -> &SimOptions {
        &self.options
    }

    /// Simulated time, seconds.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The state after the last step (or reset).
    pub fn state(&self) -> &RobotState {
        &self.state
    }

    /// Joint torques applied in the last step (after clamping), N·m.
    pub fn applied_torques(&self) -> &[f64] {
        &self.last_torques
    }

    /// Schedules pushes (times relative to the episode start); replaces earlier ones.
    pub fn set_pushes(&mut self, pushes: Vec<Push>) -> Result<(), SimError> {
        let mut bodies = Vec::with_capacity(pushes.len());
        for p in &pushes {
            let body = self
                .world
                .body_index(&p.link)
                .ok_or_else(|| SimError::UnknownLink {
                    link: p.link.clone(),
                    known: self.world.body_names.join(", "),
                })?;
            bodies.push(body);
        }
        self.pushes = pushes;
        self.push_bodies = bodies;
        Ok(())
    }

    /// Puts the robot exactly at (q, v) in the model's layout and resets time-independent
    /// solver memory; the clock keeps running.
    pub fn set_state(&mut self, q: &DVector<f64>, v: &DVector<f64>) -> Result<(), SimError> {
        let model = &self.desc.model;
        if q.len() != model.nq() || v.len() != model.nv() {
            return Err(SimError::Dimension {
                what: "state",
                expected: format!("q of {} and v of {}", model.nq(), model.nv()),
                got: format!("q of {} and v of {}", q.len(), v.len()),
            });
        }
        if !q.iter().chain(v.iter()).all(|x| x.is_finite()) {
            return Err(SimError::NonFinite("state passed to set_state"));
        }
        let w = &mut self.world;
        let nb = if w.floating { 7 } else { 0 };
        let nvb = if w.floating { 6 } else { 0 };
        if w.floating {
            let rot =
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]));
            let base = Isometry3::from_parts(Translation3::new(q[0], q[1], q[2]), rot);
            let pose = base * w.root_offset;
            w.physics.bodies[w.handles[0]].set_position(pose_to_rapier(&pose), true);
        }
        let mb = w
            .physics
            .multibody_joints
            .get_multibody_mut(w.multibody)
            .ok_or(SimError::Internal("multibody vanished"))?;
        let ndofs = mb.ndofs();
        let mut disp = vec![0.0f32; ndofs];
        for (j, &link) in w.joint_links.iter().enumerate() {
            let l = mb
                .link(link)
                .ok_or(SimError::Internal("joint link missing"))?;
            let current = l.joint().coords()[3];
            disp[l.assembly_id()] = (q[nb + j] as f32) - current;
        }
        mb.apply_displacements(&disp);
        // Velocities: rapier's free root uses the COM's linear velocity in world axes.
        {
            let mut gv = mb.generalized_velocity_mut();
            if w.floating {
                let rot = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    q[6], q[3], q[4], q[5],
                ));
                let lin_local = Vector3::new(v[0], v[1], v[2]);
                let ang_local = Vector3::new(v[3], v[4], v[5]);
                let ang_w = rot * ang_local;
                let com_w = rot * w.root_offset.translation.vector;
                let lin_com = rot * lin_local + ang_w.cross(&com_w);
                for k in 0..3 {
                    gv[k] = lin_com[k] as f32;
                    gv[3 + k] = ang_w[k] as f32;
                }
            }
            for (j, &link) in w.joint_links.iter().enumerate() {
                let id = w.joint_assembly[j];
                let _ = link;
                gv[id] = v[nvb + j] as f32;
            }
        }
        let bodies = &mut w.physics.bodies;
        mb.forward_kinematics(bodies, true);
        mb.update_rigid_bodies(bodies, true);
        // Refresh contacts for the new poses without advancing time.
        w.physics.detect_collisions(&(), &());
        self.refresh_state(false);
        Ok(())
    }

    /// Advances one physics step with the given command (torques or PD targets, per the
    /// actuation mode), holding it constant over the step.
    pub fn step(&mut self, command: &[f64]) -> Result<(), SimError> {
        let n = self.torques.len();
        if command.len() != n {
            return Err(SimError::Dimension {
                what: "command",
                expected: format!("{n} joint values"),
                got: format!("{}", command.len()),
            });
        }
        let nvb = if self.world.floating { 6 } else { 0 };
        {
            let qj = self.state.joint_positions();
            let vj = &self.state.v.as_slice()[nvb..];
            self.options.actuation.torques(
                command,
                qj,
                vj,
                &self.world.torque_limits,
                &mut self.torques,
            );
        }
        self.apply_forces();
        self.world.physics.step();
        self.t += self.options.dt;
        self.last_torques.copy_from_slice(&self.torques);
        self.refresh_state(true);
        Ok(())
    }

    fn apply_forces(&mut self) {
        let w = &mut self.world;
        for &h in &w.handles {
            let b = &mut w.physics.bodies[h];
            b.reset_forces(false);
            b.reset_torques(false);
        }
        for j in 0..self.torques.len() {
            let tau = self.torques[j];
            if tau == 0.0 {
                continue;
            }
            let child = w.joint_child[j];
            let parent = w.joint_parent[j];
            let rot = rot_from_rapier(w.physics.bodies[w.handles[child]].position().rotation);
            let axis_w = rot * w.joint_axis[j] * tau;
            let a = vec_to_rapier(&axis_w);
            w.physics.bodies[w.handles[child]].add_torque(a, true);
            w.physics.bodies[w.handles[parent]].add_torque(-a, true);
        }
        for (p, &b) in self.pushes.iter().zip(&self.push_bodies) {
            if p.active(self.t) {
                let f = vec_to_rapier(&p.force_vector());
                w.physics.bodies[w.handles[b]].add_force(f, true);
            }
        }
    }

    fn refresh_state(&mut self, after_step: bool) {
        let w = &self.world;
        let s = &mut self.state;
        s.t = self.t;
        let Some(mb) = w.physics.multibody_joints.get_multibody(w.multibody) else {
            return;
        };
        let gv = mb.generalized_velocity();
        let nb = if w.floating { 7 } else { 0 };
        let nvb = if w.floating { 6 } else { 0 };
        if w.floating {
            let pose = pose_from_rapier(w.physics.bodies[w.handles[0]].position());
            let base = pose * w.root_offset.inverse();
            let rot = base.rotation;
            let qq = rot.quaternion();
            s.q[0] = base.translation.x;
            s.q[1] = base.translation.y;
            s.q[2] = base.translation.z;
            s.q[3] = qq.i;
            s.q[4] = qq.j;
            s.q[5] = qq.k;
            s.q[6] = qq.w;
            let lin_com = Vector3::new(gv[0] as f64, gv[1] as f64, gv[2] as f64);
            let ang_w = Vector3::new(gv[3] as f64, gv[4] as f64, gv[5] as f64);
            let com_w = rot * w.root_offset.translation.vector;
            let lin_origin = lin_com - ang_w.cross(&com_w);
            let lin_local = rot.inverse() * lin_origin;
            let ang_local = rot.inverse() * ang_w;
            for k in 0..3 {
                s.v[k] = lin_local[k];
                s.v[3 + k] = ang_local[k];
            }
        }
        for (j, &link) in w.joint_links.iter().enumerate() {
            if let Some(l) = mb.link(link) {
                s.q[nb + j] = l.joint().coords()[3] as f64;
            }
            s.v[nvb + j] = gv[w.joint_assembly[j]] as f64;
        }
        let dt = self.options.dt;
        for (i, foot) in w.feet.iter().enumerate() {
            let pose = pose_from_rapier(w.physics.bodies[w.handles[foot.body]].position());
            s.foot_pos[i] = (pose * nalgebra::Point3::from(foot.offset_in_rapier_frame)).coords;
            let impulse = if after_step {
                normal_impulse(&w.physics.narrow_phase, foot.collider, w.ground)
            } else {
                0.0
            };
            s.contact_force[i] = impulse / dt;
            s.contact[i] = impulse > 0.0;
        }
    }
}
