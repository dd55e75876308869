//! The native backend does not create energy: a passive Go2 dropped from 10 cm (no joint
//! torques, so only gravity, ground contacts and joint stops act) never has more mechanical
//! energy than it started with, and a foot that is not in contact carries no force.

use std::path::Path;
use std::sync::Arc;

use gaitlab::robot::{center_of_mass, crba, RobotData, RobotDescription};
use gaitlab::sim::{Backend, SimOptions, Simulator};
use nalgebra::DVector;

const G: f64 = 9.81;

fn go2() -> Arc<RobotDescription> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join("go2");
    Arc::new(RobotDescription::load(&dir).expect("robot loads"))
}

/// Kinetic ½ vᵀ M(q) v plus potential m g z_com, J.
fn energy(
    desc: &RobotDescription,
    data: &mut RobotData,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> f64 {
    let m = crba(&desc.model, data, q).clone();
    let kinetic = 0.5 * v.dot(&(&m * v));
    let z = center_of_mass(&desc.model, data, q).z;
    kinetic + desc.model.total_mass() * G * z
}

#[test]
fn a_passive_drop_never_gains_energy_and_only_touching_feet_carry_force() {
    let desc = go2();
    let opts = SimOptions {
        backend: Backend::Native,
        ..SimOptions::default()
    };
    let mut sim = Simulator::new(desc.clone(), opts).unwrap();
    let mut q = desc.nominal_q();
    let drop = 0.10;
    q[2] += drop;
    sim.set_state(&q, &DVector::zeros(desc.model.nv())).unwrap();
    let mut data = RobotData::new(&desc.model);
    let e0 = energy(&desc, &mut data, &q, &DVector::zeros(desc.model.nv()));
    // The scale of the test: the potential energy the drop releases (about 15 J for Go2).
    let released = desc.model.total_mass() * G * drop;
    let zero = vec![0.0; desc.model.n_joints()];
    let (mut peak_gain, mut landed_at, mut lowest) = (f64::MIN, None, e0);
    for k in 1..=2000 {
        sim.step(&zero).unwrap();
        let s = sim.state();
        let e = energy(&desc, &mut data, &s.q, &s.v);
        peak_gain = peak_gain.max(e - e0);
        lowest = lowest.min(e);
        for (foot, (&touching, &force)) in s.contact.iter().zip(&s.contact_force).enumerate() {
            assert!(
                force >= 0.0,
                "foot {foot}: negative normal force {force} N at step {k}"
            );
            if !touching {
                assert_eq!(
                    force, 0.0,
                    "foot {foot} has {force} N without contact at step {k}"
                );
            }
        }
        if landed_at.is_none() && s.contact.iter().any(|c| *c) {
            landed_at = Some(k);
        }
        // Energy may only go down between steps, up to the rounding of the energy itself.
        assert!(
            e <= e0 + 1e-6 * released,
            "step {k}: energy {e} J above the start's {e0} J by {} J",
            e - e0
        );
    }
    let landed_at = landed_at.expect("the robot lands within 2 s");
    // Free fall from 10 cm takes sqrt(2 h / g) = 143 ms (the feet are 1 mm above the ground less).
    assert!(
        (130..=150).contains(&landed_at),
        "first contact after {landed_at} steps"
    );
    // Landing and the collapse onto the joint stops dissipate most of what the drop released.
    assert!(
        e0 - lowest > 0.5 * released,
        "only {} J of {released} J dissipated",
        e0 - lowest
    );
    eprintln!(
        "energy: start {e0:.4} J, largest gain {peak_gain:.3e} J, dissipated {:.3} J of {released:.3} J, landed at step {landed_at}",
        e0 - lowest
    );
}
