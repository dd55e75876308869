//! The DCM step-location/timing QP: bounds hold under disturbances, and an undisturbed DCM
//! gives the nominal step, timing and offset.

use gaitlab::expert::biped::{
    nominal_offset, DcmStepper, GaitParams, StepperInput, StepperWeights,
};
use nalgebra::{Rotation2, Vector2};

fn input(
    gait: GaitParams,
    t: f64,
    dcm_local: Vector2<f64>,
    yaw: f64,
    left: bool,
    cmd: [f64; 2],
) -> StepperInput {
    let u0 = Vector2::new(0.4, -0.2);
    let rot = Rotation2::new(yaw);
    StepperInput {
        t,
        dcm: u0 + rot * dcm_local,
        stance_foot: u0,
        com_velocity: rot * Vector2::new(cmd[0], cmd[1]),
        yaw,
        stance_is_left: left,
        command: cmd,
        gait,
    }
}

#[test]
fn bounds_hold_for_disturbed_dcm_states() {
    let mut qp = DcmStepper::new(StepperWeights::default()).unwrap();
    for gait in [GaitParams::walking(), GaitParams::running()] {
        let w = gait.omega;
        for &t in &[0.0, 0.05, 0.12, 0.3] {
            for &(dx, dy) in &[(0.0, 0.0), (0.3, 0.1), (-0.4, -0.3), (0.05, 0.6)] {
                for &left in &[true, false] {
                    let inp = input(gait, t, Vector2::new(dx, dy), 0.7, left, [0.5, -0.1]);
                    let s = qp.solve(&inp).unwrap();
                    let t_lo = gait.stance_bounds[0].max(t);
                    let t_hi = gait.stance_bounds[1].max(t_lo + 0.001);
                    assert!(
                        s.tau >= (w * t_lo).exp() - 1e-6 && s.tau <= (w * t_hi).exp() + 1e-6,
                        "tau {} at t {t}",
                        s.tau
                    );
                    assert!(s.duration >= t - 1e-9, "step ends before now");
                    assert!(s.slack.iter().all(|&x| x >= -1e-6), "slacks {:?}", s.slack);
                    // Step relative to the stance foot in the heading frame, inside the bounds
                    // once the slacks are added.
                    let rel = Rotation2::new(-0.7) * (s.step - inp.stance_foot);
                    let rel_nom = Rotation2::new(-0.7) * (s.nominal_step - inp.stance_foot);
                    let tol = 1e-5;
                    assert!(rel.x <= rel_nom.x + gait.length_bounds[1] + s.slack[0] + tol);
                    assert!(rel.x >= rel_nom.x + gait.length_bounds[0] - s.slack[1] - tol);
                    let (out, inw) = (gait.width_bounds[0], gait.width_bounds[1]);
                    let (lo, hi) = if left { (-out, inw) } else { (-inw, out) };
                    assert!(
                        rel.y <= rel_nom.y + hi + s.slack[2] + tol,
                        "y {} nominal {}",
                        rel.y,
                        rel_nom.y
                    );
                    assert!(rel.y >= rel_nom.y + lo - s.slack[3] - tol);
                    if gait.has_flight() {
                        let lo = gait
                            .nominal_flight(s.tau, gait.flight_height_bounds[0])
                            .max(0.0);
                        let hi = gait.nominal_flight(s.tau, gait.flight_height_bounds[1]);
                        assert!(
                            s.flight >= lo - 1e-9 && s.flight <= hi + 1e-9,
                            "flight {} not in [{lo}, {hi}]",
                            s.flight
                        );
                    } else {
                        assert_eq!(s.flight, 0.0);
                    }
                    // The DCM equality holds.
                    let dcm = Rotation2::new(-0.7) * (inp.dcm - inp.stance_foot);
                    let vel = Rotation2::new(-0.7) * inp.com_velocity;
                    let off = Rotation2::new(-0.7) * s.offset;
                    let drift = if gait.has_flight() {
                        vel * s.flight
                    } else {
                        Vector2::zeros()
                    };
                    let lhs = rel + off - s.tau * (-w * t).exp() * dcm - drift;
                    // Exact unless the flight projection moved t_f.
                    if !gait.has_flight() {
                        assert!(lhs.norm() < 1e-4, "equality residual {}", lhs.norm());
                    }
                }
            }
        }
    }
}

#[test]
fn undisturbed_dcm_gives_the_nominal_step_and_timing() {
    let mut qp = DcmStepper::new(StepperWeights::default()).unwrap();
    for gait in [GaitParams::walking(), GaitParams::running()] {
        let w = gait.omega;
        let tau = gait.tau_nominal();
        let flight = if gait.has_flight() { gait.flight } else { 0.0 };
        for &left in &[true, false] {
            for cmd in [[0.0, 0.0], [0.4, 0.1], [-0.3, 0.0]] {
                // On the periodic gait the DCM starts the step at the previous step's offset.
                let (_, start_offset) = nominal_offset(&gait, !left, cmd, tau, flight);
                let (step_nom, offset_nom) = nominal_offset(&gait, left, cmd, tau, flight);
                for &t in &[0.0, 0.04, 0.08] {
                    let dcm = start_offset * (w * t).exp();
                    let s = qp.solve(&input(gait, t, dcm, 0.0, left, cmd)).unwrap();
                    let rel = s.step - Vector2::new(0.4, -0.2);
                    assert!(
                        (rel - step_nom).norm() < 1e-4,
                        "step {rel:?} nominal {step_nom:?}"
                    );
                    assert!((s.duration - gait.stance).abs() < 1e-4, "T {}", s.duration);
                    assert!((s.offset - offset_nom).norm() < 1e-4);
                    assert!(
                        (s.flight - flight).abs() < 1e-4,
                        "flight {} nominal {flight}",
                        s.flight
                    );
                }
            }
        }
    }
}

#[test]
fn a_dcm_pushed_forward_steps_further_or_sooner() {
    let mut qp = DcmStepper::new(StepperWeights::default()).unwrap();
    let gait = GaitParams::walking();
    let (_, start) = nominal_offset(&gait, false, [0.0, 0.0], gait.tau_nominal(), 0.0);
    let calm = qp
        .solve(&input(
            gait,
            0.05,
            start * (gait.omega * 0.05).exp(),
            0.0,
            true,
            [0.0, 0.0],
        ))
        .unwrap();
    let pushed_dcm = start * (gait.omega * 0.05).exp() + Vector2::new(0.05, 0.0);
    let pushed = qp
        .solve(&input(gait, 0.05, pushed_dcm, 0.0, true, [0.0, 0.0]))
        .unwrap();
    assert!(
        pushed.step.x > calm.step.x + 0.05,
        "{} vs {}",
        pushed.step.x,
        calm.step.x
    );
}
