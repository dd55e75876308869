//! `gaitlab dataset policy-error`'s numbers: a policy's open-loop torque error on recorded rows,
//! binned by gait and phase and split into training and held-out rollouts, checked against a
//! policy whose action is known exactly (a constant).

use std::sync::Arc;

use gaitlab::dataset::{
    foot_labels, Dataset, DatasetSchema, DatasetWriter, PdGains, RowValues, SampleState, SchemaSpec,
};
use gaitlab::eval::open_loop::{open_loop_error, RolloutPart};
use gaitlab::goal::GoalBlock;
use gaitlab::policy::{
    ActionKind, FeatureGroup, InputLayout, LayerWeights, MlpWeights, Normaliser, OutputLayout,
    PolicyCheckpoint, TrainingMetadata,
};

const ACTION: f64 = 1.5;

fn schema() -> Arc<DatasetSchema> {
    let joints: Vec<String> = ["hip", "knee"].iter().map(|j| format!("L_{j}")).collect();
    Arc::new(
        DatasetSchema::new(SchemaSpec {
            robot: "toy".into(),
            joints,
            feet: foot_labels(&["L_foot".to_string()]),
            gaits: vec!["trot".into(), "jump".into()],
            goal_blocks: vec![GoalBlock::Velocity, GoalBlock::Gait, GoalBlock::Phase],
            gains: PdGains {
                kp: vec![3.0, 12.0],
                kd: vec![0.5, 0.5],
            },
            state_layout: Default::default(),
        })
        .unwrap(),
    )
}

/// Rollout r, tick k: gait r % 2, restarted when r >= 2, t = 0.1 k, phase 0.13 k mod 1 and
/// torques that make the constant policy's error known.
fn tau(r: u32, k: usize) -> [f64; 2] {
    [r as f64 - k as f64 * 0.5, 2.0 * k as f64 - 3.0]
}

fn phase(k: usize) -> f64 {
    (0.13 * k as f64).fract()
}

#[test]
fn open_loop_error_bins_rows_by_gait_phase_and_split() {
    let schema = schema();
    let phase_col = schema
        .goal_features(&schema.spec().goal_blocks)
        .unwrap()
        .iter()
        .position(|f| f.name == "goal_phase")
        .unwrap();
    let mut w = DatasetWriter::new(schema.clone());
    let state = SampleState::zeros(schema.n_joints(), schema.n_feet());
    let mut goals = vec![0.0; schema.goal_width()];
    for r in 0..4u32 {
        for k in 0..8 {
            goals[phase_col] = phase(k);
            w.push_row(&RowValues {
                rollout: r,
                segment: 0,
                t: 1.0 + 0.1 * k as f64,
                gait: (r % 2) as usize,
                perturbed: r >= 2,
                state: &state,
                tau: &tau(r, k),
                goals: &goals,
            })
            .unwrap();
        }
    }
    let dir = tempfile::tempdir().unwrap();
    w.finish(dir.path()).unwrap();
    let ds = Dataset::open(dir.path()).unwrap();

    // One layer with zero weights: the output is the target normaliser's mean, ACTION.
    let weights = MlpWeights::new(vec![LayerWeights {
        inputs: 1,
        outputs: 2,
        weight: vec![0.0; 2],
        bias: vec![0.0; 2],
    }])
    .unwrap();
    let metadata = TrainingMetadata {
        val_rollouts: vec![1, 2],
        ..TrainingMetadata::default()
    };
    let ckpt = PolicyCheckpoint::new(
        weights,
        InputLayout::new(vec![FeatureGroup::raw("goal_phase", 1)]).unwrap(),
        OutputLayout::new(
            schema.action_columns(ActionKind::Torque),
            ActionKind::Torque,
        )
        .unwrap(),
        Normaliser::identity(1),
        Normaliser::from_parts(vec![ACTION; 2], vec![1.0; 2]).unwrap(),
        metadata,
    )
    .unwrap();
    let report = open_loop_error(&ds, &ckpt, 4).unwrap();

    let err = |r: u32, k: usize| -> f64 {
        tau(r, k).iter().map(|t| (ACTION - t).abs()).sum::<f64>() / 2.0
    };
    let mean = |cells: &[(u32, usize)]| -> f64 {
        cells.iter().map(|&(r, k)| err(r, k)).sum::<f64>() / cells.len() as f64
    };
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9;

    // Everything: rollouts 0 and 3 trained, 1 and 2 held out.
    let all = |rs: &[u32]| -> Vec<(u32, usize)> {
        rs.iter()
            .flat_map(|&r| (0..8).map(move |k| (r, k)))
            .collect()
    };
    assert_eq!(report.total.0.rows, 16);
    assert_eq!(report.total.1.rows, 16);
    assert!(close(report.total.0.mean_nm, mean(&all(&[0, 3]))));
    assert!(close(report.total.1.mean_nm, mean(&all(&[1, 2]))));

    // Jump (gait 1) rows of held-out rollout 1 in phase bin [0.25, 0.5): ticks 2 and 3
    // (phase 0.26, 0.39).
    let (_, held) = report.by_phase[&(1, 1)];
    assert_eq!(held.rows, 2);
    assert!(close(held.mean_nm, mean(&[(1, 2), (1, 3)])));
    let binned: usize = report.by_phase.values().map(|(a, b)| a.rows + b.rows).sum();
    assert_eq!(binned, 32);

    // Rollout 2 (trot, held out) is a restart: t - t_start < 0.5 s for ticks 0..=4.
    let (_, early) = report.by_part[&(0, RolloutPart::RestartEarly)];
    let (_, late) = report.by_part[&(0, RolloutPart::RestartLate)];
    assert_eq!((early.rows, late.rows), (5, 3));
    assert!(close(
        early.mean_nm,
        mean(&(0..5).map(|k| (2, k)).collect::<Vec<_>>())
    ));
    let (train_nominal, _) = report.by_part[&(0, RolloutPart::Nominal)];
    assert_eq!(train_nominal.rows, 8);

    let text = report.to_string();
    assert!(
        text.contains("jump") && text.contains("restart<0.5s"),
        "{text}"
    );

    // A PD policy's error is reported as torque: kp times the target error. At q = q̇ = 0 the
    // label is τ / kp, so a constant target ACTION costs |kp ACTION − τ| per joint.
    let kp = schema.gains().kp.clone();
    let pd = PolicyCheckpoint {
        output_layout: OutputLayout::new(schema.action_columns(ActionKind::Pd), ActionKind::Pd)
            .unwrap(),
        ..ckpt
    };
    let report = open_loop_error(&ds, &pd, 4).unwrap();
    let want = all(&[0, 3])
        .iter()
        .map(|&(r, k)| {
            tau(r, k)
                .iter()
                .zip(&kp)
                .map(|(t, kp)| (kp * ACTION - t).abs())
                .sum::<f64>()
                / 2.0
        })
        .sum::<f64>()
        / 16.0;
    assert!(
        close(report.total.0.mean_nm, want),
        "{} vs {want}",
        report.total.0.mean_nm
    );
}
