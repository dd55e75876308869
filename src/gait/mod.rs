//! Gaits and contact schedules, with switching at any time.
//!
//! A [`Gait`] is a periodic contact pattern (period, stance fraction, per-foot phase offsets,
//! swing height). An [`AnchoredGait`] pins a gait's phase to absolute time; a [`GaitScheduler`]
//! chains anchored gaits into one timeline and switches gait at any requested time without a
//! discontinuity in the contact state (see [`scheduler`] for the rule). Both implement
//! [`ContactTimeline`], from which [`horizon_schedule`] and [`next_switches`] derive the MPC's
//! knot schedule and the next contact switches per foot.

#[allow(clippy::module_inception)]
pub mod gait;
pub mod schedule;
pub mod scheduler;

pub use gait::{Gait, GaitError, GaitEvent};
pub use schedule::{
    horizon_schedule, next_switches, AnchoredGait, ContactMode, ContactSwitch, ContactTimeline,
    HorizonSchedule,
};
pub use scheduler::GaitScheduler;
