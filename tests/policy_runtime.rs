//! Runtime side of policies: normaliser, layouts, checkpoint round trip, the hand-written
//! forward pass against dfdx, and the allocation-free `act`.

use gaitlab::policy::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Counts allocations made by the current thread, to prove `Policy::act` makes none.
struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_one() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_one();
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

fn random_rows(rng: &mut ChaCha8Rng, n: usize) -> Vec<f32> {
    (0..n).map(|_| rng.gen_range(-2.0..2.0)).collect()
}

/// A checkpoint of the paper-sized network with non-trivial normalisers.
fn go2_sized_checkpoint(seed: u64) -> PolicyCheckpoint {
    let weights = MlpWeights::init(48, &[256, 256, 256], 12, seed).unwrap();
    let input = InputLayout::new(vec![
        FeatureGroup::normalised("state", 40),
        FeatureGroup::raw("contact", 4),
        FeatureGroup::raw("phase", 4),
    ])
    .unwrap();
    let output = OutputLayout::new(
        (0..12).map(|j| format!("joint{j}")).collect(),
        ActionKind::Torque,
    )
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 1);
    let mean = (0..48)
        .map(|j| {
            if j < 40 {
                rng.gen_range(-1.0..1.0)
            } else {
                0.0
            }
        })
        .collect();
    let std = (0..48)
        .map(|j| if j < 40 { rng.gen_range(0.1..3.0) } else { 1.0 })
        .collect();
    let input_norm = Normaliser::from_parts(mean, std).unwrap();
    let target_norm = Normaliser::from_parts(
        (0..12).map(|_| rng.gen_range(-5.0..5.0)).collect(),
        (0..12).map(|_| rng.gen_range(0.5..10.0)).collect(),
    )
    .unwrap();
    PolicyCheckpoint::new(
        weights,
        input,
        output,
        input_norm,
        target_norm,
        TrainingMetadata::default(),
    )
    .unwrap()
}

#[test]
fn own_forward_matches_dfdx_within_1e_5() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    // The paper's network, and odd widths that exercise every remainder path.
    for (input, hidden, output) in [
        (48, vec![256, 256, 256], 12),
        (13, vec![37, 9], 5),
        (3, vec![], 1),
    ] {
        let weights = MlpWeights::init(input, &hidden, output, 17).unwrap();
        let rows = 16;
        let x = random_rows(&mut rng, rows * input);
        let reference = dfdx_forward(&weights, &x, rows).unwrap();
        let ckpt = PolicyCheckpoint::new(
            weights,
            InputLayout::new(vec![FeatureGroup::normalised("x", input)]).unwrap(),
            OutputLayout::new(
                (0..output).map(|j| format!("u{j}")).collect(),
                ActionKind::Pd,
            )
            .unwrap(),
            Normaliser::identity(input),
            Normaliser::identity(output),
            TrainingMetadata::default(),
        )
        .unwrap();
        let mut fast = Policy::new(&ckpt);
        let mut portable = Policy::new(&ckpt);
        portable.use_portable_kernel();
        for policy in [&mut fast, &mut portable] {
            let mut y = vec![0.0f32; output];
            let mut worst = 0.0f32;
            for r in 0..rows {
                policy.network_forward(&x[r * input..(r + 1) * input], &mut y);
                for (a, b) in y.iter().zip(&reference[r * output..(r + 1) * output]) {
                    worst = worst.max((a - b).abs() / b.abs().max(1.0));
                }
            }
            assert!(
                worst < 1e-5,
                "{input}-{hidden:?}-{output}: max deviation {worst}"
            );
        }
        assert!(
            reference.iter().any(|v| v.abs() > 1e-3),
            "degenerate reference"
        );
    }
}

#[test]
fn act_applies_both_normalisers() {
    let ckpt = go2_sized_checkpoint(5);
    let mut policy = Policy::new(&ckpt);
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let obs: Vec<f64> = (0..48).map(|_| rng.gen_range(-2.0..2.0)).collect();
    let z: Vec<f32> = obs
        .iter()
        .enumerate()
        .map(|(j, &x)| {
            ((x - ckpt.input_normaliser.mean()[j]) / ckpt.input_normaliser.std()[j]) as f32
        })
        .collect();
    let net = dfdx_forward(&ckpt.weights, &z, 1).unwrap();
    let mut action = vec![0.0; 12];
    policy.act(&obs, &mut action);
    for (j, (&u, &n)) in action.iter().zip(&net).enumerate() {
        let expected =
            n as f64 * ckpt.target_normaliser.std()[j] + ckpt.target_normaliser.mean()[j];
        assert!(
            (u - expected).abs() < 1e-4 * expected.abs().max(1.0),
            "action {j}"
        );
    }
    assert!(matches!(
        policy.try_act(&obs[..47], &mut action),
        Err(PolicyError::Dimension {
            expected: 48,
            got: 47,
            ..
        })
    ));
}

#[test]
fn act_does_not_allocate() {
    let mut policy = Policy::new(&go2_sized_checkpoint(1));
    let obs = vec![0.3; 48];
    let mut action = vec![0.0; 12];
    policy.act(&obs, &mut action);
    let before = allocations();
    for _ in 0..100 {
        policy.act(&obs, &mut action);
    }
    assert_eq!(allocations() - before, 0);
    assert!(action.iter().all(|a| a.is_finite()));
}

#[test]
fn saved_policy_reloads_with_bit_identical_outputs() {
    let ckpt = go2_sized_checkpoint(2);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run").join("policy");
    ckpt.save(&path).unwrap();
    let loaded = PolicyCheckpoint::load(&path).unwrap();
    assert_eq!(loaded.weights, ckpt.weights);
    assert_eq!(loaded.input_normaliser, ckpt.input_normaliser);
    assert_eq!(loaded.target_normaliser, ckpt.target_normaliser);
    assert_eq!(loaded.input_layout, ckpt.input_layout);
    assert_eq!(loaded.output_layout, ckpt.output_layout);
    let (mut a, mut b) = (Policy::new(&ckpt), Policy::load(&path).unwrap());
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let (mut ua, mut ub) = (vec![0.0; 12], vec![0.0; 12]);
    for _ in 0..50 {
        let obs: Vec<f64> = (0..48).map(|_| rng.gen_range(-3.0..3.0)).collect();
        a.act(&obs, &mut ua);
        b.act(&obs, &mut ub);
        assert!(ua.iter().zip(&ub).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}

#[test]
fn checkpoint_uses_pytorch_state_dict_names() {
    let ckpt = go2_sized_checkpoint(6);
    let dir = tempfile::tempdir().unwrap();
    ckpt.save(dir.path()).unwrap();
    let bytes = std::fs::read(dir.path().join(WEIGHTS_FILE)).unwrap();
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let shapes = [(48usize, 256usize), (256, 256), (256, 256), (256, 12)];
    for (k, (i, o)) in shapes.iter().enumerate() {
        let w = st.tensor(&format!("layers.{k}.weight")).unwrap();
        assert_eq!(w.shape(), &[*o, *i]);
        assert_eq!(w.dtype(), safetensors::Dtype::F32);
        let first = f32::from_le_bytes(w.data()[..4].try_into().unwrap());
        assert_eq!(first, ckpt.weights.layers()[k].weight[0]);
        assert_eq!(
            st.tensor(&format!("layers.{k}.bias")).unwrap().shape(),
            &[*o]
        );
    }
    assert!(st.tensor("layers.4.weight").is_err());
    assert_eq!(st.tensor("input_normaliser.std").unwrap().shape(), &[48]);
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join(DESCRIPTION_FILE)).unwrap()).unwrap();
    assert_eq!(
        json["layer_widths"],
        serde_json::json!([48, 256, 256, 256, 12])
    );
    assert_eq!(json["output_layout"]["kind"], "torque");
    assert_eq!(json["input_layout"][1]["name"], "contact");
    assert_eq!(json["input_layout"][1]["raw"], true);
}

#[test]
fn broken_checkpoints_are_reported_with_their_path() {
    let dir = tempfile::tempdir().unwrap();
    match PolicyCheckpoint::load(dir.path()) {
        Err(PolicyError::Io { path, .. }) => assert!(path.ends_with(DESCRIPTION_FILE)),
        other => panic!("expected an I/O error, got {other:?}"),
    }
    go2_sized_checkpoint(7).save(dir.path()).unwrap();
    let weights = dir.path().join(WEIGHTS_FILE);
    let bytes = std::fs::read(&weights).unwrap();
    std::fs::write(&weights, &bytes[..bytes.len() / 2]).unwrap();
    match PolicyCheckpoint::load(dir.path()) {
        Err(e @ PolicyError::Checkpoint { .. }) => {
            assert!(e.to_string().contains(WEIGHTS_FILE), "{e}")
        }
        other => panic!("expected a checkpoint error, got {other:?}"),
    }
    // A description whose widths disagree with the stored tensors.
    go2_sized_checkpoint(7).save(dir.path()).unwrap();
    let desc = dir.path().join(DESCRIPTION_FILE);
    let text = std::fs::read_to_string(&desc).unwrap();
    let edited = text.replacen("256", "255", 1);
    std::fs::write(&desc, edited).unwrap();
    let err = PolicyCheckpoint::load(dir.path()).unwrap_err().to_string();
    assert!(err.contains("layers.0.weight"), "{err}");
}

#[test]
fn normaliser_fits_training_rows_only_and_keeps_raw_features() {
    // Columns: a normalised feature, a raw flag, a constant feature.
    let data = [1.0, 1.0, 5.0, 3.0, 0.0, 5.0, 100.0, 1.0, 5.0];
    let n = Normaliser::fit(&data, &[false, true, false], &[0, 1], 1e-3).unwrap();
    assert_eq!(n.mean(), &[2.0, 0.0, 5.0]);
    assert_eq!(n.std(), &[1.0, 1.0, 1e-3]);
    assert_eq!(n.normalise_one(0, 3.0), 1.0);
    assert_eq!(n.normalise_one(1, 1.0), 1.0);
    assert_eq!(n.denormalise_one(0, n.normalise_one(0, 42.0)), 42.0);
    assert!(matches!(
        Normaliser::fit(&data, &[false; 3], &[5], 1e-3),
        Err(PolicyError::Dimension { .. })
    ));
    assert!(Normaliser::from_parts(vec![0.0], vec![0.0]).is_err());
}

#[test]
fn layouts_describe_slots_and_reject_duplicates() {
    let l = InputLayout::new(vec![
        FeatureGroup::normalised("base", 6),
        FeatureGroup::raw("gait", 3),
        FeatureGroup::normalised("velocity", 3),
    ])
    .unwrap();
    assert_eq!(l.width(), 12);
    assert_eq!(l.range("gait"), Some(6..9));
    assert_eq!(l.range("phase"), None);
    assert_eq!(l.raw_mask().iter().filter(|r| **r).count(), 3);
    let json = serde_json::to_string(&l).unwrap();
    assert_eq!(serde_json::from_str::<InputLayout>(&json).unwrap(), l);
    let dup = vec![FeatureGroup::raw("a", 1), FeatureGroup::raw("a", 2)];
    assert!(InputLayout::new(dup.clone()).is_err());
    assert!(serde_json::from_str::<InputLayout>(&serde_json::to_string(&dup).unwrap()).is_err());
    assert!(OutputLayout::new(vec!["j".into(), "j".into()], ActionKind::Pd).is_err());
    assert_eq!(serde_json::to_string(&ActionKind::Pd).unwrap(), "\"pd\"");
}
