//! Foot–ground contact readout from rapier's solver impulses.

use rapier3d::geometry::{ColliderHandle, NarrowPhase};

/// Sum of the normal impulses the solver applied between two colliders in the last step.
///
/// Speculative contacts (up to the prediction distance away) report zero impulse, so
/// `impulse > 0` is the contact flag rather than the manifold's existence.
pub fn normal_impulse(narrow_phase: &NarrowPhase, a: ColliderHandle, b: ColliderHandle) -> f64 {
    let Some(pair) = narrow_phase.contact_pair(a, b) else {
        return 0.0;
    };
    pair.solver_manifolds()
        .iter()
        .flat_map(|m| m.points.iter())
        .map(|p| p.data.impulse as f64)
        .sum()
}
