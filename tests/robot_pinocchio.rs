//! gaitlab's model against Pinocchio fixtures (scripts/pinocchio_fixtures.py, committed JSON):
//! placements of every link frame, foot Jacobians and J̇v, mass matrix, RNEA, nle, gravity, COM,
//! COM Jacobian, total mass, for a floating and a fixed base (COM only floating), to 1e-8.

use std::path::PathBuf;

use gaitlab::robot::{
    center_of_mass, center_of_mass_jacobian, crba, forward_kinematics, frame_jacobian,
    frame_jdot_v, gravity_torques, nonlinear_effects, rnea, BaseKind, RobotModel,
};
use nalgebra::DVector;
use serde_json::Value;

const TOL: f64 = 1e-8;

fn numbers(value: &Value) -> Vec<f64> {
    match value {
        Value::Array(items) => items.iter().flat_map(numbers).collect(),
        Value::Number(n) => vec![n.as_f64().expect("finite number")],
        other => panic!("expected numbers, got {other}"),
    }
}

fn assert_close(what: &str, ours: &[f64], theirs: &[f64]) {
    assert_eq!(ours.len(), theirs.len(), "{what}: length");
    for (k, (a, b)) in ours.iter().zip(theirs).enumerate() {
        assert!(
            (a - b).abs() <= TOL,
            "{what}[{k}]: gaitlab {a} vs pinocchio {b} (diff {:e})",
            (a - b).abs()
        );
    }
}

fn row_major(m: &nalgebra::DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|r| (0..m.ncols()).map(move |c| m[(r, c)]))
        .collect()
}

fn check_robot(name: &str) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join(format!("tests/fixtures/pinocchio/{name}.json")))
        .unwrap();
    let fixture: Value = serde_json::from_str(&text).unwrap();
    let urdf = root.join(fixture["urdf"].as_str().unwrap());
    let mut checked = 0;
    for (key, base) in [("floating", BaseKind::Floating), ("fixed", BaseKind::Fixed)] {
        let block = &fixture[key];
        let model = RobotModel::from_urdf_file(&urdf, base).unwrap();
        assert_eq!(model.nq() as u64, block["nq"].as_u64().unwrap());
        assert_eq!(model.nv() as u64, block["nv"].as_u64().unwrap());
        let names: Vec<&str> = block["joint_names"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap())
            .collect();
        assert_eq!(model.joint_names(), names.as_slice(), "joint order");
        // Pinocchio's fixed-base model has no body for the root link.
        let root_mass = if base == BaseKind::Fixed {
            model.links()[0].mass
        } else {
            0.0
        };
        assert!(
            (model.total_mass() - root_mass - block["total_mass"].as_f64().unwrap()).abs() < TOL
        );
        let mut data = model.new_data();
        let samples = block["samples"].as_array().unwrap();
        assert!(samples.len() >= 4);
        for (s, sample) in samples.iter().enumerate() {
            let tag = |what: &str| format!("{name}/{key}/{s}/{what}");
            let q = DVector::from_vec(numbers(&sample["q"]));
            let v = DVector::from_vec(numbers(&sample["v"]));
            let a = DVector::from_vec(numbers(&sample["a"]));
            forward_kinematics(&model, &mut data, &q);
            let frames = sample["frames"].as_object().unwrap();
            assert_eq!(
                frames.len(),
                model.frames().len(),
                "every link frame is in the fixture"
            );
            for (frame, expected) in frames {
                let id = model
                    .frame_id(frame)
                    .unwrap_or_else(|| panic!("no frame {frame}"));
                let pose = data.frame_placement(id);
                assert_close(
                    &tag(&format!("{frame}.translation")),
                    pose.translation.vector.as_slice(),
                    &numbers(&expected["translation"]),
                );
                let rot = pose.rotation.to_rotation_matrix();
                let ours: Vec<f64> = (0..3)
                    .flat_map(|r| (0..3).map(move |c| rot[(r, c)]))
                    .collect();
                assert_close(
                    &tag(&format!("{frame}.rotation")),
                    &ours,
                    &numbers(&expected["rotation"]),
                );
            }
            for foot in block["feet"].as_array().unwrap() {
                let foot = foot.as_str().unwrap();
                let id = model.frame_id(foot).unwrap();
                let jac = frame_jacobian(&model, &mut data, &q, id).clone();
                assert_close(
                    &tag(&format!("{foot}.jacobian")),
                    &row_major(&jac),
                    &numbers(&sample["foot_jacobians"][foot]),
                );
                let jdv = frame_jdot_v(&model, &mut data, &q, &v, id);
                assert_close(
                    &tag(&format!("{foot}.jdot_v")),
                    jdv.as_slice(),
                    &numbers(&sample["foot_jdot_v"][foot]),
                );
            }
            let m = crba(&model, &mut data, &q).clone();
            assert_close(
                &tag("mass_matrix"),
                &row_major(&m),
                &numbers(&sample["mass_matrix"]),
            );
            assert_close(
                &tag("rnea"),
                rnea(&model, &mut data, &q, &v, &a).as_slice(),
                &numbers(&sample["rnea"]),
            );
            assert_close(
                &tag("nle"),
                nonlinear_effects(&model, &mut data, &q, &v).as_slice(),
                &numbers(&sample["nle"]),
            );
            assert_close(
                &tag("gravity"),
                gravity_torques(&model, &mut data, &q).as_slice(),
                &numbers(&sample["gravity"]),
            );
            if base == BaseKind::Floating {
                let com = center_of_mass(&model, &mut data, &q);
                assert_close(&tag("com"), com.as_slice(), &numbers(&sample["com"]));
                let jcom = center_of_mass_jacobian(&model, &mut data, &q);
                assert_close(
                    &tag("com_jacobian"),
                    &row_major(&jcom),
                    &numbers(&sample["com_jacobian"]),
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 14, "{name}: only {checked} samples");
}

#[test]
fn go2_matches_pinocchio() {
    check_robot("go2");
}

#[test]
fn bolt_matches_pinocchio() {
    check_robot("bolt");
}
