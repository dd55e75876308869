//! Contact-consistent state perturbations (paper eq. 2-3): Gaussian (δq, δv) per group, projected
//! into the null space of A_c = [[J_c, 0], [J̇_c, J_c]] of the stance feet, applied as
//! (q ⊕ δq_c, v + δv_c), and rejected while any foot sphere sinks into the ground.
//!
//! The projection holds stance feet still to first order; second-order motion remains (a 0.1 rad
//! joint perturbation moves a stance foot by roughly 0.1 mm), hence the ground tolerance.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::configuration::integrate;
use super::data::RobotData;
use super::description::RobotDescription;
use super::kinematics::{forward_kinematics, frame_jacobian_into};
use super::model::{BaseKind, FrameId, RobotModel};

/// One value per perturbation group (base groups are ignored for a fixed base).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroupValues {
    /// Base position (m, base-frame tangent coordinates).
    pub base_position: f64,
    /// Base orientation (rad, base-frame rotation vector).
    pub base_orientation: f64,
    /// Joint positions (rad).
    pub joint_position: f64,
    /// Base linear velocity (m/s, base frame).
    pub base_linear_velocity: f64,
    /// Base angular velocity (rad/s, base frame).
    pub base_angular_velocity: f64,
    /// Joint velocities (rad/s).
    pub joint_velocity: f64,
}

impl GroupValues {
    /// All groups zero.
    pub const ZERO: GroupValues = GroupValues {
        base_position: 0.0,
        base_orientation: 0.0,
        joint_position: 0.0,
        base_linear_velocity: 0.0,
        base_angular_velocity: 0.0,
        joint_velocity: 0.0,
    };

    /// Upstream Go2 (ILPD) initial-state noise: pos 7e-3, ori 1e-2, lin/ang vel 2e-2, joint pos
    /// 2e-3, joint vel 5e-3.
    pub const GO2_INIT_NOISE: GroupValues = GroupValues {
        base_position: 7e-3,
        base_orientation: 1e-2,
        joint_position: 2e-3,
        base_linear_velocity: 2e-2,
        base_angular_velocity: 2e-2,
        joint_velocity: 5e-3,
    };

    /// Every group scaled by `k`.
    pub fn scaled(&self, k: f64) -> GroupValues {
        GroupValues {
            base_position: k * self.base_position,
            base_orientation: k * self.base_orientation,
            joint_position: k * self.joint_position,
            base_linear_velocity: k * self.base_linear_velocity,
            base_angular_velocity: k * self.base_angular_velocity,
            joint_velocity: k * self.joint_velocity,
        }
    }

    fn position_entry(&self, floating: bool, k: usize) -> f64 {
        match (floating, k) {
            (true, 0..=2) => self.base_position,
            (true, 3..=5) => self.base_orientation,
            _ => self.joint_position,
        }
    }

    fn velocity_entry(&self, floating: bool, k: usize) -> f64 {
        match (floating, k) {
            (true, 0..=2) => self.base_linear_velocity,
            (true, 3..=5) => self.base_angular_velocity,
            _ => self.joint_velocity,
        }
    }
}

/// What the velocity rows of A_c hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VelocityRows {
    /// The paper's [J̇_c, J_c] with J̇_c = dJ_c/dt along v (central differences).
    JacobianTimeDerivative,
    /// [∂(J_c v)/∂q, J_c]: the exact linearisation of the stance-foot velocity J_c(q) v.
    Linearized,
}

/// Settings of the perturbation sampler.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerturbationOptions {
    /// Mean of each group (usually zero).
    pub mean: GroupValues,
    /// Standard deviation of each group.
    pub sigma: GroupValues,
    /// A sample is rejected when a foot centre is lower than `foot_radius - ground_tolerance` (m).
    pub ground_tolerance: f64,
    /// Draws before giving up.
    pub max_attempts: usize,
    /// Velocity rows of A_c.
    pub velocity_rows: VelocityRows,
}

impl Default for PerturbationOptions {
    fn default() -> Self {
        Self {
            mean: GroupValues::ZERO,
            sigma: GroupValues::GO2_INIT_NOISE,
            ground_tolerance: 2e-3,
            max_attempts: 100,
            velocity_rows: VelocityRows::JacobianTimeDerivative,
        }
    }
}

/// One accepted perturbation.
#[derive(Debug, Clone, PartialEq)]
pub struct Perturbed {
    /// q ⊕ δq_c.
    pub q: DVector<f64>,
    /// v + δv_c.
    pub v: DVector<f64>,
    /// The projected configuration perturbation δq_c (tangent, length nv).
    pub dq: DVector<f64>,
    /// The projected velocity perturbation δv_c.
    pub dv: DVector<f64>,
    /// Draws used, including the accepted one.
    pub attempts: usize,
}

/// Why no perturbation came out.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PerturbationError {
    /// Every draw put a foot below the ground.
    #[error(
        "all {attempts} perturbation draws put a foot below the ground (tolerance {tolerance} m)"
    )]
    Rejected {
        /// Draws tried.
        attempts: usize,
        /// The ground tolerance in force.
        tolerance: f64,
    },
    /// The contact mask does not have one flag per foot.
    #[error("contact mask has {got} flags, the robot has {expected} feet")]
    ContactMask {
        /// Number of feet.
        expected: usize,
        /// Flags given.
        got: usize,
    },
    /// The state has the wrong size.
    #[error("state has q of {q} and v of {v}, the model expects {nq} and {nv}")]
    StateSize {
        /// Given q length.
        q: usize,
        /// Given v length.
        v: usize,
        /// Model nq.
        nq: usize,
        /// Model nv.
        nv: usize,
    },
}

/// Contact-consistent perturbation sampler for one robot (owns its workspace).
#[derive(Debug, Clone)]
pub struct ContactPerturbation {
    model: Arc<RobotModel>,
    data: RobotData,
    feet: Vec<FrameId>,
    foot_radius: f64,
    options: PerturbationOptions,
    jac: DMatrix<f64>,
}

/// Step for the central differences of J (J̇ along v, or ∂(J v)/∂q).
const FD_STEP: f64 = 1e-6;

impl ContactPerturbation {
    /// Sampler for the feet, foot radius and model of `desc`.
    pub fn new(desc: &RobotDescription, options: PerturbationOptions) -> Self {
        let model = desc.model.clone();
        Self {
            data: model.new_data(),
            jac: DMatrix::zeros(6, model.nv()),
            model,
            feet: desc.foot_frames.clone(),
            foot_radius: desc.foot_radius,
            options,
        }
    }

    /// The options in force.
    pub fn options(&self) -> &PerturbationOptions {
        &self.options
    }

    fn check(
        &self,
        q: &DVector<f64>,
        v: &DVector<f64>,
        contact: &[bool],
    ) -> Result<(), PerturbationError> {
        if contact.len() != self.feet.len() {
            return Err(PerturbationError::ContactMask {
                expected: self.feet.len(),
                got: contact.len(),
            });
        }
        if q.len() != self.model.nq() || v.len() != self.model.nv() {
            return Err(PerturbationError::StateSize {
                q: q.len(),
                v: v.len(),
                nq: self.model.nq(),
                nv: self.model.nv(),
            });
        }
        Ok(())
    }

    /// Stacked linear Jacobians (3 rows per stance foot) at `q`.
    fn stance_jacobian(&mut self, q: &DVector<f64>, contact: &[bool]) -> DMatrix<f64> {
        let nv = self.model.nv();
        let stance: Vec<FrameId> = self
            .feet
            .iter()
            .zip(contact)
            .filter(|(_, &c)| c)
            .map(|(&f, _)| f)
            .collect();
        let mut out = DMatrix::zeros(3 * stance.len(), nv);
        forward_kinematics(&self.model, &mut self.data, q);
        for (i, &f) in stance.iter().enumerate() {
            frame_jacobian_into(&self.model, &self.data, f, &mut self.jac);
            out.view_mut((3 * i, 0), (3, nv))
                .copy_from(&self.jac.rows(0, 3));
        }
        out
    }

    /// A_c = [[J_c, 0], [V_c, J_c]] for the stance feet, where V_c is J̇_c or ∂(J_c v)/∂q per
    /// [`VelocityRows`]; shape (6 n_stance) x (2 nv).
    pub fn constraint_matrix(
        &mut self,
        q: &DVector<f64>,
        v: &DVector<f64>,
        contact: &[bool],
    ) -> Result<DMatrix<f64>, PerturbationError> {
        self.check(q, v, contact)?;
        let nv = self.model.nv();
        let jc = self.stance_jacobian(q, contact);
        let rows = jc.nrows();
        let mut velocity_rows = DMatrix::zeros(rows, nv);
        if rows > 0 {
            match self.options.velocity_rows {
                VelocityRows::JacobianTimeDerivative => {
                    let plus =
                        self.stance_jacobian(&integrate(&self.model, q, &(v * FD_STEP)), contact);
                    let minus =
                        self.stance_jacobian(&integrate(&self.model, q, &(v * -FD_STEP)), contact);
                    velocity_rows = (plus - minus) / (2.0 * FD_STEP);
                }
                VelocityRows::Linearized => {
                    for k in 0..nv {
                        let mut e = DVector::zeros(nv);
                        e[k] = FD_STEP;
                        let plus =
                            self.stance_jacobian(&integrate(&self.model, q, &e), contact) * v;
                        let minus =
                            self.stance_jacobian(&integrate(&self.model, q, &(-&e)), contact) * v;
                        velocity_rows.set_column(k, &((plus - minus) / (2.0 * FD_STEP)));
                    }
                }
            }
        }
        let mut a = DMatrix::zeros(2 * rows, 2 * nv);
        a.view_mut((0, 0), (rows, nv)).copy_from(&jc);
        a.view_mut((rows, 0), (rows, nv)).copy_from(&velocity_rows);
        a.view_mut((rows, nv), (rows, nv)).copy_from(&jc);
        Ok(a)
    }

    /// Orthonormal basis (rows) of the row space of A_c at (q, v); empty without stance feet.
    pub fn constraint_row_space(
        &mut self,
        q: &DVector<f64>,
        v: &DVector<f64>,
        contact: &[bool],
    ) -> Result<DMatrix<f64>, PerturbationError> {
        let a = self.constraint_matrix(q, v, contact)?;
        let n = a.ncols();
        if a.nrows() == 0 {
            return Ok(DMatrix::zeros(0, n));
        }
        let svd = a.svd(false, true);
        let Some(v_t) = svd.v_t else {
            return Ok(DMatrix::zeros(0, n));
        };
        let tol = svd.singular_values.max() * 1e-10;
        let keep: Vec<usize> = svd
            .singular_values
            .iter()
            .enumerate()
            .filter(|(_, &s)| s > tol)
            .map(|(i, _)| i)
            .collect();
        Ok(v_t.select_rows(keep.iter()))
    }

    /// Removes from [δq; δv] its component in the row space `basis` (from [`Self::constraint_row_space`]).
    pub fn project_with(
        basis: &DMatrix<f64>,
        dq: &DVector<f64>,
        dv: &DVector<f64>,
    ) -> (DVector<f64>, DVector<f64>) {
        let nv = dq.len();
        let mut x = DVector::zeros(2 * nv);
        x.rows_mut(0, nv).copy_from(dq);
        x.rows_mut(nv, nv).copy_from(dv);
        if basis.nrows() > 0 {
            let coefficients = basis * &x;
            x -= basis.transpose() * coefficients;
        }
        (x.rows(0, nv).into_owned(), x.rows(nv, nv).into_owned())
    }

    /// Projects (δq, δv) into the null space of A_c at (q, v): (I - A_c⁺ A_c) [δq; δv].
    pub fn project(
        &mut self,
        q: &DVector<f64>,
        v: &DVector<f64>,
        contact: &[bool],
        dq: &DVector<f64>,
        dv: &DVector<f64>,
    ) -> Result<(DVector<f64>, DVector<f64>), PerturbationError> {
        let basis = self.constraint_row_space(q, v, contact)?;
        Ok(Self::project_with(&basis, dq, dv))
    }

    /// Draws a raw (unprojected) perturbation.
    pub fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> (DVector<f64>, DVector<f64>) {
        let floating = self.model.base_kind() == BaseKind::Floating;
        let (mean, sigma) = (self.options.mean, self.options.sigma);
        let nv = self.model.nv();
        let mut dq = DVector::zeros(nv);
        let mut dv = DVector::zeros(nv);
        for k in 0..nv {
            let z: f64 = StandardNormal.sample(rng);
            dq[k] = mean.position_entry(floating, k) + sigma.position_entry(floating, k) * z;
        }
        for k in 0..nv {
            let z: f64 = StandardNormal.sample(rng);
            dv[k] = mean.velocity_entry(floating, k) + sigma.velocity_entry(floating, k) * z;
        }
        (dq, dv)
    }

    /// Lowest foot-centre height minus the foot radius at q (negative: penetration).
    pub fn lowest_foot_clearance(&mut self, q: &DVector<f64>) -> f64 {
        forward_kinematics(&self.model, &mut self.data, q);
        self.feet
            .iter()
            .map(|&f| self.data.frame_position(f).z - self.foot_radius)
            .fold(f64::INFINITY, f64::min)
    }

    /// Samples a contact-consistent perturbation of (q, v) with stance mask `contact` (one flag
    /// per foot, in description order), redrawing while a foot is below the ground.
    pub fn sample<R: Rng + ?Sized>(
        &mut self,
        q: &DVector<f64>,
        v: &DVector<f64>,
        contact: &[bool],
        rng: &mut R,
    ) -> Result<Perturbed, PerturbationError> {
        self.check(q, v, contact)?;
        let tolerance = self.options.ground_tolerance;
        let basis = self.constraint_row_space(q, v, contact)?;
        for attempt in 1..=self.options.max_attempts {
            let (dq, dv) = self.draw(rng);
            let (dq, dv) = Self::project_with(&basis, &dq, &dv);
            let q_new = integrate(&self.model, q, &dq);
            if self.lowest_foot_clearance(&q_new) < -tolerance {
                continue;
            }
            let v_new = v + &dv;
            return Ok(Perturbed {
                q: q_new,
                v: v_new,
                dq,
                dv,
                attempts: attempt,
            });
        }
        Err(PerturbationError::Rejected {
            attempts: self.options.max_attempts,
            tolerance,
        })
    }
}
