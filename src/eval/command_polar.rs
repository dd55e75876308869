//! A commanded planar velocity in polar form (speed, direction), rounded like grid values:
//! what polar grids sweep and what result tables record. Free of the simulator, so the report
//! reads it without linking the physics.

/// (speed, direction in degrees in [0, 360)) of a commanded velocity; direction 0 at rest.
pub fn polar_of(vx: f64, vy: f64) -> (f64, f64) {
    let speed = vx.hypot(vy);
    if speed == 0.0 {
        return (0.0, 0.0);
    }
    let d = round_to_grid(vy.atan2(vx).to_degrees().rem_euclid(360.0));
    // rem_euclid of a tiny negative angle rounds up to 360.
    (round_to_grid(speed), if d >= 360.0 { 0.0 } else { d })
}

/// (vx, vy) = speed (cos θ, sin θ), rounded like grid values, with `-0` made `0` so that the
/// cardinal directions command exactly (±s, 0) and (0, ±s).
pub fn cartesian_of(speed: f64, direction_deg: f64) -> (f64, f64) {
    let (sin, cos) = direction_deg.to_radians().sin_cos();
    (
        round_to_grid(speed * cos) + 0.0,
        round_to_grid(speed * sin) + 0.0,
    )
}

/// Grid values come from repeated additions; snap them to 1e-9 so cells compare equal.
pub fn round_to_grid(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}
