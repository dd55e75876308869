//! The paper's evaluation metrics.

/// Scaled velocity error ε = ‖v̄_expert − v̄_policy‖ / max(T_surv / T_max, 0.1): a policy that
/// falls early is penalised by up to 10×.
pub fn scaled_error(v_expert: [f64; 2], v_policy: [f64; 2], t_surv: f64, t_max: f64) -> f64 {
    let dv = ((v_expert[0] - v_policy[0]).powi(2) + (v_expert[1] - v_policy[1]).powi(2)).sqrt();
    let frac = if t_max > 0.0 { t_surv / t_max } else { 0.0 };
    dv / frac.max(0.1)
}

/// Whether a command lies inside the training range (inclusive, with a rounding tolerance).
pub fn in_range(vx: f64, vy: f64, range_vx: [f64; 2], range_vy: [f64; 2]) -> bool {
    let tol = 1e-9;
    vx >= range_vx[0] - tol
        && vx <= range_vx[1] + tol
        && vy >= range_vy[0] - tol
        && vy <= range_vy[1] + tol
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaled_error_penalises_early_falls() {
        assert_eq!(
            scaled_error([0.5, 0.0], [0.4, 0.0], 10.0, 10.0),
            0.09999999999999998
        );
        assert!((scaled_error([0.5, 0.0], [0.4, 0.0], 5.0, 10.0) - 0.2).abs() < 1e-12);
        assert!((scaled_error([0.5, 0.0], [0.4, 0.0], 0.1, 10.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn training_range_is_inclusive() {
        assert!(in_range(0.5, -0.3, [-0.1, 0.5], [-0.3, 0.3]));
        assert!(!in_range(0.6, 0.0, [-0.1, 0.5], [-0.3, 0.3]));
    }
}
