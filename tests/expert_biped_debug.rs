use std::path::Path;
use std::sync::Arc;

use gaitlab::expert::biped::{BipedDcmExpert, BipedExpertOptions, BipedGait, GaitCommand};
use gaitlab::robot::RobotDescription;
use gaitlab::sim::{Controller, SimOptions, Simulator};

#[test]
fn debug_trace() {
    let desc = Arc::new(RobotDescription::load(Path::new("robots/bolt")).unwrap());
    let mut sim = Simulator::new(desc.clone(), SimOptions::default()).unwrap();
    sim.set_state(&desc.nominal_q(), &nalgebra::DVector::zeros(desc.model.nv())).unwrap();
    let vx: f64 = std::env::var("VX").ok().and_then(|s| s.parse().ok()).unwrap_or(0.0);
    let mut ex = BipedDcmExpert::new(&desc, BipedExpertOptions::default(), vec![GaitCommand { t: 0.0, gait: BipedGait::Walk, vx, vy: 0.0 }]).unwrap();
    ex.reset(sim.state());
    let mut cmd = vec![0.0; 6];
    let mut x1 = 0.0;
    for k in 0..3000 {
        let s = sim.state().clone();
        ex.act(&s, &mut cmd).unwrap();
        if k % 100 == 0 {
            let rpy = s.base_rpy();
            let p = ex.plan().unwrap();
            println!("t {:.3} st {} z {:.3} rp {:+.2} {:+.2} base {:+.3} {:+.3} v {:+.2} {:+.2} | step {:+.3} {:+.3} T {:.3} sl {:.2e} | fL {:+.3} {:+.3} {:.3} {} fR {:+.3} {:+.3} {:.3} {} | tau {:+.2} {:+.2} {:+.2} {:+.2} {:+.2} {:+.2}",
                s.t, ex.stance(), s.q[2], rpy.x, rpy.y, s.q[0], s.q[1], s.base_linear_velocity_world().x, s.base_linear_velocity_world().y,
                p.step.x, p.step.y, p.duration, p.slack.iter().map(|x| x.abs()).fold(0.0, f64::max),
                s.foot_pos[0].x, s.foot_pos[0].y, s.foot_pos[0].z, s.contact[0] as u8, s.foot_pos[1].x, s.foot_pos[1].y, s.foot_pos[1].z, s.contact[1] as u8,
                cmd[0], cmd[1], cmd[2], cmd[3], cmd[4], cmd[5]);
        }
        sim.step(&cmd).unwrap();
        if k == 1000 { x1 = sim.state().q[0]; }
        let st = sim.state();
        if st.q[2] < 0.12 || !st.is_finite() { println!("fell at {}", st.t); break; }
    }
    println!("mean vx after 1 s: {}", (sim.state().q[0] - x1) / (sim.state().t - 1.0));
}
