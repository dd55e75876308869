//! The contact planner a policy uses in closed loop must publish exactly the plan the expert
//! publishes for the same states (the contact goal is "what the expert plans"), and run the
//! same gait clock (the phase goal).

use std::path::Path;
use std::sync::Arc;

use gaitlab::config::schema::ExpertSection;
use gaitlab::expert::quadruped::planner::{switches_from_plan, ContactPlanner};
use gaitlab::expert::{build_expert, build_planner, Expert};
use gaitlab::goal::FootSwitch;
use gaitlab::robot::RobotDescription;
use gaitlab::sim::{run_episode, Controller, EpisodeOptions, RobotState, SimOptions, Simulator};

struct Both {
    expert: Box<dyn Expert>,
    planner: ContactPlanner,
    a: Vec<Vec<FootSwitch>>,
    b: Vec<Vec<FootSwitch>>,
    compared: usize,
    worst: f64,
    gaits_seen: std::collections::BTreeSet<String>,
}

impl Controller for Both {
    fn reset(&mut self, s: &RobotState) {
        self.expert.reset(s);
    }
    fn act(&mut self, s: &RobotState, cmd: &mut [f64]) -> Result<(), String> {
        self.expert.act(s, cmd)?;
        self.planner.update(s).map_err(|e| e.to_string())?;
        self.expert.goal_switches(s, 2, &mut self.a);
        switches_from_plan(
            self.planner.plan(),
            self.planner.scheduler(),
            s,
            2,
            &mut self.b,
        );
        for (fa, fb) in self.a.iter().zip(&self.b) {
            for (x, y) in fa.iter().zip(fb) {
                assert_eq!(
                    x.in_contact_after, y.in_contact_after,
                    "mode at t = {}",
                    s.t
                );
                let d = (0..3)
                    .map(|i| (x.target_base[i] - y.target_base[i]).abs())
                    .fold((x.time_to_switch - y.time_to_switch).abs(), f64::max);
                if d > 1e-9 && self.worst <= 1e-9 {
                    eprintln!(
                        "first difference at t = {}: expert {:?} planner {:?}",
                        s.t, x, y
                    );
                }
                self.worst = self.worst.max(d);
            }
        }
        // The phase goal: collection reads the expert's clock, closed loop the planner's.
        let (ge, pe) = self.expert.gait_phase(s.t);
        let (gp, pp) = self.planner.gait_phase(s.t);
        assert_eq!(ge, gp, "gait at t = {}", s.t);
        assert_eq!(pe.to_bits(), pp.to_bits(), "phase at t = {}", s.t);
        self.gaits_seen.insert(ge.to_string());
        self.compared += 1;
        Ok(())
    }
}

#[test]
fn the_standalone_planner_publishes_the_experts_plan() {
    let desc = Arc::new(RobotDescription::load(Path::new("robots/go2")).unwrap());
    let section = ExpertSection::default();
    let cmd = [0.3, -0.1, 0.0];
    let mut expert = build_expert(&desc, &section, "trot", cmd, 2).unwrap();
    let mut planner = build_planner(&desc, &section, "trot", cmd, 2).unwrap();
    expert.request_gait(0.8, "jump").unwrap();
    planner.request_switch(
        0.8,
        gaitlab::expert::quadruped_gait_for(&section, "jump").unwrap(),
    );
    let mut both = Both {
        expert,
        planner,
        a: Vec::new(),
        b: Vec::new(),
        compared: 0,
        worst: 0.0,
        gaits_seen: Default::default(),
    };
    let mut sim = Simulator::new(desc.clone(), SimOptions::default()).unwrap();
    let out = run_episode(
        &mut sim,
        &mut both,
        &EpisodeOptions {
            seconds: 1.5,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(out.survived(), "{:?}", out.termination);
    assert_eq!(both.compared, 1500);
    assert_eq!(
        both.gaits_seen.len(),
        2,
        "the switch happened: {:?}",
        both.gaits_seen
    );
    assert!(both.worst < 1e-9, "plans differ by up to {}", both.worst);
}

/// A perturbed restart (Algorithm 1) resets the expert mid-rollout. Its command ramp must go on
/// from what the interrupted expert followed, not from rest: the recorded velocity goal is the
/// segment's command, so an expert braking to zero under it would teach the velocity-goal
/// policies to brake while the goal says "keep going" (issue 16).
#[test]
fn a_restarted_expert_resumes_the_followed_command() {
    let desc = Arc::new(RobotDescription::load(Path::new("robots/go2")).unwrap());
    let section = ExpertSection::default();
    let cmd = [0.4, -0.2, 0.0];
    let mut expert = build_expert(&desc, &section, "trot", cmd, 1).unwrap();
    let mut sim = Simulator::new(desc.clone(), SimOptions::default()).unwrap();
    sim.set_time(1.5);
    let state = sim.state().clone();
    let mut tau = vec![0.0; desc.model.n_joints()];

    // A plain reset starts from rest and ramps at 1 m/s² (the nominal rollout's start).
    expert.reset(&state);
    assert_eq!(expert.followed_command(), Some([0.0; 3]));
    expert.act(&state, &mut tau).unwrap();
    let mut next = state.clone();
    next.t += 0.1;
    expert.act(&next, &mut tau).unwrap();
    let ramped = expert.followed_command().unwrap();
    assert!((ramped[0] - 0.1).abs() < 1e-9, "{ramped:?}");

    // A restart resumes the snapshot's followed command and holds it at the command.
    expert.reset(&state);
    expert.resume_followed_command(cmd);
    expert.act(&state, &mut tau).unwrap();
    expert.act(&next, &mut tau).unwrap();
    assert_eq!(expert.followed_command(), Some(cmd));
    // The clock restarts with the expert: phase 0 at the restart time, as collection records it.
    assert_eq!(expert.gait_phase(state.t), ("trot", 0.0));
}
