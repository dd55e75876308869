//! What a restarted expert is handed over (paper Algorithm 1): data collection restarts an
//! expert from states of its nominal rollout, and the restarted expert must continue as the
//! nominal one would have from that state.

use super::biped::StepState;

/// An expert's internal state at a restart point, as [`super::Expert::snapshot`] takes it.
#[derive(Debug, Clone)]
pub enum ExpertSnapshot {
    /// Nothing to hand over: a fresh expert reconstructs the state, which holds only at the
    /// start of a gait cycle (the Go2 MPC, whose scheduler starts a gait at phase 0 and whose
    /// plan is rebuilt from the measured state at every replan).
    CycleStart,
    /// The Bolt stepper's phase machine (stance foot, time in step, command and ramp, DCM
    /// velocity integrator, heading reference, swings, pending gait requests).
    Biped(Box<StepState>),
}

impl ExpertSnapshot {
    /// Whether the snapshot restarts the expert at any tick, not only at gait-cycle starts.
    pub fn restarts_anywhere(&self) -> bool {
        match self {
            ExpertSnapshot::CycleStart => false,
            ExpertSnapshot::Biped(_) => true,
        }
    }

    /// A short name for error messages.
    pub fn kind(&self) -> &'static str {
        match self {
            ExpertSnapshot::CycleStart => "cycle start",
            ExpertSnapshot::Biped(_) => "biped stepper state",
        }
    }
}
