//! What goal blocks are computed from: the expert's published plan and the command.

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
}
