//! Training throughput of the behaviour-cloning loop (dfdx), to compare with
//! `scripts/torch_bench.py` on the same MLP, batch and data.
//!
//! `cargo bench --bench policy_train` (or run the release binary). Prints samples/s for 1 and 2
//! matrix-product threads. MLP 48-256-256-256-12, ReLU, batch 256, Adam (lr 1e-3), L1 loss,
//! 20480 rows of synthetic data, timed over epochs 2..=4 (epoch 1 is warm-up).

use gaitlab::policy::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const ROWS: usize = 20480;
const INPUT: usize = 48;
const OUTPUT: usize = 12;
const EPOCHS: usize = 4;

fn dataset() -> BcDataset {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let x: Vec<f64> = (0..ROWS * INPUT)
        .map(|_| rng.gen_range(-1.0..1.0))
        .collect();
    let y: Vec<f64> = x
        .chunks_exact(INPUT)
        .flat_map(|r| {
            (0..OUTPUT).map(move |j| (r[j] + 0.5 * r[j + OUTPUT] * r[j + 2 * OUTPUT]).tanh())
        })
        .collect();
    let rollout = (0..ROWS as u64).map(|r| r / 1000).collect();
    BcDataset::new(x, INPUT, y, OUTPUT, rollout).expect("synthetic dataset is well formed")
}

fn main() {
    let data = dataset();
    let input = InputLayout::new(vec![FeatureGroup::normalised("x", INPUT)]).expect("layout");
    let output = OutputLayout::new(
        (0..OUTPUT).map(|j| format!("u{j}")).collect(),
        ActionKind::Torque,
    )
    .expect("layout");
    let network = NetworkConfig {
        hidden: vec![256, 256, 256],
    };
    println!("policy_train: MLP 48-256-256-256-12, batch 256, Adam lr 1e-3, L1, {ROWS} rows");
    for threads in [1, 2] {
        let config = TrainConfig {
            epochs: EPOCHS,
            batch_size: 256,
            loss: LossKind::L1,
            learning_rate: 1e-3,
            validation_fraction: 0.0,
            threads,
            show_progress: false,
            ..TrainConfig::default()
        };
        let out = train(&data, &input, &output, &network, &config).expect("training runs");
        let c = &out.curve;
        let seconds = c[EPOCHS - 1].seconds - c[0].seconds;
        let samples = ((EPOCHS - 1) * ROWS) as f64;
        let steps = ((EPOCHS - 1) * ROWS.div_ceil(256)) as f64;
        println!(
            "dfdx threads={threads}: {:.0} samples/s, {:.3} ms/step (final L1 {:.4})",
            samples / seconds,
            1e3 * seconds / steps,
            c[EPOCHS - 1].train_loss
        );
    }
}
