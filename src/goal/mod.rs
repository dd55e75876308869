//! Goal representations as composable feature blocks (`contact`, `velocity`, `gait`, `phase`,
//! `next_touchdown`, `next_touchdown_heading`).
//!
//! A policy's goal is a list of blocks; the paper's four policies are presets ([`preset`]).
//! The dataset stores every block's columns so one dataset serves every representation.

mod block;
mod features;
mod heading;
mod inputs;
mod spec;

pub use block::{Feature, FeatureScaling, GoalBlock, NEXT_TOUCHDOWN_SWITCHES};
pub use features::{block_width, write_blocks};
pub use heading::{heading_rotation, tilt_quaternion, to_heading};
pub use inputs::{next_touchdown, planned_contact, target_world_aligned, FootSwitch, GoalInputs};
pub use spec::{preset, GoalPreset, GoalSpec};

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
    /// The next-touchdown block found no touchdown among the published switches.
    #[error("next-touchdown goal: no foot has a touchdown among its {have} published switches")]
    NoTouchdown {
        /// Switches per foot available.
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
            base_orientation: nalgebra::UnitQuaternion::identity(),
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

    #[test]
    fn phase_cycle_is_continuous_through_the_cycle_wrap() {
        let block = GoalBlock::PhaseCycle;
        assert_eq!(GoalBlock::parse("phase_cycle", 1), Some(block));
        let names: Vec<String> = block
            .features(&[], &[])
            .into_iter()
            .map(|f| f.name)
            .collect();
        assert_eq!(names, ["goal_phase_sin", "goal_phase_cos"]);
        assert!(block
            .features(&[], &[])
            .iter()
            .all(|f| f.scaling == FeatureScaling::Raw));
        let at = |phase: f64| -> [f64; 3] {
            let switches: Vec<Vec<FootSwitch>> = Vec::new();
            let inputs = GoalInputs {
                switches: &switches,
                command: [0.0; 3],
                gait_index: 0,
                n_gaits: 1,
                phase,
                base_orientation: nalgebra::UnitQuaternion::identity(),
            };
            let mut out = [0.0; 3];
            let end = write_blocks(&[GoalBlock::Phase, block], &inputs, &mut out, 0).unwrap();
            assert_eq!(end, 3);
            out
        };
        // One control tick (1 ms of a 0.5 s cycle) either side of the wrap: the raw phase
        // jumps by almost 1, the circle moves by 2π · 0.004 at most.
        let (before, after) = (at(1.0 - 0.002), at(0.0 + 0.002));
        assert!(before[0] - after[0] > 0.99);
        let step = ((before[1] - after[1]).powi(2) + (before[2] - after[2]).powi(2)).sqrt();
        assert!(
            step < std::f64::consts::TAU * 0.004 + 1e-12,
            "{before:?} {after:?}"
        );
        // The circle still tells every phase apart: a quarter cycle is a right angle.
        assert!((at(0.25)[1] - 1.0).abs() < 1e-12 && at(0.25)[2].abs() < 1e-12);
        assert!((at(0.0)[2] - 1.0).abs() < 1e-12 && at(0.0)[1].abs() < 1e-12);
    }

    #[test]
    fn next_touchdown_is_the_earliest_touchdown_of_any_foot_in_world_axes() {
        let lift = |t: f64| FootSwitch {
            in_contact_after: false,
            target_base: [0.0; 3],
            time_to_switch: t,
        };
        let land = |x: f64, t: f64| FootSwitch {
            in_contact_after: true,
            target_base: [x, 0.1, -0.3],
            time_to_switch: t,
        };
        // Foot 0 in stance (lifts off, lands later); foot 1 swinging, lands first.
        let switches = vec![
            vec![lift(0.05), land(0.5, 0.3)],
            vec![land(0.2, 0.12), lift(0.2)],
        ];
        let yaw90 =
            nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let inputs = GoalInputs {
            switches: &switches,
            command: [0.0; 3],
            gait_index: 0,
            n_gaits: 1,
            phase: 0.0,
            base_orientation: yaw90,
        };
        let gaits = vec!["walk".to_string()];
        let feet = vec!["FL".to_string(), "FR".to_string()];
        let block = GoalBlock::NextTouchdown;
        let names: Vec<String> = block
            .features(&feet, &gaits)
            .into_iter()
            .map(|f| f.name)
            .collect();
        assert_eq!(
            names,
            [
                "goal_next_touchdown_w_x",
                "goal_next_touchdown_w_y",
                "goal_next_touchdown_w_z",
                "goal_next_touchdown_time"
            ]
        );
        assert_eq!(block_width(&block, 2, 1), 4);
        assert_eq!(GoalBlock::switches_read(&[block]), NEXT_TOUCHDOWN_SWITCHES);
        assert_eq!(GoalBlock::parse("next_touchdown", 1), Some(block));
        // Written after a phase block, at its offset; base x maps to world y under +90° yaw.
        let mut out = [9.0; 5];
        let end = write_blocks(&[GoalBlock::Phase, block], &inputs, &mut out, 0).unwrap();
        assert_eq!(end, 5);
        let want = [0.0, -0.1, 0.2, -0.3, 0.12];
        for (o, w) in out.iter().zip(want) {
            assert!((o - w).abs() < 1e-12, "{out:?}");
        }
        assert_eq!(next_touchdown(&switches).unwrap().0, 1);
        assert_eq!(planned_contact(&switches[0]), Some(true));
        assert_eq!(planned_contact(&switches[1]), Some(false));
        assert_eq!(planned_contact(&[]), None);

        // A touchdown already due is clamped to time 0; ties go to the lower foot.
        let mut due = switches.clone();
        due[1][0].time_to_switch = -0.01;
        due[0] = vec![land(0.4, -0.01)];
        let inputs = GoalInputs {
            switches: &due,
            ..inputs
        };
        write_blocks(&[block], &inputs, &mut out, 0).unwrap();
        assert_eq!(out[3], 0.0);
        assert!((out[1] - 0.4).abs() < 1e-12, "foot 0's target: {out:?}");

        // No touchdown among the published switches (every foot only lifts off): an error.
        let stance = vec![vec![lift(0.1)], vec![lift(0.2)]];
        let inputs = GoalInputs {
            switches: &stance,
            ..inputs
        };
        assert!(matches!(
            write_blocks(&[block], &inputs, &mut out, 0),
            Err(GoalError::NoTouchdown { have: 1 })
        ));
    }
}
