//! The heading frame: world axes turned by the base's yaw alone. Features expressed in it are
//! the same for every heading the robot faces, which a trunk that yaws freely on point feet
//! (Bolt) needs: in world axes a drifted heading is a state the data never showed.

use nalgebra::{UnitQuaternion, Vector3};

/// The yaw-only rotation (heading frame to world) of a base orientation.
pub fn heading_rotation(base_orientation: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    let (_, _, yaw) = base_orientation.euler_angles();
    UnitQuaternion::from_euler_angles(0.0, 0.0, yaw)
}

/// The base orientation relative to its heading frame (roll and pitch only), `[x, y, z, w]`.
pub fn tilt_quaternion(base_orientation: &UnitQuaternion<f64>) -> [f64; 4] {
    let tilt = heading_rotation(base_orientation).inverse() * base_orientation;
    let c = tilt.quaternion().coords;
    // One hemisphere (w >= 0): q and -q are the same tilt and must be the same feature.
    let s = if c.w < 0.0 { -1.0 } else { 1.0 };
    [s * c.x, s * c.y, s * c.z, s * c.w]
}

/// A world-axes vector expressed in the heading frame of `base_orientation`.
pub fn to_heading(base_orientation: &UnitQuaternion<f64>, world: &Vector3<f64>) -> [f64; 3] {
    let h = heading_rotation(base_orientation).inverse() * world;
    [h.x, h.y, h.z]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_yawed_orientation_has_the_same_tilt_and_heading_vectors() {
        let base = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
        let v = Vector3::new(0.3, -0.1, -0.25);
        for yaw in [-3.0, -1.0, 0.7, 2.9] {
            let turn = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
            let yawed = turn * base;
            let (a, b) = (tilt_quaternion(&base), tilt_quaternion(&yawed));
            let (va, vb) = (to_heading(&base, &v), to_heading(&yawed, &(turn * v)));
            for i in 0..4 {
                assert!((a[i] - b[i]).abs() < 1e-12, "tilt {i}: {a:?} vs {b:?}");
            }
            for i in 0..3 {
                assert!(
                    (va[i] - vb[i]).abs() < 1e-12,
                    "vector {i}: {va:?} vs {vb:?}"
                );
            }
        }
        // Zero yaw: the tilt is the orientation itself.
        let level = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.0);
        let t = tilt_quaternion(&level);
        let c = level.quaternion().coords;
        assert!((t[0] - c.x).abs() < 1e-12 && (t[3] - c.w).abs() < 1e-12);
    }
}
