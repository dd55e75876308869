//! The Bolt DCM expert seen through the collection-facing [`Expert`] trait.

use serde_json::json;

use crate::expert::{Expert, ExpertSnapshot};
use crate::goal::FootSwitch;
use crate::sim::RobotState;

use super::controller::BipedDcmExpert;
use super::gait::BipedGait;

impl Expert for BipedDcmExpert {
    fn set_command(&mut self, command: [f64; 3]) {
        BipedDcmExpert::set_command(self, command[0], command[1], command[2]);
    }

    fn request_gait(&mut self, t: f64, gait: &str) -> Result<(), String> {
        let g = BipedGait::parse(gait)
            .ok_or_else(|| format!("unknown biped gait `{gait}` (known: walk, run)"))?;
        BipedDcmExpert::request_gait(self, t, g);
        Ok(())
    }

    fn goal_switches(&self, state: &RobotState, k: usize, out: &mut Vec<Vec<FootSwitch>>) {
        self.switches_at(state, k, out);
    }

    fn gait_phase(&self, _t: f64) -> (&str, f64) {
        (self.gait().as_str(), self.phase())
    }

    fn stats(&self) -> serde_json::Value {
        let s = self.solve_stats();
        json!({
            "stepper_solves": s.solves,
            "stepper_failures": s.failures,
            "stepper_median_us": s.median_ms * 1e3,
            "stepper_p99_us": s.p99_ms * 1e3,
            "steps": self.steps_taken(),
        })
    }

    fn snapshot(&self) -> ExpertSnapshot {
        ExpertSnapshot::Biped(Box::new(BipedDcmExpert::snapshot(self)))
    }

    fn restore(&mut self, snapshot: &ExpertSnapshot) -> Result<(), String> {
        match snapshot {
            ExpertSnapshot::Biped(s) => {
                BipedDcmExpert::restore(self, s);
                Ok(())
            }
            other => Err(format!(
                "the biped expert cannot restart from a {} snapshot",
                other.kind()
            )),
        }
    }

    /// The stance foot, not the contact flags: the flags flicker at touchdown, and the stepper
    /// treats the stance foot as fixed from the switch on.
    fn restart_contacts(&self, _state: &RobotState) -> Vec<bool> {
        self.active_contacts().to_vec()
    }
}
