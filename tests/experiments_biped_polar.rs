//! `experiments/biped_ood_polar.toml` (paper Fig. 5) resolves to the intended grid and reuses
//! the collect and train stages of `biped_in_distribution.toml` (same keys: nothing recollects
//! or retrains for the polar evaluation).

use std::path::Path;

use gaitlab::cli::pipeline::pipeline;
use gaitlab::engine::Experiment;
use gaitlab::eval::expand_grid;

fn load(path: &str) -> Experiment {
    Experiment::load(Path::new(path), &[], &pipeline()).unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn the_polar_experiment_shares_collect_and_train_with_the_in_distribution_one() {
    let polar = load("experiments/biped_ood_polar.toml");
    let in_dist = load("experiments/biped_in_distribution.toml");
    let keys = |e: &Experiment, stage: &str| -> Vec<(String, String)> {
        e.graph
            .nodes()
            .iter()
            .filter(|n| n.stage() == stage)
            .map(|n| (n.id().to_string(), n.key.clone()))
            .collect()
    };
    for stage in ["collect", "train"] {
        let a = keys(&polar, stage);
        assert!(!a.is_empty(), "{stage}");
        assert_eq!(a, keys(&in_dist, stage), "{stage} keys differ");
    }
    // One grid, the expert and every policy x seed on it.
    let cfg = &polar.resolved.config;
    let evals = keys(&polar, "eval");
    assert_eq!(
        evals.len(),
        1 + cfg.goals.len() * cfg.experiment.seeds.len(),
        "{evals:?}"
    );
    assert!(evals.iter().all(|(id, _)| id.starts_with("eval/polar/")));
    assert_eq!(
        cfg.rollout.vy,
        [0.0, 0.0],
        "trained on sagittal motion only"
    );
}

#[test]
fn the_polar_grid_walks_at_half_a_metre_per_second_in_36_directions() {
    let polar = load("experiments/biped_ood_polar.toml");
    let grid = &polar.resolved.config.eval[0];
    assert!(grid.is_polar());
    let eps = expand_grid(grid, "base");
    assert_eq!(eps.len(), 36);
    for (k, e) in eps.iter().enumerate() {
        assert_eq!(e.gait, "walk");
        assert_eq!(e.direction_deg, 10.0 * k as f64);
        assert!((e.vx.hypot(e.vy) - 0.5).abs() < 1e-8, "{e:?}");
        assert_eq!(e.seconds, 10.0);
    }
}
