//! A native physics step allocates nothing once the simulator has warmed up (the contact and
//! push buffers keep their high-water mark). A counting global allocator watches this test binary.

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use gaitlab::robot::RobotDescription;
use gaitlab::sim::{Actuation, Backend, Push, SimOptions, Simulator};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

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
    // A push in each second: the first sizes the force buffer, the second is measured.
    let push = |start: f64| Push {
        link: desc.model.links()[0].name.clone(),
        start,
        duration: 0.1,
        force: [20.0, 0.0, 0.0],
    };
    sim.set_pushes(vec![push(0.5), push(1.5)]).unwrap();
    let target = desc.nominal_joints.clone();
    for _ in 0..1000 {
        sim.step(&target).unwrap();
    }
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for _ in 0..1000 {
        sim.step(&target).unwrap();
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert!(
        sim.state().contact.iter().all(|c| *c),
        "standing on four feet"
    );
    assert_eq!(after - before, 0, "allocations in 1000 native steps");
}
