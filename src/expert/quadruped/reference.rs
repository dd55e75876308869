//! MPC reference trajectory from a velocity command.

use nalgebra::Vector3;

use super::foothold::{predict_base, BaseMotion, VelocityCommand};
use super::srb_mpc::SrbState;

/// Writes the references of knots 1 … n into `out`: COM moving under the command from its
/// current position (exact arc), height `z_ref`, level roll and pitch, yaw advancing at the
/// commanded rate from the desired heading `yaw0` (the integral of the commanded yaw rate, so
/// yaw drift is pulled back), commanded linear and angular velocity.
pub fn reference_trajectory(
    x0: &SrbState,
    cmd: &VelocityCommand,
    z_ref: f64,
    yaw0: f64,
    n: usize,
    dt: f64,
    out: &mut Vec<SrbState>,
) {
    out.clear();
    let base = BaseMotion {
        pos: x0.pos,
        yaw: yaw0,
        vel: x0.vel,
    };
    for k in 1..=n {
        let t = k as f64 * dt;
        let (p, yaw) = predict_base(&base, cmd, t);
        let (s, c) = yaw.sin_cos();
        out.push(SrbState {
            rpy: Vector3::new(0.0, 0.0, yaw),
            pos: Vector3::new(p.x, p.y, z_ref),
            omega: Vector3::new(0.0, 0.0, cmd.yaw_rate),
            vel: Vector3::new(c * cmd.vx - s * cmd.vy, s * cmd.vx + c * cmd.vy, 0.0),
        });
    }
}
