//! Goal representations as composable feature blocks (`contact`, `velocity`, `gait`, `phase`).
//!
//! A policy's goal is a list of blocks; the paper's four policies are presets ([`preset`]).
//! The dataset stores every block's columns so one dataset serves every representation.

mod block;
mod features;
mod inputs;

pub use block::{preset, Feature, FeatureScaling, GoalBlock};
pub use features::{block_width, write_blocks};
pub use inputs::{FootSwitch, GoalInputs};

/// Errors building goal features.
#[derive(Debug, thiserror::Error)]
pub enum GoalError {
    /// The output buffer cannot hold the blocks.
    #[error("goal buffer too small: need {need}, have {have}")]
    BufferTooSmall {
        /// Required length.
        need: usize,
        /// Given length.
        have: usize,
    },
    /// The plan publishes fewer switches than the block's horizon.
    #[error("contact goal asks for switch {k} but the plan has {have} per foot")]
    MissingSwitch {
        /// Switch asked for.
        k: usize,
        /// Switches available.
        have: usize,
    },
    /// Gait index out of range.
    #[error("gait index {index} out of range for {n} gaits")]
    GaitIndex {
        /// Index given.
        index: usize,
        /// Number of gaits.
        n: usize,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_have_the_paper_widths_for_go2() {
        let feet: Vec<String> = ["FL", "FR", "RL", "RR"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let gaits = vec!["trot".to_string(), "jump".to_string()];
        let width = |p: &str| -> usize {
            preset(p)
                .unwrap()
                .iter()
                .map(|b| b.features(&feet, &gaits).len())
                .sum()
        };
        // UPSTREAM: contact goal +20 for Go2; velocity goal +5 (v 3, ω... here vx, vy, yaw rate)
        assert_eq!(width("con"), 20);
        assert_eq!(width("vel_gait"), 3 + 2 + 1);
        assert_eq!(width("vel_gait_con"), 26);
        assert_eq!(width("con_gait"), 22);
        for p in ["con", "vel_gait", "vel_gait_con", "con_gait"] {
            let blocks = preset(p).unwrap();
            let n: usize = blocks.iter().map(|b| block_width(b, 4, 2)).sum();
            assert_eq!(n, width(p));
        }
    }

    #[test]
    fn blocks_are_written_in_layout_order() {
        let sw = FootSwitch {
            in_contact_after: true,
            target_base: [0.2, 0.1, -0.3],
            time_to_switch: 0.12,
        };
        let switches = vec![vec![sw; 2]; 2];
        let inputs = GoalInputs {
            switches: &switches,
            command: [0.4, 0.0, 0.1],
            gait_index: 1,
            n_gaits: 2,
            phase: 0.25,
        };
        let blocks = [
            GoalBlock::Velocity,
            GoalBlock::Gait,
            GoalBlock::Phase,
            GoalBlock::Contact { horizon: 2 },
        ];
        let mut out = vec![0.0; 3 + 2 + 1 + 20];
        let end = write_blocks(&blocks, &inputs, &mut out, 0).unwrap();
        assert_eq!(end, out.len());
        assert_eq!(&out[..6], &[0.4, 0.0, 0.1, 0.0, 1.0, 0.25]);
        assert_eq!(&out[6..11], &[1.0, 0.2, 0.1, -0.3, 0.12]);
        let mut small = vec![0.0; 4];
        assert!(write_blocks(&blocks, &inputs, &mut small, 0).is_err());
    }
}
