//! MPC reference trajectory from a velocity command.

use nalgebra::Vector3;

use crate::gait::{ContactTimeline, GaitScheduler};

use super::foothold::{predict_base, BaseMotion, VelocityCommand, GRAVITY};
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

/// Puts the height reference of every knot inside a flight phase (no foot in stance under
/// `timeline`) on the ballistic arc from that flight's lift-off `t_lo` to its touchdown `t_td`:
/// `z = z_ref + g/2 (t − t_lo)(t_td − t)`, `ż = g/2 (t_lo + t_td − 2t)`. With a flat height
/// reference the MPC launched too little (a high jump costs height error on every flight knot),
/// so the feet hit the ground before the planned touchdown while the plan still had them in
/// the air. `out[k]` is the reference at time `t + (k + 1) dt`.
pub fn add_flight_arcs(timeline: &GaitScheduler, t: f64, dt: f64, out: &mut [SrbState]) {
    let nf = timeline.n_feet();
    for (k, r) in out.iter_mut().enumerate() {
        let tk = t + (k + 1) as f64 * dt;
        if (0..nf).any(|i| timeline.in_stance(i, tk)) {
            continue;
        }
        let active = timeline.active(tk);
        let since = (0..nf)
            .map(|i| active.time_in_mode(i, tk))
            .fold(f64::INFINITY, f64::min);
        let t_td = (0..nf)
            .filter_map(|i| timeline.next_switch(i, tk).map(|s| s.time))
            .fold(f64::INFINITY, f64::min);
        if !(since.is_finite() && t_td.is_finite()) {
            continue;
        }
        let t_lo = tk - since;
        r.pos.z += 0.5 * GRAVITY * (tk - t_lo) * (t_td - tk);
        r.vel.z = 0.5 * GRAVITY * (t_lo + t_td - 2.0 * tk);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::Gait;

    #[test]
    fn flight_knots_follow_the_ballistic_arc() {
        // jump: stance [0, 0.2), flight [0.2, 0.5)
        let s = GaitScheduler::new(Gait::jump(), 0.0, 0.0);
        let x0 = SrbState::default();
        let mut r = Vec::new();
        reference_trajectory(&x0, &VelocityCommand::default(), 0.3, 0.0, 10, 0.05, &mut r);
        add_flight_arcs(&s, 0.0, 0.05, &mut r);
        // knot times 0.05 … 0.5: stance up to 0.15, the arc at 0.25 … 0.45, touchdown at 0.5
        for (k, x) in r.iter().enumerate() {
            let tk = (k + 1) as f64 * 0.05;
            let want = if tk > 0.2 + 1e-9 && tk < 0.5 - 1e-9 {
                0.3 + 0.5 * GRAVITY * (tk - 0.2) * (0.5 - tk)
            } else {
                0.3
            };
            assert!(
                (x.pos.z - want).abs() < 1e-9,
                "knot {k}: {} vs {want}",
                x.pos.z
            );
        }
        // apex in the middle of the flight with zero vertical velocity
        assert!(r[6].vel.z.abs() < 1e-9 && r[4].vel.z > 0.0 && r[8].vel.z < 0.0);
        // a trot has no flight knots
        let trot = GaitScheduler::new(Gait::trot(), 0.0, 0.0);
        let mut r2 = Vec::new();
        reference_trajectory(
            &x0,
            &VelocityCommand::default(),
            0.3,
            0.0,
            10,
            0.05,
            &mut r2,
        );
        add_flight_arcs(&trot, 0.0, 0.05, &mut r2);
        assert!(r2
            .iter()
            .all(|x| (x.pos.z - 0.3).abs() < 1e-12 && x.vel.z.abs() < 1e-12));
    }
}
