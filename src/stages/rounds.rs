//! DAgger round naming shared by the train, dagger and eval factories: instance ids, which
//! goals get rounds, and the rollout ids a round's episodes use. Kept apart from the dagger
//! stage so that the train and eval stages' keys do not cover its code.

use crate::config::Resolved;

/// Round k's episodes have rollout ids k × ROUND_ID_BASE + episode: apart from collect's ids
/// (nominal index × 1000 + restart) for up to 100 000 nominal rollouts.
pub const ROUND_ID_BASE: u32 = 100_000_000;

/// Id of goal `policy`'s training for `seed` after `round` rounds (0: the BC policy).
pub fn train_id(policy: &str, seed: u64, round: u32) -> String {
    if round == 0 {
        format!("train/{policy}/seed{seed}")
    } else {
        format!("train/{policy}/seed{seed}/round{round}")
    }
}

/// Id of the DAgger baseline's training for goal `policy` and `seed`
/// (`[dagger] bc_baseline`).
pub fn bc_baseline_train_id(policy: &str, seed: u64) -> String {
    format!("train/{policy}/seed{seed}/bc_baseline")
}

/// Whether goal `policy` gets the DAgger baseline in `resolved`.
pub fn has_bc_baseline(resolved: &Resolved, policy: &str) -> bool {
    rounds_of(resolved, policy) > 0
        && resolved
            .config
            .dagger
            .as_ref()
            .is_some_and(|d| d.bc_baseline)
}

/// The rounds goal `policy` gets in `resolved` (0 without `[dagger]` or when it is not listed).
pub fn rounds_of(resolved: &Resolved, policy: &str) -> u32 {
    match &resolved.config.dagger {
        Some(d) if d.applies_to(policy) => d.rounds,
        _ => 0,
    }
}
