use std::path::Path;
use std::sync::Arc;

use gaitlab::expert::biped::{run_grid, BipedExpertOptions, BipedGait};
use gaitlab::robot::RobotDescription;

#[test]
fn debug_grid() {
    let desc = Arc::new(RobotDescription::load(Path::new("robots/bolt")).unwrap());
    let vxs: Vec<f64> = std::env::var("VXS").unwrap_or("0.0".into()).split(',').map(|s| s.parse().unwrap()).collect();
    let secs: f64 = std::env::var("SECS").ok().and_then(|s| s.parse().ok()).unwrap_or(5.0);
    let gait = if std::env::var("RUN").is_ok() { BipedGait::Run } else { BipedGait::Walk };
    let rows = run_grid(&desc, &BipedExpertOptions::default(), &[gait], &vxs, secs).unwrap();
    for r in rows {
        println!("vx {:+.2} survived {:.2} mean {:+.3} err {:.3} {:?}", r.vx, r.survived_s, r.mean_vx, r.velocity_error, r.termination);
    }
}
