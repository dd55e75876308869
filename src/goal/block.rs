//! The goal feature blocks a policy can be conditioned on, and their column layout.

use serde::{Deserialize, Serialize};

/// One block of goal features.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalBlock {
    /// The next `horizon` contact switches of every foot: mode after the switch (0/1), target
    /// foot position in the base frame (zeros when the foot breaks contact), time to the switch.
    Contact {
        /// Number of switches per foot.
        horizon: usize,
    },
    /// Commanded base velocity (vx, vy, yaw rate).
    Velocity,
    /// Gait id as a one-hot vector over the experiment's gaits.
    Gait,
    /// Phase φ ∈ [0, 1) of the current gait cycle.
    Phase,
    /// The gait phase on the unit circle, (sin 2πφ, cos 2πφ): the same clock as `phase`
    /// without its jump from 1 to 0 at every cycle start.
    PhaseCycle,
    /// The biped contact goal (reactive_planners_ccbc): the earliest upcoming touchdown of any
    /// foot, its target relative to the base in world axes (3), and the time to it (1).
    NextTouchdown,
    /// [`GoalBlock::NextTouchdown`] in the base's heading frame (world axes turned by the
    /// base yaw): the same target for every heading the robot faces.
    NextTouchdownHeading,
}

/// Switches per foot the next-touchdown block reads: a foot in stance lifts off before it
/// touches down again, so its next touchdown is its second switch.
pub const NEXT_TOUCHDOWN_SWITCHES: usize = 2;

/// Whether a feature is z-scored by the policy's normaliser or passed raw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeatureScaling {
    /// Z-scored with training-split statistics.
    Normalised,
    /// Passed through (flags, one-hots, phase).
    Raw,
}

/// A named feature with its scaling.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Feature {
    /// Column name in the dataset.
    pub name: String,
    /// How the policy scales it.
    pub scaling: FeatureScaling,
}

impl GoalBlock {
    /// Block names as written in `[goals]`, in declaration order.
    pub const NAMES: &'static [&'static str] = &[
        "contact",
        "velocity",
        "gait",
        "phase",
        "phase_cycle",
        "next_touchdown",
        "next_touchdown_heading",
    ];

    /// Parses a block name as written in `[goals]` (`contact`, `velocity`, `gait`, `phase`,
    /// `phase_cycle`, `next_touchdown`, `next_touchdown_heading`).
    pub fn parse(name: &str, contact_horizon: usize) -> Option<Self> {
        match name {
            "contact" => Some(GoalBlock::Contact {
                horizon: contact_horizon,
            }),
            "velocity" => Some(GoalBlock::Velocity),
            "gait" => Some(GoalBlock::Gait),
            "phase" => Some(GoalBlock::Phase),
            "phase_cycle" => Some(GoalBlock::PhaseCycle),
            "next_touchdown" => Some(GoalBlock::NextTouchdown),
            "next_touchdown_heading" => Some(GoalBlock::NextTouchdownHeading),
            _ => None,
        }
    }

    /// Contact switches per foot that `blocks` read (0 when none reads the plan).
    pub fn switches_read(blocks: &[GoalBlock]) -> usize {
        blocks
            .iter()
            .map(|b| match b {
                GoalBlock::Contact { horizon } => *horizon,
                GoalBlock::NextTouchdown | GoalBlock::NextTouchdownHeading => {
                    NEXT_TOUCHDOWN_SWITCHES
                }
                _ => 0,
            })
            .max()
            .unwrap_or(0)
    }

    /// The block's short name.
    pub fn name(&self) -> &'static str {
        match self {
            GoalBlock::Contact { .. } => "contact",
            GoalBlock::Velocity => "velocity",
            GoalBlock::Gait => "gait",
            GoalBlock::Phase => "phase",
            GoalBlock::PhaseCycle => "phase_cycle",
            GoalBlock::NextTouchdown => "next_touchdown",
            GoalBlock::NextTouchdownHeading => "next_touchdown_heading",
        }
    }

    /// The block's features in column order, for `feet` foot names and `gaits` gait names.
    pub fn features(&self, feet: &[String], gaits: &[String]) -> Vec<Feature> {
        let norm = |name: String| Feature {
            name,
            scaling: FeatureScaling::Normalised,
        };
        let raw = |name: String| Feature {
            name,
            scaling: FeatureScaling::Raw,
        };
        match self {
            GoalBlock::Contact { horizon } => {
                let mut out = Vec::new();
                for k in 0..*horizon {
                    for foot in feet {
                        out.push(raw(format!("goal_contact{k}_{foot}_mode")));
                        for axis in ["x", "y", "z"] {
                            out.push(norm(format!("goal_contact{k}_{foot}_target_{axis}")));
                        }
                        out.push(norm(format!("goal_contact{k}_{foot}_time")));
                    }
                }
                out
            }
            GoalBlock::Velocity => ["vx", "vy", "yaw_rate"]
                .iter()
                .map(|a| raw(format!("goal_cmd_{a}")))
                .collect(),
            GoalBlock::Gait => gaits
                .iter()
                .map(|g| raw(format!("goal_gait_{g}")))
                .collect(),
            GoalBlock::Phase => vec![raw("goal_phase".to_string())],
            GoalBlock::PhaseCycle => vec![
                raw("goal_phase_sin".to_string()),
                raw("goal_phase_cos".to_string()),
            ],
            GoalBlock::NextTouchdown => {
                let mut out: Vec<Feature> = ["x", "y", "z"]
                    .iter()
                    .map(|a| norm(format!("goal_next_touchdown_w_{a}")))
                    .collect();
                out.push(norm("goal_next_touchdown_time".to_string()));
                out
            }
            GoalBlock::NextTouchdownHeading => {
                let mut out: Vec<Feature> = ["x", "y", "z"]
                    .iter()
                    .map(|a| norm(format!("goal_next_touchdown_h_{a}")))
                    .collect();
                // Its own name: a dataset may store both blocks, and column names are unique.
                out.push(norm("goal_next_touchdown_h_time".to_string()));
                out
            }
        }
    }
}
