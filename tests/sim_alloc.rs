//! A native physics step allocates nothing once the simulator has warmed up (the contact and
//! push buffers keep their high-water mark). A counting global allocator watches this test binary.

use std::path::Path;
use std::sync::Arc;

use gaitlab::robot::RobotDescription;
use gaitlab::sim::{Actuation, Backend, Push, SimOptions, Simulator};

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{allocations, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_native_step_does_not_allocate() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/go2");
    let desc = Arc::new(RobotDescription::load(&dir).unwrap());
    let opts = SimOptions {
        backend: Backend::Native,
        actuation: Actuation::Pd {
            kp: desc.kp.clone(),
            kd: desc.kd.clone(),
        },
        ..SimOptions::default()
    };
    let mut sim = Simulator::new(desc.clone(), opts).unwrap();
    // Both pushes fall in the measured second: `set_pushes` sizes the force buffer up front.
    let push = |start: f64| Push {
        link: desc.model.links()[0].name.clone(),
        start,
        duration: 0.1,
        force: [20.0, 0.0, 0.0],
    };
    sim.set_pushes(vec![push(1.2), push(1.6)]).unwrap();
    let target = desc.nominal_joints.clone();
    for _ in 0..1000 {
        sim.step(&target).unwrap();
    }
    let before = allocations();
    for _ in 0..1000 {
        sim.step(&target).unwrap();
    }
    let after = allocations();
    assert!(
        sim.state().contact.iter().all(|c| *c),
        "standing on four feet"
    );
    assert_eq!(after - before, 0, "allocations in 1000 native steps");
}
