//! 1 kHz whole-body layer: ground forces and swing-foot targets to joint torques.
//!
//! Per leg (the joints on the path from the base to the foot frame):
//! - stance: `τ = h_leg − J_legᵀ f`, with `f` the MPC's ground reaction force on the foot in
//!   world axes. The frame Jacobians are LOCAL_WORLD_ALIGNED, so their linear rows already map
//!   joint rates to world-axis foot velocity and world forces need no rotation. `h_leg` (the
//!   leg rows of `C v + g`) holds the leg's own weight and velocity terms: in static stance the
//!   joint rows of the dynamics read exactly `τ = g_leg − J_legᵀ f`.
//! - swing: `τ = J_legᵀ (K_p (p* − p) + K_d (v* − v)) + M_leg J_leg⁻¹ (a* − J̇v) + h_leg`,
//!   a Cartesian PD around the spline plus its acceleration feed-forward through the leg's
//!   mass matrix block (damped inverse near singular legs).
//! - everywhere: joint damping `−d q̇` (its own gain for stance legs), then clamping to the
//!   torque limits.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::robot::{
    crba, forward_kinematics_velocity, frame_jacobian_into, frame_jdot_v, nonlinear_effects,
    FrameId, RobotData, RobotModel,
};

use super::swing::SwingSample;

/// Gains of the whole-body layer.
#[derive(Debug, Clone, PartialEq)]
pub struct WholeBodyGains {
    /// Cartesian swing stiffness (N/m), world axes.
    pub swing_kp: Vector3<f64>,
    /// Cartesian swing damping (N s/m), world axes.
    pub swing_kd: Vector3<f64>,
    /// Cartesian stiffness for swings in a flight phase (N/m): stiffer, since the legs then
    /// hold their pose relative to the trunk.
    pub flight_swing_kp: Vector3<f64>,
    /// Cartesian damping for swings in a flight phase (N s/m).
    pub flight_swing_kd: Vector3<f64>,
    /// Joint damping (N m s/rad) on the joints of swing legs.
    pub joint_damping: f64,
    /// Joint damping (N m s/rad) on the joints of stance legs. Damping there is a force the
    /// MPC did not plan: as the trunk moves over a stance foot its joints turn, and 0.2 N m s/rad
    /// dragged a trot 8 % short of its lateral command (grid mean error 0.024 → 0.018 m/s
    /// without). The expert keeps it in gaits with flight phases, whose landings it steadies.
    pub stance_joint_damping: f64,
    /// Use the spline acceleration feed-forward in swing.
    pub swing_feedforward: bool,
}

impl Default for WholeBodyGains {
    fn default() -> Self {
        Self {
            swing_kp: Vector3::new(150.0, 150.0, 150.0),
            swing_kd: Vector3::new(7.5, 7.5, 7.5),
            flight_swing_kp: Vector3::new(300.0, 300.0, 300.0),
            flight_swing_kd: Vector3::new(10.4, 10.4, 10.4),
            joint_damping: 0.2,
            stance_joint_damping: 0.0,
            swing_feedforward: true,
        }
    }
}

/// What one foot should do this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FootTask {
    /// Push on the ground with this force (world axes, force on the robot).
    Stance(Vector3<f64>),
    /// Follow this swing sample.
    Swing(SwingSample),
    /// Follow this swing sample with the flight-phase gains.
    FlightSwing(SwingSample),
}

/// Workspace of the whole-body layer for one robot (allocation-free per tick).
pub struct WholeBody {
    feet: Vec<FrameId>,
    /// v-indices of the joints of each leg (base to foot).
    leg_dofs: Vec<Vec<usize>>,
    jac: DMatrix<f64>,
    n_joints: usize,
    joint_v0: usize,
    torque_limits: Vec<f64>,
    /// Foot positions (world) at the last evaluation.
    foot_pos: Vec<Vector3<f64>>,
    /// Foot velocities (world) at the last evaluation.
    foot_vel: Vec<Vector3<f64>>,
}

impl WholeBody {
    /// Layer for `model` with the given foot frames and torque limits (one per joint).
    pub fn new(model: &RobotModel, feet: &[FrameId], torque_limits: &[f64]) -> Self {
        let links = model.links();
        let leg_dofs = feet
            .iter()
            .map(|&f| {
                let mut dofs = Vec::new();
                let mut body = Some(model.frame(f).body);
                while let Some(b) = body {
                    if let Some(j) = &links[b].joint {
                        dofs.push(j.v_index);
                    }
                    body = links[b].parent;
                }
                dofs.reverse();
                dofs
            })
            .collect();
        Self {
            feet: feet.to_vec(),
            leg_dofs,
            jac: DMatrix::zeros(6, model.nv()),
            n_joints: model.n_joints(),
            joint_v0: model.joint_v_offset(),
            torque_limits: torque_limits.to_vec(),
            foot_pos: vec![Vector3::zeros(); feet.len()],
            foot_vel: vec![Vector3::zeros(); feet.len()],
        }
    }

    /// Joint v-indices of each leg.
    pub fn leg_dofs(&self) -> &[Vec<usize>] {
        &self.leg_dofs
    }

    /// Foot positions (world) of the last [`WholeBody::torques`] call.
    pub fn foot_positions(&self) -> &[Vector3<f64>] {
        &self.foot_pos
    }

    /// Joint torques for the foot tasks at state (q, v), written into `tau` (one per joint).
    #[allow(clippy::too_many_arguments)]
    pub fn torques(
        &mut self,
        model: &RobotModel,
        data: &mut RobotData,
        q: &DVector<f64>,
        v: &DVector<f64>,
        tasks: &[FootTask],
        gains: &WholeBodyGains,
        tau: &mut [f64],
    ) {
        let v0 = self.joint_v0;
        let need_mass =
            gains.swing_feedforward && tasks.iter().any(|t| !matches!(t, FootTask::Stance(_)));
        if need_mass {
            crba(model, data, q);
        }
        let h: DVector<f64> = nonlinear_effects(model, data, q, v).clone();
        for (j, t) in tau.iter_mut().enumerate().take(self.n_joints) {
            *t = h[v0 + j] - gains.joint_damping * v[v0 + j];
        }
        forward_kinematics_velocity(model, data, q, v);
        for (i, task) in tasks.iter().enumerate() {
            let frame = self.feet[i];
            frame_jacobian_into(model, data, frame, &mut self.jac);
            let dofs = &self.leg_dofs[i];
            let p = data.frame_position(frame);
            let vel = (self.jac.rows(0, 3) * v).fixed_rows::<3>(0).into_owned();
            self.foot_pos[i] = p;
            self.foot_vel[i] = vel;
            let force = match task {
                FootTask::Stance(f) => {
                    for &d in dofs {
                        tau[d - v0] += (gains.joint_damping - gains.stance_joint_damping) * v[d];
                    }
                    -f
                }
                FootTask::Swing(s) | FootTask::FlightSwing(s) => {
                    let (kp, kd) = match task {
                        FootTask::FlightSwing(_) => {
                            (&gains.flight_swing_kp, &gains.flight_swing_kd)
                        }
                        _ => (&gains.swing_kp, &gains.swing_kd),
                    };
                    let e = s.pos - p;
                    let de = s.vel - vel;
                    let mut fc = kp.component_mul(&e) + kd.component_mul(&de);
                    if need_mass && dofs.len() == 3 {
                        let jdv = frame_jdot_v(model, data, q, v, frame)
                            .fixed_rows::<3>(0)
                            .into_owned();
                        let jl = Matrix3::from_fn(|r, c| self.jac[(r, dofs[c])]);
                        let ml = Matrix3::from_fn(|r, c| data.mass_matrix()[(dofs[r], dofs[c])]);
                        // operational-space inertia Λ = (J M⁻¹ Jᵀ)⁻¹; feed-forward Λ (a* − J̇v)
                        if let Some(minv) = ml.try_inverse() {
                            let jmj = jl * minv * jl.transpose() + Matrix3::identity() * 1e-6;
                            if let Some(lambda) = jmj.try_inverse() {
                                fc += lambda * (s.acc - jdv);
                            }
                        }
                    }
                    fc
                }
            };
            for &d in dofs {
                let col = self.jac.fixed_view::<3, 1>(0, d);
                tau[d - v0] += col.dot(&force);
            }
        }
        for (t, lim) in tau.iter_mut().zip(&self.torque_limits) {
            *t = t.clamp(-lim, *lim);
        }
    }
}
