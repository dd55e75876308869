//! How a controller's command becomes joint torques: exact torques or PD position targets.

use serde::{Deserialize, Serialize};

/// The meaning of the command a controller writes each control tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Actuation {
    /// The command is a joint torque per joint (N·m), clamped to the torque limits.
    #[default]
    Torque,
    /// The command is a joint position target per joint; the simulator applies
    /// `kp (q* - q) - kd q̇` at every physics step, clamped to the torque limits.
    Pd {
        /// Proportional gain per joint (N·m/rad).
        kp: Vec<f64>,
        /// Derivative gain per joint (N·m·s/rad).
        kd: Vec<f64>,
    },
}

impl Actuation {
    /// The command that makes [`Actuation::torques`] produce `tau` (unclamped) at (q, q̇):
    /// `tau` itself, or the PD target `q + (tau + kd q̇) / kp`.
    pub fn command_for(&self, tau: &[f64], q: &[f64], qd: &[f64], out: &mut [f64]) {
        match self {
            Actuation::Torque => out.copy_from_slice(tau),
            Actuation::Pd { kp, kd } => {
                for i in 0..out.len() {
                    out[i] = q[i] + (tau[i] + kd[i] * qd[i]) / kp[i];
                }
            }
        }
    }

    /// Turns a command into torques for the current joint state, clamped to `limits`.
    pub fn torques(&self, command: &[f64], q: &[f64], qd: &[f64], limits: &[f64], out: &mut [f64]) {
        match self {
            Actuation::Torque => {
                for i in 0..out.len() {
                    out[i] = clamp_torque(command[i], limits[i]);
                }
            }
            Actuation::Pd { kp, kd } => {
                for i in 0..out.len() {
                    let tau = kp[i] * (command[i] - q[i]) - kd[i] * qd[i];
                    out[i] = clamp_torque(tau, limits[i]);
                }
            }
        }
    }
}

/// Clamps a torque to ±limit; a non-finite request becomes zero so one bad command cannot
/// poison the physics state (the episode loop reports it separately).
fn clamp_torque(tau: f64, limit: f64) -> f64 {
    if tau.is_finite() {
        tau.clamp(-limit, limit)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torque_commands_are_clamped_to_limits() {
        let mut out = [0.0; 3];
        Actuation::Torque.torques(
            &[5.0, -50.0, f64::NAN],
            &[0.0; 3],
            &[0.0; 3],
            &[10.0; 3],
            &mut out,
        );
        assert_eq!(out, [5.0, -10.0, 0.0]);
    }

    #[test]
    fn pd_commands_track_the_target() {
        let act = Actuation::Pd {
            kp: vec![20.0, 20.0],
            kd: vec![1.0, 1.0],
        };
        let mut out = [0.0; 2];
        act.torques(&[0.5, 0.0], &[0.0, 0.1], &[0.0, 2.0], &[100.0; 2], &mut out);
        assert!((out[0] - 10.0).abs() < 1e-12);
        assert!((out[1] - (-2.0 - 2.0)).abs() < 1e-12);
    }

    #[test]
    fn command_for_inverts_torques() {
        let (q, qd, tau) = ([0.3, -1.2], [0.5, -2.0], [4.0, -7.5]);
        for act in [
            Actuation::Torque,
            Actuation::Pd {
                kp: vec![3.0, 12.0],
                kd: vec![4.0, 0.5],
            },
        ] {
            let (mut cmd, mut out) = ([0.0; 2], [0.0; 2]);
            act.command_for(&tau, &q, &qd, &mut cmd);
            act.torques(&cmd, &q, &qd, &[100.0; 2], &mut out);
            for j in 0..2 {
                assert!((out[j] - tau[j]).abs() < 1e-12, "{act:?}: {out:?}");
            }
        }
    }
}
