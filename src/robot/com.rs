//! Centre of mass and its velocity.

use nalgebra::{DVector, Vector3};

use super::data::RobotData;
use super::kinematics::{forward_kinematics, forward_kinematics_velocity};
use super::model::RobotModel;

/// Whole-body centre of mass in the world at q (runs forward kinematics).
pub fn center_of_mass(model: &RobotModel, data: &mut RobotData, q: &DVector<f64>) -> Vector3<f64> {
    forward_kinematics(model, data, q);
    com_from_placements(model, data)
}

/// Centre of mass from the placements of the last forward kinematics.
pub fn com_from_placements(model: &RobotModel, data: &RobotData) -> Vector3<f64> {
    let mut sum = Vector3::zeros();
    for (link, pose) in model.links.iter().zip(&data.body_pose) {
        sum += link.mass * (pose * nalgebra::Point3::from(link.com)).coords;
    }
    sum / model.total_mass
}

/// Velocity of the centre of mass in the world at (q, v) (runs forward kinematics).
pub fn center_of_mass_velocity(
    model: &RobotModel,
    data: &mut RobotData,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Vector3<f64> {
    forward_kinematics_velocity(model, data, q, v);
    let mut sum = Vector3::zeros();
    for (i, link) in model.links.iter().enumerate() {
        let c = data.body_pose[i].rotation * link.com;
        sum += link.mass * (data.lin_vel[i] + data.omega[i].cross(&c));
    }
    sum / model.total_mass
}
