//! One robot on flat ground under the chosen physics backend: actuation, pushes, state reset,
//! step and state readout.

use std::sync::Arc;

use nalgebra::{DVector, Vector3};

use super::actuation::Actuation;
use super::backend::Physics;
use super::options::SimOptions;
use super::push::Push;
use super::state::RobotState;
use super::SimError;
use crate::robot::{BaseKind, RobotDescription};

/// A physics simulation of one robot; owns its world (one per episode, not shared).
pub struct Simulator {
    desc: Arc<RobotDescription>,
    options: SimOptions,
    physics: Physics,
    floating: bool,
    t: f64,
    pushes: Vec<Push>,
    /// Body index receiving each push, resolved once.
    push_bodies: Vec<usize>,
    /// Forces of the pushes active in the current step (reused buffer).
    active_forces: Vec<(usize, Vector3<f64>)>,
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
        if options.gravity.iter().any(|g| !g.is_finite()) {
            return Err(SimError::Option {
                key: "gravity",
                expected: "three finite components (m/s²)",
                got: format!("{:?}", options.gravity),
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
        let physics = Physics::new(&desc, &options)?;
        let floating = matches!(desc.model.base_kind(), BaseKind::Floating);
        let n_feet = desc.feet.len();
        let state = RobotState::zeros(desc.model.nq(), desc.model.nv(), n_feet, floating);
        let mut sim = Self {
            options,
            physics,
            floating,
            t: 0.0,
            pushes: Vec::new(),
            push_bodies: Vec::new(),
            active_forces: Vec::new(),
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

    /// Sets the simulated clock (a restart from a state recorded at time `t`).
    pub fn set_time(&mut self, t: f64) {
        self.t = t;
        self.state.t = t;
    }

    /// The state after the last step (or reset).
    pub fn state(&self) -> &RobotState {
        &self.state
    }

    /// Gauss–Seidel sweeps the native backend's contact solve took in the last step (`None`
    /// under rapier): how hard the contacts were to resolve.
    pub fn contact_solver_sweeps(&self) -> Option<usize> {
        self.physics.solver_sweeps()
    }

    /// Joint torques applied in the last step (after clamping), N·m.
    pub fn applied_torques(&self) -> &[f64] {
        &self.last_torques
    }

    /// Schedules pushes (times relative to the episode start); replaces earlier ones.
    pub fn set_pushes(&mut self, pushes: Vec<Push>) -> Result<(), SimError> {
        let mut bodies = Vec::with_capacity(pushes.len());
        for p in &pushes {
            let model = &self.desc.model;
            let body = model
                .body_index(&p.link)
                .ok_or_else(|| SimError::UnknownLink {
                    link: p.link.clone(),
                    known: model
                        .links()
                        .iter()
                        .map(|l| l.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                })?;
            bodies.push(body);
        }
        // At most every push is active at once: sized here, the step never allocates for it.
        self.active_forces.clear();
        self.active_forces.reserve(pushes.len());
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
        self.physics.set_state(q, v)?;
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
        let nvb = if self.floating { 6 } else { 0 };
        {
            let qj = self.state.joint_positions();
            let vj = &self.state.v.as_slice()[nvb..];
            self.options.actuation.torques(
                command,
                qj,
                vj,
                &self.desc.torque_limits,
                &mut self.torques,
            );
        }
        self.active_forces.clear();
        for (p, &b) in self.pushes.iter().zip(&self.push_bodies) {
            if p.active(self.t) {
                self.active_forces.push((b, p.force_vector()));
            }
        }
        self.physics.step(&self.torques, &self.active_forces)?;
        self.t += self.options.dt;
        self.last_torques.copy_from_slice(&self.torques);
        self.refresh_state(true);
        Ok(())
    }

    fn refresh_state(&mut self, after_step: bool) {
        self.state.t = self.t;
        self.physics
            .read_state(&mut self.state, self.options.dt, after_step);
    }
}
