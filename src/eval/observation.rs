//! The policy's observation built online from the simulator state and the contact planner,
//! in exactly the column order the train stage reads from the dataset:
//! `DatasetSchema::policy_state_features()` followed by the goal blocks' features.

use crate::dataset::SampleState;

/// Width of the state part for `n_joints` joints and `n_feet` feet.
pub fn state_width(n_joints: usize, n_feet: usize) -> usize {
    3 + n_joints + 3 + 3 + n_joints + 3 * n_feet
}

/// Writes gravity in base, joint angles, base linear and angular velocity in base, joint rates
/// and feet in base (the order of `policy_state_features`) into `out`.
pub fn write_state_features(s: &SampleState, out: &mut [f64]) {
    let mut i = 0;
    let mut put = |x: f64| {
        out[i] = x;
        i += 1;
    };
    s.gravity_b.iter().for_each(|&x| put(x));
    s.q.iter().for_each(|&x| put(x));
    s.base_lin_vel_b.iter().for_each(|&x| put(x));
    s.base_ang_vel_b.iter().for_each(|&x| put(x));
    s.dq.iter().for_each(|&x| put(x));
    for f in &s.feet_b {
        f.iter().for_each(|&x| put(x));
    }
}
