//! Closed-loop inference latency of `Policy::act` (batch 1, one core).
//!
//! `cargo bench --bench policy_infer`. Network 48-256-256-256-12 with input and output
//! normalisers. Also writes a checkpoint plus reference observations/actions to
//! `$TMPDIR/gaitlab_policy_bench/` so `scripts/torch_bench.py --check DIR` can verify that
//! PyTorch loads the weights by name and reproduces the actions.

use gaitlab::policy::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

fn checkpoint() -> PolicyCheckpoint {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let weights = MlpWeights::init(48, &[256, 256, 256], 12, 7).expect("weights");
    let input = InputLayout::new(vec![
        FeatureGroup::normalised("state", 44),
        FeatureGroup::raw("contact", 4),
    ])
    .expect("layout");
    let output = OutputLayout::new(
        (0..12).map(|j| format!("joint{j}")).collect(),
        ActionKind::Torque,
    )
    .expect("layout");
    let in_norm = Normaliser::from_parts(
        (0..48)
            .map(|j| {
                if j < 44 {
                    rng.gen_range(-1.0..1.0)
                } else {
                    0.0
                }
            })
            .collect(),
        (0..48)
            .map(|j| if j < 44 { rng.gen_range(0.2..2.0) } else { 1.0 })
            .collect(),
    )
    .expect("normaliser");
    let out_norm = Normaliser::from_parts(
        (0..12).map(|_| rng.gen_range(-2.0..2.0)).collect(),
        (0..12).map(|_| rng.gen_range(1.0..8.0)).collect(),
    )
    .expect("normaliser");
    let metadata = TrainingMetadata::default();
    PolicyCheckpoint::new(weights, input, output, in_norm, out_norm, metadata).expect("checkpoint")
}

fn main() {
    let ckpt = checkpoint();
    let mut policy = Policy::new(&ckpt);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let observations: Vec<Vec<f64>> = (0..64)
        .map(|_| (0..48).map(|_| rng.gen_range(-2.0..2.0)).collect())
        .collect();
    let mut action = vec![0.0; 12];
    for o in &observations {
        policy.act(o, &mut action);
    }
    let mut portable = policy.clone();
    portable.use_portable_kernel();
    for (name, p) in [("simd", &mut policy), ("portable", &mut portable)] {
        // Median of 25 batches of 4000 calls: robust to other processes on a shared machine.
        let mut per_call = Vec::new();
        for _ in 0..25 {
            let t = Instant::now();
            for i in 0..4000 {
                p.act(&observations[i % observations.len()], &mut action);
            }
            per_call.push(t.elapsed().as_secs_f64() * 1e6 / 4000.0);
            std::hint::black_box(&action);
        }
        per_call.sort_by(f64::total_cmp);
        println!(
            "policy_infer: Policy::act 48-256-256-256-12 ({name} kernel): median {:.2} us/call, best {:.2} us/call",
            per_call[per_call.len() / 2],
            per_call[0]
        );
    }

    let dir = std::env::temp_dir().join("gaitlab_policy_bench");
    ckpt.save(&dir).expect("save checkpoint");
    let actions: Vec<Vec<f64>> = observations
        .iter()
        .map(|o| {
            let mut a = vec![0.0; 12];
            policy.act(o, &mut a);
            a
        })
        .collect();
    let reference = serde_json::json!({ "observations": observations, "actions": actions });
    std::fs::write(dir.join("reference.json"), reference.to_string()).expect("write reference");
    println!(
        "checkpoint and reference actions written to {}",
        dir.display()
    );
}
