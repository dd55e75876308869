//! The policy's observation built online from the simulator state and the contact planner,
//! in exactly the column order the train stage reads from the dataset:
//! `DatasetSchema::policy_state_features()` (by the robot's [`StateLayout`]) followed by the
//! goal blocks' features.

use crate::dataset::SampleState;
use crate::robot::StateLayout;

/// Width of the state part of `layout` for `n_joints` joints and `n_feet` feet.
pub fn state_width(layout: StateLayout, n_joints: usize, n_feet: usize) -> usize {
    match layout {
        StateLayout::Generic => 3 + n_joints + 3 + 3 + n_joints + 3 * n_feet,
        StateLayout::BoltUpstream | StateLayout::BoltHeading => {
            1 + 4 + n_joints + 3 + 3 + n_joints + 3 * n_feet + n_feet
        }
    }
}

/// Writes the state features of `layout` (the order of `policy_state_features`) into `out`:
/// generic = gravity in base, joint angles, base linear and angular velocity in base, joint
/// rates, feet in base; bolt_upstream = base height, base quaternion (xyzw), joint angles, base
/// twist in base, joint rates, feet − base in world axes, planned contact (0/1); bolt_heading
/// = the same with the base tilt for the quaternion and feet − base in the heading frame.
pub fn write_state_features(layout: StateLayout, s: &SampleState, out: &mut [f64]) {
    let mut i = 0;
    let mut put = |x: f64| {
        out[i] = x;
        i += 1;
    };
    match layout {
        StateLayout::Generic => {
            s.gravity_b.iter().for_each(|&x| put(x));
            s.q.iter().for_each(|&x| put(x));
            s.base_lin_vel_b.iter().for_each(|&x| put(x));
            s.base_ang_vel_b.iter().for_each(|&x| put(x));
            s.dq.iter().for_each(|&x| put(x));
            s.feet_b.iter().flatten().for_each(|&x| put(x));
        }
        StateLayout::BoltUpstream | StateLayout::BoltHeading => {
            let heading = layout == StateLayout::BoltHeading;
            put(s.base_z);
            let quat = if heading { &s.base_tilt } else { &s.base_quat };
            quat.iter().for_each(|&x| put(x));
            s.q.iter().for_each(|&x| put(x));
            s.base_lin_vel_b.iter().for_each(|&x| put(x));
            s.base_ang_vel_b.iter().for_each(|&x| put(x));
            s.dq.iter().for_each(|&x| put(x));
            let feet = if heading { &s.feet_h } else { &s.feet_w };
            feet.iter().flatten().for_each(|&x| put(x));
            s.plan_contact
                .iter()
                .for_each(|&c| put(if c { 1.0 } else { 0.0 }));
        }
    }
}
