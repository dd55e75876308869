//! The rapier backend: the robot as one rapier multibody (reduced coordinates) on a half-space.

use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3};

use super::contact::normal_impulse;
use super::convert::*;
use super::options::SimOptions;
use super::state::RobotState;
use super::world::{build_world, BuiltWorld};
use super::SimError;
use crate::robot::RobotDescription;

/// rapier world of one robot and the index maps between it and the model.
pub(crate) struct RapierBackend {
    world: BuiltWorld,
}

impl RapierBackend {
    /// Builds the world for `desc` (the caller sets the state afterwards).
    pub fn new(desc: &RobotDescription, options: &SimOptions) -> Result<Self, SimError> {
        Ok(Self {
            world: build_world(desc, options)?,
        })
    }

    /// Puts the robot exactly at (q, v) in the model's layout.
    pub fn set_state(&mut self, q: &DVector<f64>, v: &DVector<f64>) -> Result<(), SimError> {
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
            for j in 0..w.joint_links.len() {
                gv[w.joint_assembly[j]] = v[nvb + j] as f32;
            }
        }
        let bodies = &mut w.physics.bodies;
        mb.forward_kinematics(bodies, true);
        mb.update_rigid_bodies(bodies, true);
        // Refresh contacts for the new poses without advancing time.
        w.physics.detect_collisions(&(), &());
        Ok(())
    }

    /// One step with joint torques (model joint order) and forces at body centres of mass.
    pub fn step(&mut self, torques: &[f64], forces: &[(usize, Vector3<f64>)]) {
        let w = &mut self.world;
        for &h in &w.handles {
            let b = &mut w.physics.bodies[h];
            b.reset_forces(false);
            b.reset_torques(false);
        }
        for (j, &tau) in torques.iter().enumerate() {
            if tau == 0.0 {
                continue;
            }
            let child = w.joint_child[j];
            let parent = w.joint_parent[j];
            let rot = rot_from_rapier(w.physics.bodies[w.handles[child]].position().rotation);
            let axis_w = rot * w.joint_axis[j] * tau;
            let a = vec_to_rapier(&axis_w);
            // Equal and opposite link torques, never motors: the logged torque is what acted.
            w.physics.bodies[w.handles[child]].add_torque(a, true);
            w.physics.bodies[w.handles[parent]].add_torque(-a, true);
        }
        for (body, f) in forces {
            w.physics.bodies[w.handles[*body]].add_force(vec_to_rapier(f), true);
        }
        w.physics.step();
    }

    /// Writes q, v, feet and contacts into `s`; contact impulses only count `after_step`.
    pub fn read_state(&self, s: &mut RobotState, dt: f64, after_step: bool) {
        let w = &self.world;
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
