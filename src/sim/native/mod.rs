//! The project's own rigid-body physics, MuJoCo's step in generalised coordinates: one
//! kinematics pass shared by the bias forces (RNEA) and the mass matrix (CRBA), one
//! factorisation of M per step reused for the free velocity and the contact operator, a
//! contact-space solve with Coulomb friction, semi-implicit Euler on the configuration manifold.
//!
//! Everything is f64 in the model's own layout, so the state needs no conversion and the
//! dynamics are the ones checked against Pinocchio (`crate::robot`).

mod constraint_solver;
mod ground_contact;
mod mass_factor;
mod momentum;

use std::sync::Arc;

use nalgebra::{DVector, Vector3};

use self::constraint_solver::{ConstraintSolver, Softness};
use self::ground_contact::{GroundPoint, GroundShape};
use self::mass_factor::MassFactor;
use self::momentum::Momentum;
use super::options::SimOptions;
use super::state::RobotState;
use super::SimError;
use crate::robot::{
    crba_at_current_kinematics, forward_kinematics, forward_kinematics_velocity, integrate_into,
    nonlinear_effects_at_current_kinematics, normalize_configuration, BaseKind, CollisionGeometry,
    FrameId, RobotData, RobotDescription, RobotModel,
};

/// Points closer to the ground than this enter the solve (speculatively while apart): at 1 kHz
/// it covers approach speeds up to 10 m/s.
const CONTACT_MARGIN: f64 = 0.01;
/// Joint stops enter the solve this close to their limit, radians.
const LIMIT_MARGIN: f64 = 0.05;
/// Contact points the row buffers are sized for up front (eight: four feet and a few link
/// corners); more only grow the buffers once, to their high-water mark.
const EXPECTED_CONTACT_POINTS: usize = 8;
/// Penetration (metres, or radians at a stop) left alone so resting contacts do not jitter.
const ALLOWED_PENETRATION: f64 = 2e-4;
/// Largest push-out velocity of a penetrating row, m/s (or rad/s).
const MAX_CORRECTIVE_VELOCITY: f64 = 10.0;

/// A foot: its frame and the sphere whose contact it reports.
struct FootSite {
    frame: FrameId,
    shape: usize,
}

/// A joint stop that can enter the solve.
struct JointStop {
    v_index: usize,
    q_index: usize,
    lower: f64,
    upper: f64,
    /// Warm starts of the lower and upper stop.
    warm: [f64; 2],
    /// The solver row of each side in the current step, if that side is near enough to have one.
    row: [Option<usize>; 2],
}

/// The native backend's world: the model, its workspace and the solver buffers.
pub(crate) struct NativeBackend {
    model: Arc<RobotModel>,
    data: RobotData,
    dt: f64,
    friction: f64,
    softness: Softness,
    ground: bool,
    q: DVector<f64>,
    v: DVector<f64>,
    q_next: DVector<f64>,
    v_dt: DVector<f64>,
    force: Vec<f64>,
    v_free: Vec<f64>,
    factor: MassFactor,
    solver: ConstraintSolver,
    shapes: Vec<GroundShape>,
    /// First warm-start slot of each shape.
    slot_base: Vec<usize>,
    /// Impulses of every point slot in the last step (normal, tangent, tangent).
    warm: Vec<[f64; 3]>,
    /// Sum of normal impulses per shape in the last step.
    shape_impulse: Vec<f64>,
    points: Vec<GroundPoint>,
    /// Velocity coordinates that move each body: its own and every ancestor's.
    chain_dofs: Vec<Vec<usize>>,
    /// Velocity index of each joint (model joint order).
    joint_v: Vec<usize>,
    stops: Vec<JointStop>,
    feet: Vec<FootSite>,
    /// The body of the floating base (its velocity coordinates are 0..6), `None` when fixed.
    floating_root: Option<usize>,
}

impl NativeBackend {
    /// Builds the backend for `desc` (the caller sets the state afterwards).
    pub fn new(desc: &RobotDescription, options: &SimOptions) -> Result<Self, SimError> {
        if options.self_collision {
            return Err(SimError::Option {
                key: "self_collision",
                expected: "false with the native backend (it has ground contact only)",
                got: "true".into(),
            });
        }
        let model = if options.gravity == <[f64; 3]>::from(desc.model.gravity()) {
            desc.model.clone()
        } else {
            let mut m = (*desc.model).clone();
            m.gravity = options.gravity.into();
            Arc::new(m)
        };
        let links = model.links();
        let nv = model.nv();
        let mut shapes = Vec::new();
        for (b, link) in links.iter().enumerate() {
            for c in &link.collisions {
                shapes.push(GroundShape {
                    body: b,
                    pose: c.pose,
                    geometry: c.geometry,
                });
            }
        }
        let mut slot_base = Vec::with_capacity(shapes.len());
        let mut slots = 0;
        for s in &shapes {
            slot_base.push(slots);
            slots += s.max_points();
        }
        let base_dofs = match model.base_kind() {
            BaseKind::Floating => 6,
            BaseKind::Fixed => 0,
        };
        let mut chain_dofs = Vec::with_capacity(links.len());
        for b in 0..links.len() {
            let mut dofs = Vec::new();
            let mut body = Some(b);
            while let Some(i) = body {
                match &links[i].joint {
                    Some(j) => dofs.push(j.v_index),
                    None => dofs.extend(0..base_dofs),
                }
                body = links[i].parent;
            }
            dofs.sort_unstable();
            chain_dofs.push(dofs);
        }
        // Each dof's parent in the tree: the base's dofs form a chain, a joint's parent is the
        // nearest dof above it on its body's chain (dofs are numbered parents first).
        let mut dof_parent: Vec<Option<usize>> = (0..nv).map(|i| i.checked_sub(1)).collect();
        for (link, dofs) in links.iter().zip(&chain_dofs) {
            if let Some(j) = &link.joint {
                let at = dofs.partition_point(|&d| d < j.v_index);
                dof_parent[j.v_index] = at.checked_sub(1).map(|p| dofs[p]);
            }
        }
        let mut joint_v = vec![0; model.n_joints()];
        let mut stops = Vec::new();
        for link in links {
            if let Some(j) = &link.joint {
                joint_v[j.index] = j.v_index;
                if options.joint_limits && j.limits.lower < j.limits.upper {
                    stops.push(JointStop {
                        v_index: j.v_index,
                        q_index: j.q_index,
                        lower: j.limits.lower,
                        upper: j.limits.upper,
                        warm: [0.0; 2],
                        row: [None; 2],
                    });
                }
            }
        }
        let mut feet = Vec::with_capacity(desc.feet.len());
        for (name, &frame) in desc.feet.iter().zip(&desc.foot_frames) {
            let f = model.frame(frame);
            let at = f.placement.translation.vector;
            let shape = shapes
                .iter()
                .enumerate()
                .filter(|(_, s)| {
                    s.body == f.body && matches!(s.geometry, CollisionGeometry::Sphere { .. })
                })
                .min_by(|(_, a), (_, b)| {
                    let da = (a.pose.translation.vector - at).norm();
                    let db = (b.pose.translation.vector - at).norm();
                    da.total_cmp(&db)
                })
                .map(|(i, _)| i)
                .ok_or_else(|| SimError::Build(format!("foot `{name}` has no sphere collider")))?;
            feet.push(FootSite { frame, shape });
        }
        let max_rows = 3 * EXPECTED_CONTACT_POINTS + 2 * stops.len();
        let floating_root = match model.base_kind() {
            BaseKind::Floating => links.iter().position(|l| l.parent.is_none()),
            BaseKind::Fixed => None,
        };
        Ok(Self {
            data: model.new_data(),
            dt: options.dt,
            friction: options.friction.unwrap_or(desc.friction),
            softness: Softness::new(
                options.contact_frequency,
                options.contact_damping_ratio,
                options.dt,
            ),
            ground: options.ground,
            q: model.neutral(),
            v: DVector::zeros(nv),
            q_next: model.neutral(),
            v_dt: DVector::zeros(nv),
            force: vec![0.0; nv],
            v_free: vec![0.0; nv],
            factor: MassFactor::new(&dof_parent),
            solver: ConstraintSolver::new(nv, max_rows),
            warm: vec![[0.0; 3]; slots],
            shape_impulse: vec![0.0; shapes.len()],
            points: Vec::with_capacity(slots),
            slot_base,
            shapes,
            chain_dofs,
            joint_v,
            stops,
            feet,
            floating_root,
            model,
        })
    }

    /// Puts the robot exactly at (q, v) and forgets the solver's warm starts.
    pub fn set_state(&mut self, q: &DVector<f64>, v: &DVector<f64>) {
        self.q.copy_from(q);
        normalize_configuration(&self.model, &mut self.q);
        self.v.copy_from(v);
        forward_kinematics(&self.model, &mut self.data, &self.q);
        self.warm.iter_mut().for_each(|w| *w = [0.0; 3]);
        self.stops.iter_mut().for_each(|s| s.warm = [0.0; 2]);
        self.shape_impulse.iter_mut().for_each(|i| *i = 0.0);
    }

    /// One step with joint torques (model joint order) and forces at body centres of mass.
    pub fn step(
        &mut self,
        torques: &[f64],
        forces: &[(usize, Vector3<f64>)],
    ) -> Result<(), SimError> {
        let model = &*self.model;
        let dt = self.dt;
        // Positions are current from the last step (or set_state): one FK serves everything.
        let h = nonlinear_effects_at_current_kinematics(model, &mut self.data, &self.v);
        for (f, h) in self.force.iter_mut().zip(h.iter()) {
            *f = -h;
        }
        crba_at_current_kinematics(model, &mut self.data);
        for (&vi, &tau) in self.joint_v.iter().zip(torques) {
            self.force[vi] += tau;
        }
        for (body, f) in forces {
            let pose = self.data.body_pose[*body];
            let c = pose * nalgebra::Point3::from(model.links()[*body].com);
            let moment = c.coords.cross(f);
            for &k in &self.chain_dofs[*body] {
                let s = &self.data.motion[k];
                self.force[k] += s[0] * moment.x + s[1] * moment.y + s[2] * moment.z;
                self.force[k] += s[3] * f.x + s[4] * f.y + s[5] * f.z;
            }
        }
        if !self.factor.factor(&self.data.mass_matrix) {
            return Err(SimError::NonFinite(
                "mass matrix (not positive definite: the state has diverged)",
            ));
        }
        let mut acc = std::mem::take(&mut self.force);
        self.factor.solve_in_place(&mut acc);
        for ((vf, v), a) in self.v_free.iter_mut().zip(self.v.iter()).zip(&acc) {
            *vf = v + dt * a;
        }
        self.force = acc;

        self.build_rows();
        self.solver.solve(&self.factor, &self.v_free, self.softness);
        self.read_impulses();
        self.solver.apply(&mut self.v_free);
        // The body velocities of the data are still those of (q, v) before the step (the bias
        // forces' velocity pass), so the momentum the step should end with costs no kinematics.
        let target = match self.floating_root {
            Some(_) if self.ground_free() => {
                let before = Momentum::of(&self.model, &self.data);
                let gravity = self.model.gravity();
                Some(before.after(&self.model, &self.data, gravity, forces, dt))
            }
            _ => None,
        };
        self.v.as_mut_slice().copy_from_slice(&self.v_free);
        if !self.v.iter().all(|x| x.is_finite()) {
            return Err(SimError::NonFinite("velocity after the step"));
        }
        self.v_dt.copy_from(&self.v);
        self.v_dt *= dt;
        integrate_into(&self.model, &self.q, &self.v_dt, &mut self.q_next);
        std::mem::swap(&mut self.q, &mut self.q_next);
        match (target, self.floating_root) {
            (Some((linear, angular)), Some(root)) => {
                forward_kinematics_velocity(&self.model, &mut self.data, &self.q, &self.v);
                let now = Momentum::of(&self.model, &self.data);
                let base = self.data.body_placement(root);
                if let Some(d) = now.base_correction(&base, linear, angular) {
                    for (v, d) in self.v.iter_mut().zip(d) {
                        *v += d;
                    }
                }
            }
            _ => forward_kinematics(&self.model, &mut self.data, &self.q),
        }
        Ok(())
    }

    /// Contact rows for every point near the ground, then joint-stop rows.
    fn build_rows(&mut self) {
        self.solver.clear();
        self.points.clear();
        if self.ground {
            for (i, s) in self.shapes.iter().enumerate() {
                let pose = self.data.body_pose[s.body];
                s.points_near_ground(i, &pose, CONTACT_MARGIN, &mut self.points);
            }
        }
        let dt = self.dt;
        for p in &self.points {
            let (bias, soft) = row_bias(p.gap, dt, self.softness);
            let warm = self.warm[self.slot_base[p.shape] + p.slot];
            let r = self.solver.add_contact(self.friction, bias, soft, warm);
            let body = self.shapes[p.shape].body;
            for (k, dir) in [Vector3::z(), Vector3::x(), Vector3::y()]
                .iter()
                .enumerate()
            {
                let row = self.solver.row_mut(r + k);
                // d·(v_lin + ω × p) = d·v_lin + ω·(p × d) for every dof moving the body.
                let pxd = p.point.cross(dir);
                for &c in &self.chain_dofs[body] {
                    let s = &self.data.motion[c];
                    row[c] = s[0] * pxd.x
                        + s[1] * pxd.y
                        + s[2] * pxd.z
                        + s[3] * dir.x
                        + s[4] * dir.y
                        + s[5] * dir.z;
                }
            }
        }
        for s in &mut self.stops {
            let q = self.q[s.q_index];
            for (side, gap, sign) in [(0, q - s.lower, 1.0), (1, s.upper - q, -1.0)] {
                s.row[side] = if gap < LIMIT_MARGIN {
                    let (bias, soft) = row_bias(gap, dt, self.softness);
                    let r = self.solver.add_unilateral(bias, soft, s.warm[side]);
                    self.solver.row_mut(r)[s.v_index] = sign;
                    Some(r)
                } else {
                    None
                };
            }
        }
    }

    /// Whether no ground contact row of this step carries an impulse (joint stops may: they
    /// are internal to the robot).
    fn ground_free(&self) -> bool {
        (0..3 * self.points.len()).all(|r| self.solver.impulse(r) == 0.0)
    }

    /// Keeps this step's impulses as next step's warm start and the per-shape normal sums.
    fn read_impulses(&mut self) {
        self.warm.iter_mut().for_each(|w| *w = [0.0; 3]);
        self.shape_impulse.iter_mut().for_each(|i| *i = 0.0);
        for (k, p) in self.points.iter().enumerate() {
            let r = 3 * k;
            let l = [
                self.solver.impulse(r),
                self.solver.impulse(r + 1),
                self.solver.impulse(r + 2),
            ];
            self.warm[self.slot_base[p.shape] + p.slot] = l;
            self.shape_impulse[p.shape] += l[0];
        }
        for s in &mut self.stops {
            for side in 0..2 {
                s.warm[side] = s.row[side].map_or(0.0, |r| self.solver.impulse(r));
            }
        }
    }

    /// Gauss–Seidel sweeps of the last contact solve.
    pub fn solver_sweeps(&self) -> usize {
        self.solver.sweeps()
    }

    /// Writes q, v, feet and contacts into `s`; contact impulses only count `after_step`.
    pub fn read_state(&self, s: &mut RobotState, after_step: bool) {
        s.q.copy_from(&self.q);
        s.v.copy_from(&self.v);
        for (i, foot) in self.feet.iter().enumerate() {
            s.foot_pos[i] = self.data.frame_position(foot.frame);
            let impulse = if after_step {
                self.shape_impulse[foot.shape]
            } else {
                0.0
            };
            s.contact_force[i] = impulse / self.dt;
            s.contact[i] = impulse > 0.0;
        }
    }
}

/// Velocity offset of a unilateral row with signed gap `gap` and whether it is soft: apart, it
/// may close the gap within the step (hard); penetrating beyond the allowance, it pushes out
/// at the spring's rate (soft).
fn row_bias(gap: f64, dt: f64, softness: Softness) -> (f64, bool) {
    if gap >= 0.0 {
        (gap / dt, false)
    } else {
        let violation = (gap + ALLOWED_PENETRATION).min(0.0);
        (
            (softness.bias_rate * violation).max(-MAX_CORRECTIVE_VELOCITY),
            true,
        )
    }
}
