//! Contact points between the robot's collision primitives and the ground plane z = 0.
//!
//! Closed form in f64 against the half-space: a sphere touches at its lowest point, a box at its
//! corners, a capsule at its two end spheres, a cylinder at points of its two rims. A box or a
//! cylinder lying on the ground thus gets a full support polygon instead of one deepest point.

use nalgebra::{Isometry3, Point3, Vector3};

use crate::robot::CollisionGeometry;

/// Points sampled on each rim of a cylinder.
const CYLINDER_RIM_POINTS: usize = 8;

/// One collision primitive rigidly attached to a body.
#[derive(Debug, Clone)]
pub(crate) struct GroundShape {
    /// Model body carrying the shape.
    pub body: usize,
    /// Pose of the shape in the body frame.
    pub pose: Isometry3<f64>,
    /// The primitive.
    pub geometry: CollisionGeometry,
}

/// A candidate contact: a material point of a shape near or below the ground.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GroundPoint {
    /// Index of the shape in the backend's shape list.
    pub shape: usize,
    /// Which of the shape's points (stable across steps, for warm starts).
    pub slot: usize,
    /// World position of the material point.
    pub point: Vector3<f64>,
    /// Signed distance to the ground (negative: penetration), metres.
    pub gap: f64,
}

impl GroundShape {
    /// How many points this shape can contribute (the warm-start slots it needs).
    pub fn max_points(&self) -> usize {
        match self.geometry {
            CollisionGeometry::Sphere { .. } => 1,
            CollisionGeometry::Box { .. } => 8,
            CollisionGeometry::Capsule { .. } => 2,
            CollisionGeometry::Cylinder { .. } => 2 * CYLINDER_RIM_POINTS,
        }
    }

    /// Appends the points of this shape (index `shape`) closer to the ground than `margin`,
    /// with the carrying body at `body_pose`.
    pub fn points_near_ground(
        &self,
        shape: usize,
        body_pose: &Isometry3<f64>,
        margin: f64,
        out: &mut Vec<GroundPoint>,
    ) {
        let pose = body_pose * self.pose;
        let mut emit = |slot: usize, point: Vector3<f64>| {
            if point.z < margin {
                out.push(GroundPoint {
                    shape,
                    slot,
                    point,
                    gap: point.z,
                });
            }
        };
        match self.geometry {
            CollisionGeometry::Sphere { radius } => {
                let c = pose.translation.vector;
                emit(0, c - Vector3::z() * radius);
            }
            CollisionGeometry::Capsule {
                radius,
                half_length,
            } => {
                for (slot, end) in [-half_length, half_length].into_iter().enumerate() {
                    let c = (pose * Point3::new(0.0, 0.0, end)).coords;
                    emit(slot, c - Vector3::z() * radius);
                }
            }
            CollisionGeometry::Box { half_extents: h } => {
                for slot in 0..8 {
                    let sx = if slot & 1 == 0 { -1.0 } else { 1.0 };
                    let sy = if slot & 2 == 0 { -1.0 } else { 1.0 };
                    let sz = if slot & 4 == 0 { -1.0 } else { 1.0 };
                    let p = pose * Point3::new(sx * h.x, sy * h.y, sz * h.z);
                    emit(slot, p.coords);
                }
            }
            CollisionGeometry::Cylinder {
                radius,
                half_length,
            } => {
                for (cap, end) in [-half_length, half_length].into_iter().enumerate() {
                    for k in 0..CYLINDER_RIM_POINTS {
                        let a = std::f64::consts::TAU * k as f64 / CYLINDER_RIM_POINTS as f64;
                        let p = pose * Point3::new(radius * a.cos(), radius * a.sin(), end);
                        emit(cap * CYLINDER_RIM_POINTS + k, p.coords);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    fn shape(geometry: CollisionGeometry) -> GroundShape {
        GroundShape {
            body: 0,
            pose: Isometry3::identity(),
            geometry,
        }
    }

    #[test]
    fn a_sphere_touches_at_its_lowest_point() {
        let s = shape(CollisionGeometry::Sphere { radius: 0.02 });
        let pose = Isometry3::from_parts(
            Translation3::new(0.3, -0.1, 0.015),
            UnitQuaternion::from_euler_angles(0.4, 0.2, 1.0),
        );
        let mut out = Vec::new();
        s.points_near_ground(3, &pose, 0.01, &mut out);
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].shape, 3);
        assert!((out[0].gap + 0.005).abs() < 1e-15);
        assert!((out[0].point - Vector3::new(0.3, -0.1, -0.005)).norm() < 1e-15);
    }

    #[test]
    fn a_flat_box_rests_on_four_corners_and_a_high_one_on_none() {
        let s = shape(CollisionGeometry::Box {
            half_extents: Vector3::new(0.2, 0.1, 0.05),
        });
        let on_ground = Isometry3::translation(0.0, 0.0, 0.05);
        let mut out = Vec::new();
        s.points_near_ground(0, &on_ground, 1e-3, &mut out);
        assert_eq!(out.len(), 4);
        assert!(out.iter().all(|p| p.gap.abs() < 1e-15));
        out.clear();
        s.points_near_ground(0, &Isometry3::translation(0.0, 0.0, 0.5), 1e-3, &mut out);
        assert!(out.is_empty());
    }
}
