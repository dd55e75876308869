//! `inspect` JSON and user configurations for `gaitlab robot inspect`.

use std::path::PathBuf;

use gaitlab::robot::{
    configuration_from_values, forward_kinematics, inspect, RobotDescription, RobotError,
};

fn desc(name: &str) -> RobotDescription {
    RobotDescription::load(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("robots")
            .join(name),
    )
    .unwrap()
}

#[test]
fn inspect_reports_masses_frames_feet_and_jacobians() {
    let d = desc("go2");
    let joints: Vec<f64> = (0..12).map(|j| 0.1 * j as f64 - 0.5).collect();
    let q = configuration_from_values(&d, &joints).unwrap();
    assert_eq!(q.rows(0, 7), d.q0.rows(0, 7));
    assert_eq!(q.rows(7, 12).as_slice(), joints.as_slice());
    let report = inspect(&d, &q).unwrap();
    assert_eq!(report["name"], "go2");
    assert_eq!(report["nq"], 19);
    assert!((report["total_mass"].as_f64().unwrap() - 15.017).abs() < 1e-12);
    assert_eq!(report["bodies"].as_array().unwrap().len(), 13);
    assert_eq!(
        report["frames"].as_array().unwrap().len(),
        d.model.frames().len()
    );
    assert_eq!(report["joints"][2]["name"], "FL_calf_joint");
    let mut data = d.model.new_data();
    forward_kinematics(&d.model, &mut data, &q);
    let feet = report["feet"].as_array().unwrap();
    assert_eq!(feet.len(), 4);
    for (foot, &f) in feet.iter().zip(&d.foot_frames) {
        let p: Vec<f64> = foot["position"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(p.as_slice(), data.frame_position(f).as_slice());
        let jac = foot["jacobian_local_world_aligned"].as_array().unwrap();
        assert_eq!((jac.len(), jac[0].as_array().unwrap().len()), (6, 18));
    }
    assert_eq!(report["mass_matrix"].as_array().unwrap().len(), 18);
    // Supporting the weight: the base's vertical generalised gravity force is m g at identity orientation.
    assert!((report["gravity_torques"][2].as_f64().unwrap() - 15.017 * 9.81).abs() < 1e-9);
}

#[test]
fn configurations_from_values_accept_full_q_or_joints_and_reject_the_rest() {
    let d = desc("bolt");
    let mut full: Vec<f64> = d.q0.iter().copied().collect();
    full[6] = 2.0; // unnormalised quaternion
    let q = configuration_from_values(&d, &full).unwrap();
    assert!((q[6] - 1.0).abs() < 1e-15);
    assert!(matches!(
        configuration_from_values(&d, &[0.0; 5]),
        Err(RobotError::Configuration { .. })
    ));
    let msg = configuration_from_values(&d, &[0.0; 5])
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("13") && msg.contains("6") && msg.contains("5 values"),
        "{msg}"
    );
    assert!(configuration_from_values(&d, &[f64::NAN; 6]).is_err());
    let mut zero_quat = full.clone();
    zero_quat[3..7].copy_from_slice(&[0.0; 4]);
    assert!(configuration_from_values(&d, &zero_quat).is_err());
    assert!(inspect(&d, &nalgebra::DVector::zeros(3)).is_err());
}
