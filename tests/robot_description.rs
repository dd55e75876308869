//! robot.toml loading: the shipped Go2 and Bolt descriptions, the nominal poses, and errors that
//! name the file and key.

use std::path::{Path, PathBuf};

use gaitlab::robot::{forward_kinematics, BaseKind, RobotDescription, RobotError};
use nalgebra::DVector;

fn robot_dir(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join(name)
}

#[test]
fn go2_description_loads_and_its_nominal_pose_puts_the_feet_on_the_ground() {
    let desc = RobotDescription::load(&robot_dir("go2")).unwrap();
    assert_eq!(desc.name, "go2");
    assert_eq!(desc.feet, ["FL_foot", "FR_foot", "RL_foot", "RR_foot"]);
    assert_eq!(desc.foot_radius, 0.022);
    assert_eq!(desc.friction, 0.7);
    assert_eq!(
        (desc.sim_dt, desc.control_dt, desc.sim_steps_per_control()),
        (0.001, 0.001, 1)
    );
    assert_eq!(desc.torque_limits, [23.7, 23.7, 45.43].repeat(4));
    assert_eq!(desc.q0.len(), 19);
    assert_eq!(desc.nominal_q(), desc.q0);
    let model = &desc.model;
    let mut data = model.new_data();
    forward_kinematics(model, &mut data, &desc.q0);
    for &f in &desc.foot_frames {
        let z = data.frame_position(f).z;
        assert!((z - desc.foot_radius).abs() < 1e-8, "foot centre at {z}");
    }
    assert_eq!(desc.termination.violation(&desc.q0), None);
}

#[test]
fn bolt_description_loads_with_the_upstream_standing_state() {
    let desc = RobotDescription::load(&robot_dir("bolt")).unwrap();
    assert_eq!(desc.feet, ["FL_FOOT", "FR_FOOT"]);
    // robot.toml's SRDF values, written as rounded decimals (not π/4, π/2).
    #[allow(clippy::approx_constant)]
    let expected = [
        0.0,
        0.0,
        0.35487417,
        0.0,
        0.0,
        0.0,
        1.0,
        -0.3,
        0.78539816,
        -1.57079633,
        0.3,
        0.78539816,
        -1.57079633,
    ];
    assert_eq!(desc.q0.as_slice(), expected);
    let mut data = desc.model.new_data();
    forward_kinematics(&desc.model, &mut data, &desc.q0);
    for &f in &desc.foot_frames {
        let z = data.frame_position(f).z;
        // Documented in robot.toml: the ankles sit 0.0301 m up, the r = 0.025 spheres 5.1 mm above ground.
        assert!((z - 0.030087).abs() < 1e-5, "ankle at {z}");
        assert!(z > desc.foot_radius);
    }
    let fixed = RobotDescription::load_with_base(&robot_dir("bolt"), BaseKind::Fixed).unwrap();
    assert_eq!(fixed.q0.as_slice(), &expected[7..]);
}

#[test]
fn termination_thresholds_follow_the_paper() {
    let desc = RobotDescription::load(&robot_dir("go2")).unwrap();
    let t = desc.termination;
    let mut q = desc.q0.clone();
    q[2] = 0.09;
    assert!(t.violation(&q).unwrap().contains("base height"));
    q[2] = 1.01;
    assert!(t.violation(&q).is_some());
    let pitched = |deg: f64, axis: usize| {
        let mut q = desc.q0.clone();
        let half = deg.to_radians() / 2.0;
        q[3 + axis] = half.sin();
        q[6] = half.cos();
        q
    };
    assert_eq!(t.violation(&pitched(29.0, 1)), None);
    assert!(t.violation(&pitched(31.0, 1)).unwrap().contains("pitch"));
    assert_eq!(t.violation(&pitched(44.0, 0)), None);
    assert!(t.violation(&pitched(46.0, 0)).unwrap().contains("roll"));
    let mut bad = desc.q0.clone();
    bad[9] = f64::NAN;
    assert!(t.violation(&bad).is_some());
    assert_eq!(t.violation(&DVector::zeros(3)), None);
}

/// Copies the Go2 description into a temp dir with `edit` applied to robot.toml.
fn edited_go2(edit: impl Fn(String) -> String) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let src = robot_dir("go2");
    std::fs::copy(src.join("go2.urdf"), dir.path().join("go2.urdf")).unwrap();
    let text = std::fs::read_to_string(src.join("robot.toml")).unwrap();
    std::fs::write(dir.path().join("robot.toml"), edit(text)).unwrap();
    dir
}

fn load_err(dir: &Path) -> RobotError {
    RobotDescription::load(dir).expect_err("must be rejected")
}

#[test]
fn bad_robot_toml_is_rejected_with_file_and_key() {
    let dir = edited_go2(|t| t.replace("friction = 0.7", "friction = 0.7\nfrcition = 1.0"));
    let msg = load_err(dir.path()).to_string();
    assert!(
        msg.contains("robot.toml") && msg.contains("frcition"),
        "{msg}"
    );

    let dir = edited_go2(|t| {
        t.replacen(
            "\"FL_hip_joint\", \"FL_thigh_joint\"",
            "\"FL_thigh_joint\", \"FL_hip_joint\"",
            1,
        )
    });
    let err = load_err(dir.path());
    assert!(
        matches!(&err, RobotError::Description { key, .. } if key == "joints"),
        "{err}"
    );

    let dir = edited_go2(|t| t.replace("\"RR_foot\"]", "\"RR_toe\"]"));
    let msg = load_err(dir.path()).to_string();
    assert!(
        msg.contains("feet.frames[3]") && msg.contains("RR_toe"),
        "{msg}"
    );

    let dir = edited_go2(|t| t.replace("kp = [40.0, 40.0, ", "kp = [40.0, "));
    let msg = load_err(dir.path()).to_string();
    assert!(
        msg.contains("gains.kp") && msg.contains("expected 12"),
        "{msg}"
    );

    let dir = edited_go2(|t| t.replace("radius = 0.022", "radius = 0.03"));
    let msg = load_err(dir.path()).to_string();
    assert!(
        msg.contains("feet.radius") && msg.contains("0.022"),
        "{msg}"
    );

    let dir = edited_go2(|t| t.replace("control_dt = 0.001", "control_dt = 0.0015"));
    let msg = load_err(dir.path()).to_string();
    assert!(msg.contains("timing.control_dt"), "{msg}");

    let dir = edited_go2(|t| t.replace("urdf = \"go2.urdf\"", "urdf = \"missing.urdf\""));
    let msg = load_err(dir.path()).to_string();
    assert!(msg.contains("missing.urdf"), "{msg}");

    let dir = edited_go2(|t| {
        t.replace(
            "base = \"floating\"",
            "base = \"floating\"\nobservation = \"upstream\"",
        )
    });
    let msg = load_err(dir.path()).to_string();
    assert!(
        msg.contains("robot.toml") && msg.contains("upstream") && msg.contains("bolt_upstream"),
        "{msg}"
    );

    let missing = tempfile::tempdir().unwrap();
    assert!(matches!(load_err(missing.path()), RobotError::Io { .. }));
}

#[test]
fn the_state_layout_defaults_to_generic_and_bolt_declares_the_upstream_one() {
    use gaitlab::robot::StateLayout;
    let go2 = RobotDescription::load(&robot_dir("go2")).unwrap();
    assert_eq!(go2.observation, StateLayout::Generic);
    let bolt = RobotDescription::load(&robot_dir("bolt")).unwrap();
    assert_eq!(bolt.observation, StateLayout::BoltUpstream);
    let dir = edited_go2(|t| {
        t.replace(
            "base = \"floating\"",
            "base = \"floating\"\nobservation = \"bolt_upstream\"",
        )
    });
    let edited = RobotDescription::load(dir.path()).unwrap();
    assert_eq!(edited.observation, StateLayout::BoltUpstream);
    for l in [StateLayout::Generic, StateLayout::BoltUpstream] {
        assert_eq!(StateLayout::parse(l.name()), Some(l));
    }
}

#[test]
fn bad_urdf_is_rejected_with_element_and_name() {
    use gaitlab::robot::RobotModel;
    let two_roots = r#"<robot name="r"><link name="a"/><link name="b"/></robot>"#;
    let msg = RobotModel::from_urdf_str(two_roots, BaseKind::Floating)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("root"), "{msg}");
    let bad_parent = r#"<robot name="r"><link name="a"/><link name="b"/>
        <joint name="j" type="revolute"><parent link="zz"/><child link="b"/><limit effort="1" velocity="1"/></joint></robot>"#;
    let msg = RobotModel::from_urdf_str(bad_parent, BaseKind::Floating)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("'j'") && msg.contains("zz"), "{msg}");
    let bad_number =
        r#"<robot name="r"><link name="a"><inertial><mass value="x1"/></inertial></link></robot>"#;
    let msg = RobotModel::from_urdf_str(bad_number, BaseKind::Floating)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("'a'") && msg.contains("x1"), "{msg}");
    let not_xml = "<robot";
    assert!(matches!(
        RobotModel::from_urdf_str(not_xml, BaseKind::Floating),
        Err(RobotError::Xml { .. })
    ));
    let continuous = r#"<robot name="r"><link name="a"/><link name="b"/>
        <joint name="c" type="continuous"><parent link="a"/><child link="b"/></joint></robot>"#;
    assert!(RobotModel::from_urdf_str(continuous, BaseKind::Floating).is_err());
    // A minimal valid URDF: one revolute joint, fixed child, rpy origin.
    let ok = r#"<robot name="r"><link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1"/></inertial></link>
        <link name="b"><inertial><origin xyz="0 0 -1"/><mass value="2"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial></link>
        <link name="tip"/>
        <joint name="j" type="revolute"><origin xyz="0 0 1" rpy="0 0 1.5707963267948966"/><parent link="a"/><child link="b"/>
          <axis xyz="0 2 0"/><limit lower="-1" upper="1" effort="5" velocity="3"/></joint>
        <joint name="f" type="fixed"><origin xyz="0 0 -2"/><parent link="b"/><child link="tip"/></joint></robot>"#;
    let model = RobotModel::from_urdf_str(ok, BaseKind::Fixed).unwrap();
    assert_eq!(
        (model.nq(), model.links().len(), model.frames().len()),
        (1, 2, 3)
    );
    assert_eq!(
        model.links()[1].joint.as_ref().unwrap().axis,
        nalgebra::Vector3::y()
    );
    let mut data = model.new_data();
    forward_kinematics(
        &model,
        &mut data,
        &DVector::from_vec(vec![std::f64::consts::FRAC_PI_2]),
    );
    // Joint frame yawed 90 deg (its x is world +y); +90 deg about its y maps the tip offset (0, 0, -2)
    // to (-2, 0, 0) in the joint frame, i.e. world (0, -2, 0) from the joint at (0, 0, 1).
    let tip = data.frame_position(model.frame_id("tip").unwrap());
    assert!(
        (tip - nalgebra::Vector3::new(0.0, -2.0, 1.0)).norm() < 1e-12,
        "{tip}"
    );
}
