//! Bolt's DCM expert in the simulator: walking forward, running, and the published plan.

use std::path::Path;
use std::sync::Arc;

use gaitlab::expert::biped::{run_expert_episode, BipedExpertOptions, BipedGait, GaitCommand};
use gaitlab::robot::RobotDescription;

fn bolt() -> Arc<RobotDescription> {
    Arc::new(RobotDescription::load(Path::new("robots/bolt")).expect("bolt description"))
}

#[test]
fn debug_walk() {
    let desc = bolt();
    for vx in [0.0, 0.3] {
        let sched = vec![GaitCommand { t: 0.0, gait: BipedGait::Walk, vx, vy: 0.0 }];
        let out = run_expert_episode(&desc, &BipedExpertOptions::default(), sched, 3.0).unwrap();
        println!("vx {vx}: survived {} {:?} {:?} mean v {:?} z {:?}", out.survived_s, out.termination, out.message, out.mean_velocity, out.base_height);
    }
}
