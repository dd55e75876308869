//! Single-rigid-body MPC: force distribution, zero swing forces, friction cone, acceleration,
//! and the value-update path of cached solvers.

use gaitlab::expert::quadruped::foothold::{
    plan_touchdowns, BaseMotion, FootholdConfig, VelocityCommand, GRAVITY,
};
use gaitlab::expert::quadruped::reference::reference_trajectory;
use gaitlab::expert::quadruped::srb_mpc::{MpcInput, MpcSolution, SrbMpc, SrbMpcConfig, SrbState};
use gaitlab::gait::{horizon_schedule, AnchoredGait, ContactTimeline, Gait};
use nalgebra::{Vector2, Vector3};

const Z: f64 = 0.3;

fn x_rest(yaw: f64) -> SrbState {
    SrbState {
        rpy: Vector3::new(0.0, 0.0, yaw),
        pos: Vector3::new(0.2, -0.1, Z),
        ..Default::default()
    }
}

/// Solves one problem: gait anchored at 0, planning at time `t`, state `x0`, command `cmd`.
fn solve(
    mpc: &mut SrbMpc,
    gait: Gait,
    t: f64,
    x0: SrbState,
    cmd: VelocityCommand,
) -> (MpcSolution, Vec<bool>) {
    let cfg = mpc.config().clone();
    let tl = AnchoredGait::new(gait, 0.0, 0.0);
    let sched = horizon_schedule(&tl, t, cfg.horizon, cfg.dt);
    let fh = FootholdConfig::go2();
    let base = BaseMotion {
        pos: x0.pos,
        yaw: x0.rpy.z,
        vel: x0.vel,
    };
    let tds = plan_touchdowns(&fh, &tl, &base, &cmd, t, cfg.horizon as f64 * cfg.dt, 0.3);
    let rot = |v: Vector2<f64>| {
        let (s, c) = x0.rpy.z.sin_cos();
        Vector3::new(
            x0.pos.x + c * v.x - s * v.y,
            x0.pos.y + s * v.x + c * v.y,
            fh.ground_z,
        )
    };
    let mut feet = Vec::new();
    for k in 0..cfg.horizon {
        let tk = t + (k as f64 + 0.5) * cfg.dt;
        for (td, hip) in tds.iter().zip(&fh.hip_offsets).take(4) {
            let p = td
                .iter()
                .rfind(|td| td.time <= tk)
                .map(|td| td.pos)
                .unwrap_or(rot(*hip));
            feet.push(p);
        }
    }
    let mut reference = Vec::new();
    reference_trajectory(&x0, &cmd, Z, x0.rpy.z, cfg.horizon, cfg.dt, &mut reference);
    let input = MpcInput {
        x0,
        reference: &reference,
        schedule: &sched,
        foot_pos: &feet,
    };
    let sol = mpc.solve(&input).expect("MPC solves").clone();
    (sol, sched.stance)
}

fn assert_friction_and_bounds(sol: &MpcSolution, cfg: &SrbMpcConfig) {
    for f in &sol.forces {
        if f.norm() == 0.0 {
            continue;
        }
        let lim = cfg.mu * f.z + 1e-3;
        assert!(
            f.x.abs() <= lim && f.y.abs() <= lim,
            "outside friction pyramid: {f}"
        );
        assert!(
            f.z >= cfg.f_min - 1e-3 && f.z <= cfg.f_max + 1e-3,
            "normal force out of bounds: {f}"
        );
    }
}

#[test]
fn standing_carries_the_weight_without_tangential_force() {
    for yaw in [0.0, 1.1] {
        let mut mpc = SrbMpc::new(SrbMpcConfig::go2()).unwrap();
        let m = mpc.config().mass;
        let (sol, _) = solve(
            &mut mpc,
            Gait::stand(4),
            0.0,
            x_rest(yaw),
            VelocityCommand::default(),
        );
        for k in 0..mpc.config().horizon {
            let total: Vector3<f64> = (0..4).map(|i| sol.force(k, i)).sum();
            assert!(
                (total.z - m * GRAVITY).abs() < 0.02 * m * GRAVITY,
                "knot {k}: Σfz = {}",
                total.z
            );
            for i in 0..4 {
                let f = sol.force(k, i);
                assert!(f.xy().norm() < 0.5, "knot {k} foot {i}: tangential {f}");
                assert!((f.z - m * GRAVITY / 4.0).abs() < 3.0, "uneven share {f}");
            }
        }
        // the body stays put
        assert!(sol
            .predicted
            .iter()
            .all(|x| (x.pos - x_rest(yaw).pos).norm() < 2e-3));
    }
}

#[test]
fn trot_has_zero_force_on_swing_feet_and_respects_friction() {
    let mut mpc = SrbMpc::new(SrbMpcConfig::go2()).unwrap();
    let cmd = VelocityCommand {
        vx: 0.5,
        vy: 0.2,
        yaw_rate: 0.3,
    };
    for step in 0..12 {
        let t = 0.05 * step as f64 + 0.013;
        let (sol, stance) = solve(&mut mpc, Gait::trot(), t, x_rest(0.4), cmd);
        let m = mpc.config().mass;
        for k in 0..mpc.config().horizon {
            let mut fz = 0.0;
            for i in 0..4 {
                let f = sol.force(k, i);
                if stance[k * 4 + i] {
                    fz += f.z;
                } else {
                    assert_eq!(f, Vector3::zeros(), "swing foot {i} loaded at knot {k}");
                }
            }
            // the stance feet carry the body (the trot never has a flight phase)
            assert!(fz > 0.5 * m * GRAVITY, "knot {k}: Σfz = {fz}");
        }
        assert_friction_and_bounds(&sol, mpc.config());
    }
    // 12 replans over 0.6 s of a 0.5 s gait at an offset of 0.013 s: 10 distinct patterns
    assert_eq!(mpc.cached_patterns(), 10);
}

#[test]
fn forward_command_gives_net_forward_force() {
    let mut mpc = SrbMpc::new(SrbMpcConfig::go2()).unwrap();
    for (vx, vy) in [(0.5, 0.0), (-0.3, 0.0), (0.0, 0.3)] {
        let cmd = VelocityCommand {
            vx,
            vy,
            yaw_rate: 0.0,
        };
        let (sol, _) = solve(&mut mpc, Gait::trot(), 0.0, x_rest(0.0), cmd);
        let total: Vector3<f64> = (0..4).map(|i| sol.force(0, i)).sum();
        assert!(
            total.x * vx.signum() > 5.0 || vx == 0.0,
            "vx {vx}: Σf = {total}"
        );
        assert!(
            total.y * vy.signum() > 5.0 || vy == 0.0,
            "vy {vy}: Σf = {total}"
        );
        assert!(sol.predicted[3].vel.x * vx >= 0.0);
        assert_friction_and_bounds(&sol, mpc.config());
    }
}

#[test]
fn a_tight_friction_cone_limits_the_push() {
    let mut cfg = SrbMpcConfig::go2();
    cfg.mu = 0.05;
    let mut mpc = SrbMpc::new(cfg.clone()).unwrap();
    let cmd = VelocityCommand {
        vx: 1.0,
        vy: 0.0,
        yaw_rate: 0.0,
    };
    let (sol, _) = solve(&mut mpc, Gait::stand(4), 0.0, x_rest(0.0), cmd);
    let total: Vector3<f64> = (0..4).map(|i| sol.force(0, i)).sum();
    assert!(
        total.x > 0.5 * cfg.mu * total.z,
        "cone should be active: {total}"
    );
    assert_friction_and_bounds(&sol, &cfg);
}

#[test]
fn reused_solver_matches_a_fresh_one() {
    let mut reused = SrbMpc::new(SrbMpcConfig::go2()).unwrap();
    let (first, _) = solve(
        &mut reused,
        Gait::trot(),
        0.0,
        x_rest(0.0),
        VelocityCommand::default(),
    );
    assert!(first.built_solver);
    let mut x = x_rest(0.3);
    x.vel = Vector3::new(0.2, -0.1, 0.05);
    x.omega = Vector3::new(0.1, -0.2, 0.3);
    x.rpy.x = 0.05;
    let cmd = VelocityCommand {
        vx: 0.4,
        vy: 0.1,
        yaw_rate: -0.2,
    };
    let (again, _) = solve(&mut reused, Gait::trot(), 0.0, x, cmd);
    assert!(!again.built_solver);
    let mut fresh = SrbMpc::new(SrbMpcConfig::go2()).unwrap();
    let (reference, _) = solve(&mut fresh, Gait::trot(), 0.0, x, cmd);
    assert!(reference.built_solver);
    for (a, b) in again.forces.iter().zip(&reference.forces) {
        assert!((a - b).norm() < 0.05 * (1.0 + b.norm()), "{a} vs {b}");
    }
    // and the update actually changed the answer
    let d: f64 = again
        .forces
        .iter()
        .zip(&first.forces)
        .map(|(a, b)| (a - b).norm())
        .sum();
    assert!(d > 1.0);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let mut mpc = SrbMpc::new(SrbMpcConfig::go2()).unwrap();
    let tl = AnchoredGait::new(Gait::trot(), 0.0, 0.0);
    let sched = horizon_schedule(&tl, 0.0, 5, 0.05);
    let input = MpcInput {
        x0: x_rest(0.0),
        reference: &[],
        schedule: &sched,
        foot_pos: &[],
    };
    assert!(mpc.solve(&input).is_err());
    let mut cfg = SrbMpcConfig::go2();
    cfg.horizon = 0;
    assert!(SrbMpc::new(cfg).is_err());
    assert_eq!(tl.n_feet(), 4);
}
