//! Bolt's heading-frame observation (`bolt_heading` state layout, `next_touchdown_heading`
//! goal) is yaw-invariant: a copy of a state turned about the vertical by any angle gives the
//! same features to rounding, while the upstream layout (world-axes quaternion, feet and
//! touchdown target) does not.

use nalgebra::{DVector, UnitQuaternion, Vector3};

use gaitlab::dataset::SampleState;
use gaitlab::eval::observation::{state_width, write_state_features};
use gaitlab::goal::{block_width, write_blocks, FootSwitch, GoalBlock, GoalInputs};
use gaitlab::robot::StateLayout;
use gaitlab::sim::RobotState;

/// A mid-stride Bolt state: tilted base, moving, one foot ahead and to the side.
fn state() -> RobotState {
    let mut s = RobotState::zeros(13, 12, 2, true);
    let quat = UnitQuaternion::from_euler_angles(0.06, -0.11, 0.4);
    let c = quat.quaternion().coords;
    let q = [
        0.31, -0.12, 0.33, c.x, c.y, c.z, c.w, -0.3, 0.8, -1.5, 0.25, 0.7, -1.6,
    ];
    s.q = DVector::from_row_slice(&q);
    s.v = DVector::from_fn(12, |i, _| 0.1 * (i as f64 + 1.0).sin());
    s.foot_pos = vec![
        Vector3::new(0.45, -0.05, 0.02),
        Vector3::new(0.2, -0.22, 0.06),
    ];
    s.contact = vec![true, false];
    s
}

/// `s` turned by `yaw` about the world vertical through the origin.
fn yawed(s: &RobotState, yaw: f64) -> RobotState {
    let turn = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
    let mut out = s.clone();
    let p = turn * s.base_position();
    let r = turn * s.base_orientation();
    let c = r.quaternion().coords;
    for (i, x) in [p.x, p.y, p.z, c.x, c.y, c.z, c.w].into_iter().enumerate() {
        out.q[i] = x;
    }
    // Base twist is in the base frame: unchanged by the turn.
    out.foot_pos = s.foot_pos.iter().map(|f| turn * f).collect();
    out
}

fn features(layout: StateLayout, s: &RobotState) -> Vec<f64> {
    let mut sample = SampleState::from_state(s);
    let plan = vec![
        vec![FootSwitch {
            in_contact_after: false,
            target_base: [0.0; 3],
            time_to_switch: 0.1,
        }],
        vec![FootSwitch {
            in_contact_after: true,
            target_base: [0.15, -0.1, -0.3],
            time_to_switch: 0.05,
        }],
    ];
    sample.set_planned_contact(&plan).unwrap();
    let mut out = vec![0.0; state_width(layout, 6, 2)];
    write_state_features(layout, &sample, &mut out);
    out
}

fn goal(block: GoalBlock, s: &RobotState) -> Vec<f64> {
    let plan = vec![
        vec![
            FootSwitch {
                in_contact_after: false,
                target_base: [0.0; 3],
                time_to_switch: 0.1,
            },
            FootSwitch {
                in_contact_after: true,
                target_base: [0.3, 0.1, -0.3],
                time_to_switch: 0.35,
            },
        ],
        vec![
            FootSwitch {
                in_contact_after: true,
                target_base: [0.15, -0.1, -0.3],
                time_to_switch: 0.05,
            },
            FootSwitch::default(),
        ],
    ];
    let inputs = GoalInputs {
        switches: &plan,
        command: [0.5, 0.0, 0.0],
        gait_index: 0,
        n_gaits: 2,
        phase: 0.3,
        base_orientation: s.base_orientation(),
    };
    let mut out = vec![0.0; block_width(&block, 2, 2)];
    write_blocks(&[block], &inputs, &mut out, 0).unwrap();
    out
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_yawed_copy_of_a_state_has_the_same_heading_features() {
    let s = state();
    let heading = features(StateLayout::BoltHeading, &s);
    assert_eq!(heading.len(), 31);
    let touchdown = goal(GoalBlock::NextTouchdownHeading, &s);
    for yaw in [-2.8, -0.7, 0.3, 1.6, 3.1] {
        let t = yawed(&s, yaw);
        let d = max_diff(&heading, &features(StateLayout::BoltHeading, &t));
        assert!(d < 1e-12, "yaw {yaw}: state features differ by {d}");
        let d = max_diff(&touchdown, &goal(GoalBlock::NextTouchdownHeading, &t));
        assert!(d < 1e-12, "yaw {yaw}: touchdown goal differs by {d}");
        // The upstream frames see the turn: what the heading frame removes.
        let d = max_diff(
            &features(StateLayout::BoltUpstream, &s),
            &features(StateLayout::BoltUpstream, &t),
        );
        assert!(d > 0.05, "yaw {yaw}: upstream features moved by only {d}");
        let d = max_diff(
            &goal(GoalBlock::NextTouchdown, &s),
            &goal(GoalBlock::NextTouchdown, &t),
        );
        assert!(
            d > 0.02,
            "yaw {yaw}: world-axes touchdown moved by only {d}"
        );
    }
}

#[test]
fn the_heading_features_keep_tilt_and_the_time_to_touchdown() {
    let s = state();
    let f = features(StateLayout::BoltHeading, &s);
    // Tilt quaternion: unit, w >= 0, and its roll/pitch those of the base.
    let tilt = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(f[4], f[1], f[2], f[3]));
    let (roll, pitch, yaw) = tilt.euler_angles();
    assert!((roll - 0.06).abs() < 1e-12 && (pitch + 0.11).abs() < 1e-12);
    assert!(yaw.abs() < 1e-12, "the tilt has no yaw: {yaw}");
    assert!(f[4] >= 0.0);
    // Height and joints as in the upstream layout; the last two are the planned contacts.
    let u = features(StateLayout::BoltUpstream, &s);
    assert_eq!(f[0], u[0]);
    assert_eq!(f[5..23], u[5..23]);
    assert_eq!(
        f[29..31],
        [1.0, 0.0],
        "FL stands (lifts off next), FR swings"
    );
    // Feet in the heading frame: the same length and height as in world axes.
    for k in 0..2 {
        let (h, w) = (&f[23 + 3 * k..26 + 3 * k], &u[23 + 3 * k..26 + 3 * k]);
        let n = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((n(h) - n(w)).abs() < 1e-12 && (h[2] - w[2]).abs() < 1e-12);
    }
    let g = goal(GoalBlock::NextTouchdownHeading, &s);
    assert_eq!(g.len(), 4);
    assert_eq!(g[3], 0.05, "the earliest touchdown is foot FR's");
}
