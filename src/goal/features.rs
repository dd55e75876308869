//! Writing goal blocks into a feature vector, allocation-free (used per control tick).

use super::block::GoalBlock;
use super::heading::to_heading;
use super::inputs::{next_touchdown, target_world_aligned, GoalInputs};
use super::GoalError;

/// Width of a block for `n_feet` feet and `n_gaits` gaits.
pub fn block_width(block: &GoalBlock, n_feet: usize, n_gaits: usize) -> usize {
    match block {
        GoalBlock::Contact { horizon } => horizon * n_feet * 5,
        GoalBlock::Velocity => 3,
        GoalBlock::Gait => n_gaits,
        GoalBlock::Phase => 1,
        GoalBlock::PhaseCycle => 2,
        GoalBlock::NextTouchdown | GoalBlock::NextTouchdownHeading => 4,
    }
}

/// Appends the features of `blocks` to `out` starting at `offset`; returns the end offset.
pub fn write_blocks(
    blocks: &[GoalBlock],
    inputs: &GoalInputs<'_>,
    out: &mut [f64],
    mut offset: usize,
) -> Result<usize, GoalError> {
    for block in blocks {
        let width = block_width(block, inputs.switches.len(), inputs.n_gaits);
        if offset + width > out.len() {
            return Err(GoalError::BufferTooSmall {
                need: offset + width,
                have: out.len(),
            });
        }
        let dst = &mut out[offset..offset + width];
        match block {
            GoalBlock::Contact { horizon } => {
                let mut i = 0;
                for k in 0..*horizon {
                    for foot in inputs.switches {
                        let s = foot.get(k).ok_or(GoalError::MissingSwitch {
                            k,
                            have: foot.len(),
                        })?;
                        dst[i] = if s.in_contact_after { 1.0 } else { 0.0 };
                        dst[i + 1..i + 4].copy_from_slice(&s.target_base);
                        dst[i + 4] = s.time_to_switch.max(0.0);
                        i += 5;
                    }
                }
            }
            GoalBlock::Velocity => dst.copy_from_slice(&inputs.command),
            GoalBlock::Gait => {
                if inputs.gait_index >= inputs.n_gaits {
                    return Err(GoalError::GaitIndex {
                        index: inputs.gait_index,
                        n: inputs.n_gaits,
                    });
                }
                dst.fill(0.0);
                dst[inputs.gait_index] = 1.0;
            }
            GoalBlock::Phase => dst[0] = inputs.phase,
            GoalBlock::PhaseCycle => {
                let (s, c) = (std::f64::consts::TAU * inputs.phase).sin_cos();
                dst[0] = s;
                dst[1] = c;
            }
            GoalBlock::NextTouchdown | GoalBlock::NextTouchdownHeading => {
                let (_, s) = next_touchdown(inputs.switches).ok_or(GoalError::NoTouchdown {
                    have: inputs.switches.iter().map(Vec::len).max().unwrap_or(0),
                })?;
                let w = target_world_aligned(s, &inputs.base_orientation);
                if *block == GoalBlock::NextTouchdownHeading {
                    let h = to_heading(&inputs.base_orientation, &w.into());
                    dst[..3].copy_from_slice(&h);
                } else {
                    dst[..3].copy_from_slice(&w);
                }
                dst[3] = s.time_to_switch.max(0.0);
            }
        }
        offset += width;
    }
    Ok(offset)
}
