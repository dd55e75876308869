//! Behaviour-cloning training: loss decrease, accuracy on a known smooth map, determinism,
//! split by rollout, early stopping, the kept weights (last, best validation, a weight
//! average) and input validation.

use gaitlab::policy::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeSet;

/// Smooth target map of 4 inputs to 3 outputs, used as the "expert".
fn smooth_map(x: &[f64]) -> [f64; 3] {
    [
        (1.5 * x[0]).sin() + 0.5 * x[1].cos(),
        (x[2] * x[3]).sin() - 0.3 * x[0],
        (x[1] + 0.5 * x[2]).cos() * 2.0 + 1.0,
    ]
}

/// Rollouts are random walks in input space (neighbouring rows are correlated, as in real
/// rollouts); column 4 is a binary flag, column 5 a constant offset feature.
fn synthetic(rollouts: usize, rows_per_rollout: usize, seed: u64) -> BcDataset {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut x, mut y, mut id) = (Vec::new(), Vec::new(), Vec::new());
    for r in 0..rollouts {
        let mut s: Vec<f64> = (0..4).map(|_| rng.gen_range(-1.0..1.0)).collect();
        for _ in 0..rows_per_rollout {
            for v in s.iter_mut() {
                *v = (*v + rng.gen_range(-0.3..0.3)).clamp(-1.0, 1.0);
            }
            let flag = if s[0] > 0.0 { 1.0 } else { 0.0 };
            x.extend_from_slice(&s);
            x.push(flag);
            x.push(10.0);
            y.extend_from_slice(&smooth_map(&s));
            // Non-contiguous ids to make sure nothing assumes 0..n.
            id.push(1000 + 7 * r as u64);
        }
    }
    BcDataset::new(x, 6, y, 3, id).unwrap()
}

fn layouts() -> (InputLayout, OutputLayout) {
    let input = InputLayout::new(vec![
        FeatureGroup::normalised("state", 4),
        FeatureGroup::raw("flag", 1),
        FeatureGroup::normalised("offset", 1),
    ])
    .unwrap();
    let output =
        OutputLayout::new(vec!["a".into(), "b".into(), "c".into()], ActionKind::Torque).unwrap();
    (input, output)
}

fn quiet(epochs: usize, seed: u64) -> TrainConfig {
    TrainConfig {
        epochs,
        seed,
        show_progress: false,
        ..TrainConfig::default()
    }
}

#[test]
fn loss_decreases_on_a_small_dataset() {
    let data = synthetic(12, 40, 1);
    let (input, output) = layouts();
    let net = NetworkConfig {
        hidden: vec![32, 32],
    };
    let cfg = TrainConfig {
        batch_size: 32,
        ..quiet(15, 3)
    };
    let out = train(&data, &input, &output, &net, &cfg).unwrap();
    assert_eq!(out.curve.len(), 15);
    let first = out.curve[0];
    let last = out.curve[14];
    assert!(
        last.train_loss < 0.5 * first.train_loss,
        "train loss {} -> {}",
        first.train_loss,
        last.train_loss
    );
    let (v0, v1) = (first.val_loss.unwrap(), last.val_loss.unwrap());
    assert!(v1 < v0, "validation loss {v0} -> {v1}");
    assert!(out.curve.windows(2).all(|w| w[1].seconds >= w[0].seconds));
    assert_eq!(out.checkpoint.metadata.epochs_run, 15);
    assert!(!out.checkpoint.metadata.stopped_early);
}

/// Stated bound: on held-out rollouts of the smooth map (target std 0.3-0.7 per output), the trained
/// network's RMS error in physical units is below 0.03.
#[test]
fn smooth_map_validation_error_is_below_bound() {
    let data = synthetic(40, 100, 2);
    let (input, output) = layouts();
    let net = NetworkConfig {
        hidden: vec![64, 64],
    };
    let cfg = TrainConfig {
        batch_size: 64,
        loss: LossKind::Mse,
        learning_rate: 2e-3,
        ..quiet(40, 5)
    };
    let out = train(&data, &input, &output, &net, &cfg).unwrap();
    assert!(!out.split.val_rows.is_empty());
    let mut policy = Policy::new(&out.checkpoint);
    let mut action = [0.0; 3];
    let mut sq = 0.0;
    for &r in &out.split.val_rows {
        policy.act(data.input_row(r), &mut action);
        sq += action
            .iter()
            .zip(data.target_row(r))
            .map(|(p, t)| (p - t).powi(2))
            .sum::<f64>();
    }
    let rmse = (sq / (3 * out.split.val_rows.len()) as f64).sqrt();
    eprintln!("smooth map: validation RMSE {rmse:.4}");
    assert!(rmse < 0.03, "validation RMSE {rmse}");
}

#[test]
fn same_seed_gives_identical_weights_at_any_thread_count() {
    let data = synthetic(8, 40, 4);
    let (input, output) = layouts();
    let net = NetworkConfig {
        hidden: vec![48, 40],
    };
    let cfg = TrainConfig {
        batch_size: 50,
        weight_decay: 1e-4,
        ..quiet(3, 11)
    };
    let a = train(&data, &input, &output, &net, &cfg).unwrap();
    let b = train(&data, &input, &output, &net, &cfg).unwrap();
    let c = train(
        &data,
        &input,
        &output,
        &net,
        &TrainConfig {
            threads: 2,
            ..cfg.clone()
        },
    )
    .unwrap();
    assert_eq!(a.checkpoint.weights, b.checkpoint.weights);
    assert_eq!(a.checkpoint.weights, c.checkpoint.weights);
    assert_eq!(a.split, b.split);
    let losses = |o: &TrainingOutcome| o.curve.iter().map(|r| r.train_loss).collect::<Vec<_>>();
    assert_eq!(losses(&a), losses(&b));
    let d = train(
        &data,
        &input,
        &output,
        &net,
        &TrainConfig { seed: 12, ..cfg },
    )
    .unwrap();
    assert_ne!(a.checkpoint.weights, d.checkpoint.weights);
}

#[test]
fn split_by_rollout_never_puts_a_rollout_on_both_sides() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    // Interleaved rows of 23 rollouts with scattered ids.
    let ids: Vec<u64> = (0..2000)
        .map(|_| rng.gen_range(0..23u64) * 13 + 5)
        .collect();
    let distinct: BTreeSet<u64> = ids.iter().copied().collect();
    for (fraction, seed) in [(0.1, 0), (0.25, 1), (0.5, 2), (0.9, 3), (0.01, 4)] {
        let s = split_by_rollout(&ids, fraction, seed).unwrap();
        let train: BTreeSet<u64> = s.train_rows.iter().map(|&r| ids[r]).collect();
        let val: BTreeSet<u64> = s.val_rows.iter().map(|&r| ids[r]).collect();
        assert!(train.is_disjoint(&val), "fraction {fraction}");
        assert_eq!(train.len() + val.len(), distinct.len());
        assert_eq!(s.train_rows.len() + s.val_rows.len(), ids.len());
        assert_eq!(train.into_iter().collect::<Vec<_>>(), s.train_rollouts);
        assert_eq!(val.into_iter().collect::<Vec<_>>(), s.val_rollouts);
        let expected = ((fraction * 23.0_f64).round() as usize).clamp(1, 22);
        assert_eq!(s.val_rollouts.len(), expected, "fraction {fraction}");
        assert_eq!(s, split_by_rollout(&ids, fraction, seed).unwrap());
    }
    let a = split_by_rollout(&ids, 0.3, 100).unwrap();
    let b = split_by_rollout(&ids, 0.3, 101).unwrap();
    assert_ne!(
        a.val_rollouts, b.val_rollouts,
        "different seeds should pick different rollouts"
    );
    let none = split_by_rollout(&ids, 0.0, 0).unwrap();
    assert!(none.val_rows.is_empty());
    assert!(matches!(
        split_by_rollout(&[4, 4, 4], 0.2, 0),
        Err(PolicyError::Dataset(_))
    ));
}

#[test]
fn best_validation_keeps_the_best_epoch_and_early_stopping_only_stops() {
    // Validation rollouts carry targets unrelated to their inputs: validation stops improving
    // early while training keeps fitting.
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let (mut x, mut y, mut id) = (Vec::new(), Vec::new(), Vec::new());
    for r in 0..10u64 {
        for _ in 0..60 {
            let v: f64 = rng.gen_range(-1.0..1.0);
            x.push(v);
            y.push(rng.gen_range(-1.0..1.0) + v);
            id.push(r);
        }
    }
    let data = BcDataset::new(x, 1, y, 1, id).unwrap();
    let input = InputLayout::new(vec![FeatureGroup::normalised("x", 1)]).unwrap();
    let output = OutputLayout::new(vec!["u".into()], ActionKind::Pd).unwrap();
    let net = NetworkConfig {
        hidden: vec![128, 128],
    };
    let cfg = TrainConfig {
        patience: Some(3),
        keep_weights: KeepWeights::BestValidation,
        batch_size: 16,
        learning_rate: 1e-2,
        validation_fraction: 0.3,
        ..quiet(200, 2)
    };
    let out = train(&data, &input, &output, &net, &cfg).unwrap();
    let meta = &out.checkpoint.metadata;
    assert!(meta.stopped_early, "ran {} epochs", meta.epochs_run);
    assert!(meta.epochs_run < 200);
    let best = meta.best_epoch.unwrap();
    assert_eq!(best + 3, meta.epochs_run);
    let best_loss = meta.best_val_loss.unwrap();
    let curve_min = out
        .curve
        .iter()
        .filter_map(|r| r.val_loss)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(best_loss, curve_min);
    // The returned weights are the best epoch's: recompute its L1 validation loss.
    let recomputed = val_loss_through_policy(&out, &data);
    assert!(
        (recomputed - best_loss).abs() < 1e-4,
        "{recomputed} vs {best_loss}"
    );
    assert_eq!(meta.kept_val_loss, Some(best_loss));

    // Early stopping alone decides when to stop, not which weights are kept: with `Last` the
    // weights are the stopping epoch's, worse than the best.
    let last = train(
        &data,
        &input,
        &output,
        &net,
        &TrainConfig {
            keep_weights: KeepWeights::Last,
            ..cfg.clone()
        },
    )
    .unwrap();
    let last_val = last.curve.last().unwrap().val_loss.unwrap();
    assert_eq!(last.checkpoint.metadata.epochs_run, meta.epochs_run);
    let recomputed = val_loss_through_policy(&last, &data);
    assert!(
        (recomputed - last_val).abs() < 1e-4,
        "{recomputed} vs {last_val}"
    );
    assert!(recomputed > best_loss + 1e-3, "{recomputed} vs {best_loss}");
    assert_eq!(last.checkpoint.metadata.kept_val_loss, Some(last_val));

    // Without early stopping every epoch runs and the best one is still kept (Go2's setting).
    let all = train(
        &data,
        &input,
        &output,
        &net,
        &TrainConfig {
            patience: None,
            epochs: meta.epochs_run + 5,
            ..cfg.clone()
        },
    )
    .unwrap();
    assert_eq!(all.checkpoint.metadata.epochs_run, meta.epochs_run + 5);
    let all_best = all.checkpoint.metadata.best_val_loss.unwrap();
    let all_last = all.curve.last().unwrap().val_loss.unwrap();
    assert!(
        all_last > all_best + 1e-3,
        "the best epoch must not be the last: {all_last} vs {all_best}"
    );
    assert!(
        (val_loss_through_policy(&all, &data) - all_best).abs() < 1e-4,
        "the kept weights are the best epoch's"
    );
    assert_eq!(all.checkpoint.metadata.kept_val_loss, Some(all_best));

    // Keeping the best epoch needs a validation split.
    let no_val = TrainConfig {
        validation_fraction: 0.0,
        patience: None,
        ..cfg
    };
    let err = train(&data, &input, &output, &net, &no_val)
        .unwrap_err()
        .to_string();
    assert!(err.contains("keep_weights"), "{err}");
}

/// Mean L1 validation loss in normalised action units, recomputed through the closed-loop policy.
fn val_loss_through_policy(out: &TrainingOutcome, data: &BcDataset) -> f64 {
    let mut policy = Policy::new(&out.checkpoint);
    let tn = &out.checkpoint.target_normaliser;
    let a = data.action_width();
    let mut u = vec![0.0; a];
    let mut sum = 0.0;
    for &r in &out.split.val_rows {
        policy.act(data.input_row(r), &mut u);
        for (j, (p, y)) in u.iter().zip(data.target_row(r)).enumerate() {
            sum += (tn.normalise_one(j, *p) - tn.normalise_one(j, *y)).abs();
        }
    }
    sum / (a * out.split.val_rows.len()) as f64
}

#[test]
fn bad_inputs_give_errors_not_panics() {
    let data = synthetic(4, 10, 0);
    let (input, output) = layouts();
    let net = NetworkConfig::default();
    let err = train(
        &data,
        &input,
        &output,
        &net,
        &TrainConfig {
            batch_size: 0,
            ..quiet(1, 0)
        },
    );
    assert!(
        matches!(err, Err(PolicyError::InvalidConfig { ref key, .. }) if key == "train.batch_size")
    );
    let narrow = InputLayout::new(vec![FeatureGroup::normalised("state", 5)]).unwrap();
    assert!(matches!(
        train(&data, &narrow, &output, &net, &quiet(1, 0)),
        Err(PolicyError::Layout(_))
    ));
    let no_val = TrainConfig {
        patience: Some(2),
        validation_fraction: 0.0,
        ..quiet(1, 0)
    };
    assert!(matches!(
        train(&data, &input, &output, &net, &no_val),
        Err(PolicyError::InvalidConfig { .. })
    ));
    let zero_width = NetworkConfig {
        hidden: vec![16, 0],
    };
    assert!(matches!(
        train(&data, &input, &output, &zero_width, &quiet(1, 0)),
        Err(PolicyError::InvalidConfig { .. })
    ));
    let nan = BcDataset::new(vec![0.0, f64::NAN], 1, vec![0.0, 0.0], 1, vec![0, 1]);
    assert!(matches!(nan, Err(PolicyError::Dataset(ref m)) if m.contains("row 1")));
    let wide = BcDataset::from_f32(&[0.5, 1.25, -2.0, 4.0], 2, &[1.0, 2.0], 1, vec![3, 4]).unwrap();
    assert_eq!(wide.input_row(1), &[-2.0, 4.0]);
    assert_eq!(wide.target_row(0), &[1.0]);
    let short = BcDataset::new(vec![0.0; 5], 2, vec![0.0; 3], 1, vec![0, 1, 2]);
    assert!(matches!(
        short,
        Err(PolicyError::Dimension {
            expected: 6,
            got: 5,
            ..
        })
    ));
}

/// A linear model (no hidden layer) trained with full-batch Adam must follow Adam's update
/// computed by hand in f64: checks gradients, L2 weight decay, bias correction and that the
/// moment estimates persist between steps.
#[test]
fn full_batch_adam_on_a_linear_model_matches_the_update_rule() {
    let (n, d, a) = (64, 3, 2);
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let x: Vec<f64> = (0..n * d).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let y: Vec<f64> = (0..n * a).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let data = BcDataset::new(x.clone(), d, y.clone(), a, vec![0; n]).unwrap();
    let input = InputLayout::new(vec![FeatureGroup::raw("x", d)]).unwrap();
    let output = OutputLayout::new(vec!["u".into(), "v".into()], ActionKind::Torque).unwrap();
    let net = NetworkConfig { hidden: vec![] };
    let (lr, wd, steps, seed) = (0.05, 0.1, 6, 8);
    let cfg = TrainConfig {
        loss: LossKind::Mse,
        learning_rate: lr,
        weight_decay: wd,
        batch_size: n,
        normalise_targets: false,
        validation_fraction: 0.0,
        ..quiet(steps, seed)
    };
    let trained = train(&data, &input, &output, &net, &cfg).unwrap();

    let init = MlpWeights::init(d, &[], a, seed).unwrap();
    let l0 = &init.layers()[0];
    // Parameters: W (a x d row-major) then b (a).
    let mut p: Vec<f64> = l0
        .weight
        .iter()
        .chain(&l0.bias)
        .map(|&v| v as f64)
        .collect();
    let (mut m, mut v) = (vec![0.0; p.len()], vec![0.0; p.len()]);
    let (b1, b2, eps) = (0.9f64, 0.999f64, 1e-8);
    for t in 1..=steps as i32 {
        let mut g = vec![0.0; p.len()];
        for r in 0..n {
            for o in 0..a {
                let pred: f64 =
                    (0..d).map(|i| p[o * d + i] * x[r * d + i]).sum::<f64>() + p[a * d + o];
                let e = 2.0 * (pred - y[r * a + o]) / (n * a) as f64;
                for i in 0..d {
                    g[o * d + i] += e * x[r * d + i];
                }
                g[a * d + o] += e;
            }
        }
        for (((pk, gk), mk), vk) in p.iter_mut().zip(&g).zip(m.iter_mut()).zip(v.iter_mut()) {
            let gk = gk + wd * *pk;
            *mk = b1 * *mk + (1.0 - b1) * gk;
            *vk = b2 * *vk + (1.0 - b2) * gk * gk;
            let m_hat = *mk / (1.0 - b1.powi(t));
            let v_hat = *vk / (1.0 - b2.powi(t));
            *pk -= lr * m_hat / (v_hat.sqrt() + eps);
        }
    }
    let got = &trained.checkpoint.weights.layers()[0];
    let got: Vec<f64> = got
        .weight
        .iter()
        .chain(&got.bias)
        .map(|&v| v as f64)
        .collect();
    let start: Vec<f64> = l0
        .weight
        .iter()
        .chain(&l0.bias)
        .map(|&v| v as f64)
        .collect();
    for k in 0..p.len() {
        assert!(
            (got[k] - p[k]).abs() < 1e-4,
            "parameter {k}: {} vs {}",
            got[k],
            p[k]
        );
        assert!(
            (got[k] - start[k]).abs() > 0.05,
            "parameter {k} barely moved"
        );
    }
}

#[test]
fn progress_bar_reports_epochs_and_losses() {
    let data = synthetic(4, 20, 6);
    let (input, output) = layouts();
    let net = NetworkConfig { hidden: vec![8] };
    let bar = indicatif::ProgressBar::hidden();
    let out = train_with_progress(&data, &input, &output, &net, &quiet(3, 0), &bar).unwrap();
    assert_eq!(bar.length(), Some(3));
    assert_eq!(bar.position(), 3);
    let last = out.curve[2];
    assert_eq!(
        bar.message(),
        format!(
            "train {:.4} val {:.4}",
            last.train_loss,
            last.val_loss.unwrap()
        )
    );
}

#[test]
fn dropout_is_seeded_regularises_training_only_and_rejects_bad_values() {
    let data = synthetic(12, 40, 41);
    let (layout, out) = layouts();
    let net = NetworkConfig {
        hidden: vec![32, 32],
    };
    let cfg = TrainConfig {
        dropout: 0.3,
        ..quiet(5, 8)
    };
    let a = train(&data, &layout, &out, &net, &cfg).unwrap();
    let b = train(&data, &layout, &out, &net, &cfg).unwrap();
    assert!(
        a.checkpoint.weights == b.checkpoint.weights,
        "same seed, same dropout masks"
    );
    let plain = train(&data, &layout, &out, &net, &quiet(5, 8)).unwrap();
    assert!(
        a.checkpoint.weights != plain.checkpoint.weights,
        "dropout changes the training"
    );
    // Dropout noise inflates the training loss relative to the no-dropout run.
    let last = |o: &TrainingOutcome| o.curve.last().unwrap().train_loss;
    assert!(last(&a) > last(&plain), "{} vs {}", last(&a), last(&plain));
    let bad = TrainConfig {
        dropout: 1.0,
        ..quiet(1, 0)
    };
    assert!(matches!(
        train(&data, &layout, &out, &net, &bad),
        Err(PolicyError::InvalidConfig { ref key, .. }) if key == "train.dropout"
    ));
}

/// Every parameter, layer after layer.
fn flat_weights(w: &MlpWeights) -> Vec<f32> {
    w.layers()
        .iter()
        .flat_map(|l| l.weight.iter().chain(&l.bias).copied())
        .collect()
}

/// Every parameter of a trained policy.
fn flat(o: &TrainingOutcome) -> Vec<f32> {
    flat_weights(&o.checkpoint.weights)
}

/// The largest parameter-wise gap between two weight vectors.
fn max_gap(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

/// The kept average is the textbook recursion over the optimiser's iterates,
/// `a ← d_k·a + (1 − d_k)·w_{k+1}` from `a = w₀` with the warm-up `d_k = min(d, (1+k)/(10+k))`.
/// With full-batch steps, the weights after step k are what a k-epoch training keeps as its last
/// weights, so the oracle is built from five independent trainings. d = 0.3 makes the last two
/// steps use the cap and the first three the warm-up. The average's validation loss is
/// recomputed through the closed-loop policy.
#[test]
fn an_ema_of_weights_is_the_recursion_over_the_optimiser_iterates() {
    let data = synthetic(12, 40, 4);
    let (input, output) = layouts();
    let net = NetworkConfig {
        hidden: vec![16, 16],
    };
    let full_batch = |epochs: usize, keep_weights: KeepWeights| TrainConfig {
        batch_size: 10_000,
        learning_rate: 1e-2,
        validation_fraction: 0.25,
        keep_weights,
        ..quiet(epochs, 5)
    };
    let iterate = |k: usize| {
        flat(
            &train(
                &data,
                &input,
                &output,
                &net,
                &full_batch(k, KeepWeights::Last),
            )
            .unwrap(),
        )
    };
    let d = 0.3f64;

    // One step: the average is 0.1 w0 + 0.9 w1 (warm-up d_0 = 0.1), so it must start from the
    // initial weights, not from the first iterate.
    let w0 = flat_init(&data, &net, 5);
    let w1 = iterate(1);
    let one_step: Vec<f32> = w0
        .iter()
        .zip(&w1)
        .map(|(a, b)| {
            let d0 = f64::from(0.1f32);
            (d0 * f64::from(*a) + (1.0 - d0) * f64::from(*b)) as f32
        })
        .collect();
    let averaged_once = train(
        &data,
        &input,
        &output,
        &net,
        &full_batch(1, KeepWeights::Ema(d)),
    )
    .unwrap();
    let gap = max_gap(&flat(&averaged_once), &one_step);
    assert!(
        gap < 1e-6,
        "one step: the average is {gap} from 0.1 w0 + 0.9 w1"
    );
    assert!(
        max_gap(&w1, &one_step) > 1e-4,
        "one step: the average must differ from the first iterate"
    );

    let steps = 5;
    let mut oracle: Vec<f64> = flat_init(&data, &net, 5)
        .into_iter()
        .map(f64::from)
        .collect();
    let mut last_iterate = Vec::new();
    for k in 0..steps {
        let dk = f64::from(d.min((1.0 + k as f64) / (10.0 + k as f64)) as f32);
        last_iterate = iterate(k + 1);
        for (a, w) in oracle.iter_mut().zip(&last_iterate) {
            *a = dk * *a + (1.0 - dk) * f64::from(*w);
        }
    }
    let oracle: Vec<f32> = oracle.into_iter().map(|a| a as f32).collect();
    let averaged = train(
        &data,
        &input,
        &output,
        &net,
        &full_batch(steps, KeepWeights::Ema(d)),
    )
    .unwrap();
    let gap = max_gap(&flat(&averaged), &oracle);
    assert!(gap < 1e-5, "the average is {gap} from the recursion");
    assert!(
        max_gap(&last_iterate, &oracle) > 1e-3,
        "the oracle must differ from the last weights"
    );

    // Averaging does not change the optimisation itself.
    let last = train(
        &data,
        &input,
        &output,
        &net,
        &full_batch(steps, KeepWeights::Last),
    )
    .unwrap();
    let losses = |o: &TrainingOutcome| -> Vec<(f64, Option<f64>)> {
        o.curve.iter().map(|r| (r.train_loss, r.val_loss)).collect()
    };
    assert_eq!(losses(&last), losses(&averaged));

    // The recorded validation loss is the average's own (L1 in normalised units).
    let kept = averaged.checkpoint.metadata.kept_val_loss.unwrap();
    let recomputed = val_loss_through_policy(&averaged, &data);
    assert!((recomputed - kept).abs() < 1e-4, "{recomputed} vs {kept}");
    let recomputed_last = val_loss_through_policy(&last, &data);
    assert!(
        (recomputed_last - last.curve.last().unwrap().val_loss.unwrap()).abs() < 1e-4,
        "the last weights' validation loss is the last epoch's"
    );

    for bad in [0.0, 1.0, f64::NAN] {
        let err = train(
            &data,
            &input,
            &output,
            &net,
            &full_batch(1, KeepWeights::Ema(bad)),
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("keep_weights"), "{err}");
    }
}

/// The initial weights a training with this seed starts from.
fn flat_init(data: &BcDataset, net: &NetworkConfig, seed: u64) -> Vec<f32> {
    flat_weights(
        &MlpWeights::init(data.input_width(), &net.hidden, data.action_width(), seed).unwrap(),
    )
}
