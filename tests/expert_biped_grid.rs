//! The expert's command grid (23 commands over vx ∈ [−1.0, 1.2], 10 s, walk and run). Slow:
//! `cargo test --release --test expert_biped_grid -- --ignored --nocapture` prints the table.

use std::path::Path;
use std::sync::Arc;

use gaitlab::expert::biped::{grid_commands, run_grid, BipedExpertOptions, BipedGait};
use gaitlab::robot::RobotDescription;

#[test]
#[ignore = "minutes of simulation; run by hand for the table"]
fn grid_walk_and_run_23_commands_10_s() {
    let desc = Arc::new(RobotDescription::load(Path::new("robots/bolt")).unwrap());
    let commands = grid_commands(-1.0, 1.2, 23);
    let rows = run_grid(
        &desc,
        &BipedExpertOptions::default(),
        &[BipedGait::Walk, BipedGait::Run],
        &commands,
        10.0,
    )
    .unwrap();
    println!("| gait | vx | survived s | mean vx | |error| | end |");
    println!("|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {:+.1} | {:.2} | {:+.3} | {:.3} | {} |",
            r.gait.as_str(),
            r.vx,
            r.survived_s,
            r.mean_vx,
            r.velocity_error,
            r.termination.as_deref().unwrap_or("-")
        );
    }
    for gait in [BipedGait::Walk, BipedGait::Run] {
        let g: Vec<_> = rows.iter().filter(|r| r.gait == gait).collect();
        let rate = g.iter().filter(|r| r.survived).count() as f64 / g.len() as f64;
        let err = g.iter().map(|r| r.velocity_error).sum::<f64>() / g.len() as f64;
        println!(
            "{}: survival {:.0} %, mean |velocity error| {:.3} m/s",
            gait.as_str(),
            100.0 * rate,
            err
        );
    }
    let walk = rows
        .iter()
        .filter(|r| r.gait == BipedGait::Walk && r.survived)
        .count();
    assert!(walk >= 12, "walking survived {walk} of 23");
}
