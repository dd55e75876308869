//! What goal blocks are computed from: the expert's published plan and the command.

use nalgebra::{UnitQuaternion, Vector3};

/// A planned contact switch of one foot.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FootSwitch {
    /// Whether the foot is in contact after the switch.
    pub in_contact_after: bool,
    /// Target foot position in the base frame (touchdown foothold), zeros for a lift-off.
    pub target_base: [f64; 3],
    /// Time until the switch, seconds (>= 0).
    pub time_to_switch: f64,
}

/// Everything the goal blocks read at one instant.
#[derive(Debug, Clone, Copy)]
pub struct GoalInputs<'a> {
    /// `switches[foot][k]`: the k-th next switch of each foot.
    pub switches: &'a [Vec<FootSwitch>],
    /// Commanded (vx, vy, yaw rate).
    pub command: [f64; 3],
    /// Index of the active gait among the experiment's gaits.
    pub gait_index: usize,
    /// Number of gaits of the experiment (one-hot width).
    pub n_gaits: usize,
    /// Gait phase in [0, 1).
    pub phase: f64,
    /// Base orientation (base to world), to express base-frame targets in world axes.
    pub base_orientation: UnitQuaternion<f64>,
}

/// Whether the plan has a foot on the ground now: its next switch is a lift-off. `None` when
/// the plan publishes no switch for it. This is reactive_planners' `contact_phase`: 1 for the
/// stance foot, 0 for the swing foot, 0 for both in flight.
pub fn planned_contact(switches: &[FootSwitch]) -> Option<bool> {
    switches.first().map(|s| !s.in_contact_after)
}

/// The earliest upcoming touchdown over all feet (ties: the lower foot index), as
/// (foot, switch); `None` when no foot's published switches hold a touchdown.
pub fn next_touchdown(switches: &[Vec<FootSwitch>]) -> Option<(usize, &FootSwitch)> {
    let mut best: Option<(usize, &FootSwitch)> = None;
    for (foot, plan) in switches.iter().enumerate() {
        if let Some(s) = plan.iter().find(|s| s.in_contact_after) {
            if best.is_none_or(|(_, b)| s.time_to_switch < b.time_to_switch) {
                best = Some((foot, s));
            }
        }
    }
    best
}

/// `target_base` rotated into world axes (still relative to the base origin).
pub fn target_world_aligned(s: &FootSwitch, base_orientation: &UnitQuaternion<f64>) -> [f64; 3] {
    let w = base_orientation * Vector3::from(s.target_base);
    [w.x, w.y, w.z]
}
