//! Dataset format: schema layout, exact parquet round trip, deterministic merge, inspect counts,
//! error messages naming the missing column.

use std::path::Path;
use std::sync::Arc;

use gaitlab::dataset::{
    foot_labels, inspect, ColumnFrame, ColumnRole, Dataset, DatasetError, DatasetSchema,
    DatasetWriter, PdGains, RowValues, SampleState, SchemaSpec, PARQUET_FILE, SIDECAR_FILE,
};
use gaitlab::goal::{preset, FeatureScaling, FootSwitch, GoalBlock, GoalInputs};
use gaitlab::policy::ActionKind;
use gaitlab::robot::StateLayout;
use gaitlab::sim::RobotState;
use nalgebra::{DVector, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

fn go2_joints() -> Vec<String> {
    let mut out = Vec::new();
    for leg in ["FL", "FR", "RL", "RR"] {
        for j in ["hip", "thigh", "calf"] {
            out.push(format!("{leg}_{j}_joint"));
        }
    }
    out
}

fn spec() -> SchemaSpec {
    let joints = go2_joints();
    let n = joints.len();
    SchemaSpec {
        robot: "go2".into(),
        joints,
        feet: foot_labels(&["FL_foot", "FR_foot", "RL_foot", "RR_foot"].map(String::from)),
        gaits: vec!["trot".into(), "jump".into()],
        goal_blocks: vec![
            GoalBlock::Contact { horizon: 2 },
            GoalBlock::Velocity,
            GoalBlock::Gait,
            GoalBlock::Phase,
        ],
        gains: PdGains {
            kp: (0..n).map(|j| 20.0 + j as f64).collect(),
            kd: vec![0.5; n],
        },
        state_layout: Default::default(),
    }
}

fn schema() -> Arc<DatasetSchema> {
    Arc::new(DatasetSchema::new(spec()).unwrap())
}

/// One recorded row with owned buffers (what a rollout would produce at one tick).
#[derive(Clone)]
struct Row {
    rollout: u32,
    segment: u32,
    t: f64,
    gait: usize,
    perturbed: bool,
    state: SampleState,
    tau: Vec<f64>,
    goals: Vec<f64>,
}

impl Row {
    fn values(&self) -> RowValues<'_> {
        RowValues {
            rollout: self.rollout,
            segment: self.segment,
            t: self.t,
            gait: self.gait,
            perturbed: self.perturbed,
            state: &self.state,
            tau: &self.tau,
            goals: &self.goals,
        }
    }
}

/// Rollout `r`: gait r % 2, perturbed when r % 3 == 2, 3 + r rows, random values.
fn rollout_rows(schema: &DatasetSchema, r: u32) -> Vec<Row> {
    let mut rng = ChaCha8Rng::seed_from_u64(1000 + r as u64);
    let (nj, nf) = (schema.n_joints(), schema.n_feet());
    (0..3 + r as usize)
        .map(|k| {
            let mut s = SampleState::zeros(nj, nf);
            s.base_z = rng.gen_range(0.2..0.4);
            s.base_quat = [rng.gen(), rng.gen(), rng.gen(), rng.gen()];
            s.gravity_b = [rng.gen(), rng.gen(), -rng.gen::<f64>()];
            s.base_lin_vel_b = [rng.gen(), rng.gen(), rng.gen()];
            s.base_ang_vel_b = [rng.gen(), rng.gen(), rng.gen()];
            s.q.iter_mut().for_each(|v| *v = rng.gen_range(-1.0..1.0));
            s.dq.iter_mut()
                .for_each(|v| *v = rng.gen_range(-10.0..10.0));
            s.feet_b
                .iter_mut()
                .for_each(|p| *p = [rng.gen(), rng.gen(), -rng.gen::<f64>()]);
            s.contact.iter_mut().for_each(|c| *c = rng.gen());
            Row {
                rollout: r,
                segment: (k / 3) as u32,
                t: k as f64 * 0.02,
                gait: (r % 2) as usize,
                perturbed: r % 3 == 2,
                state: s,
                tau: (0..nj).map(|_| rng.gen_range(-30.0..30.0)).collect(),
                goals: (0..schema.goal_width()).map(|_| rng.gen()).collect(),
            }
        })
        .collect()
}

fn write_sequential(schema: &Arc<DatasetSchema>, rollouts: &[u32], dir: &Path) -> Vec<Row> {
    let mut w = DatasetWriter::new(schema.clone());
    let mut all = Vec::new();
    for &r in rollouts {
        for row in rollout_rows(schema, r) {
            w.push_row(&row.values()).unwrap();
            all.push(row);
        }
    }
    w.finish(dir).unwrap();
    all
}

fn bytes(dir: &Path) -> (Vec<u8>, Vec<u8>) {
    (
        std::fs::read(dir.join(PARQUET_FILE)).unwrap(),
        std::fs::read(dir.join(SIDECAR_FILE)).unwrap(),
    )
}

#[test]
fn schema_lists_columns_in_order_with_units_and_roles() {
    let s = schema();
    let names = s.names();
    assert_eq!(
        &names[..10],
        &[
            "rollout",
            "segment",
            "t",
            "gait",
            "perturbed",
            "base_z",
            "base_quat_x",
            "base_quat_y",
            "base_quat_z",
            "base_quat_w"
        ]
    );
    // ids 5, state 1+4+3+3+3+12+12+12+4, actions 24, goals 2*4*5 + 3 + 2 + 1.
    assert_eq!(names.len(), 5 + 54 + 24 + 46);
    assert_eq!(s.columns_with_role(ColumnRole::Goal).len(), 46);
    assert_eq!(s.goal_width(), 46);
    let col = |n: &str| s.column(n).unwrap();
    assert_eq!(col("foot_RL_b_z").unit, "m");
    assert_eq!(col("dq_FR_calf_joint").unit, "rad/s");
    assert_eq!(col("tau_FL_hip_joint").role, ColumnRole::Action);
    assert_eq!(col("contact_RR").scaling, FeatureScaling::Raw);
    assert_eq!(col("goal_contact1_FR_target_y").unit, "m");
    assert_eq!(col("goal_contact0_FL_time").unit, "s");
    assert_eq!(col("goal_gait_jump").scaling, FeatureScaling::Raw);
    let pos = |n: &str| s.position(n).unwrap();
    assert!(pos("contact_RR") < pos("tau_FL_hip_joint"));
    assert!(pos("qpd_RR_calf_joint") < pos("goal_contact0_FL_mode"));

    // Paper Go2 state: gravity 3 + q 12 + v 18 + feet 12.
    let state = s.policy_state_features();
    assert_eq!(state.len(), 45);
    assert_eq!(state[0].name, "gravity_b_x");
    assert_eq!(state[15].name, "base_lin_vel_b_x");
    assert!(state.iter().all(|f| s.column(&f.name).is_some()));
    assert_eq!(s.action_columns(ActionKind::Pd)[0], "qpd_FL_hip_joint");

    // Horizon-1 contact goal reads the first switch of the stored two.
    let con = s.goal_features(&preset("vel_gait_con").unwrap()).unwrap();
    assert_eq!(con.len(), 26);
    match s.goal_features(&[GoalBlock::Contact { horizon: 3 }]) {
        Err(DatasetError::GoalNotStored { column, .. }) => {
            assert_eq!(column, "goal_contact2_FL_mode")
        }
        other => panic!("expected GoalNotStored, got {other:?}"),
    }
}

/// Bolt with the upstream layout and the next-touchdown block: the paper's biped widths.
#[test]
fn bolt_upstream_layout_has_the_paper_widths_and_generic_sidecars_do_not_change() {
    let bolt = SchemaSpec {
        robot: "bolt".into(),
        joints: ["FL_HAA", "FL_HFE", "FL_KFE", "FR_HAA", "FR_HFE", "FR_KFE"]
            .map(String::from)
            .to_vec(),
        feet: foot_labels(&["FL_FOOT", "FR_FOOT"].map(String::from)),
        gaits: vec!["run".into(), "walk".into()],
        goal_blocks: vec![
            GoalBlock::Contact { horizon: 2 },
            GoalBlock::Velocity,
            GoalBlock::Gait,
            GoalBlock::Phase,
            GoalBlock::NextTouchdown,
        ],
        gains: PdGains {
            kp: vec![2.0; 6],
            kd: vec![0.1; 6],
        },
        state_layout: StateLayout::BoltUpstream,
    };
    let s = DatasetSchema::new(bolt.clone()).unwrap();
    let state = s.policy_state_features();
    // q[2:] 11 + v 12 + feet - base 6 + contact phase 2.
    assert_eq!(state.len(), 31);
    let names: Vec<&str> = state.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(
        &names[..6],
        &[
            "base_z",
            "base_quat_x",
            "base_quat_y",
            "base_quat_z",
            "base_quat_w",
            "q_FL_HAA"
        ]
    );
    assert_eq!(names[11], "base_lin_vel_b_x");
    assert_eq!(names[17], "dq_FL_HAA");
    assert_eq!(
        &names[23..26],
        &["foot_FL_w_x", "foot_FL_w_y", "foot_FL_w_z"]
    );
    assert_eq!(&names[29..], &["plan_contact_FL", "plan_contact_FR"]);
    assert!(state.iter().all(|f| s.column(&f.name).is_some()));
    assert_eq!(
        s.column("plan_contact_FR").unwrap().scaling,
        FeatureScaling::Raw
    );
    assert_eq!(s.column("foot_FR_w_z").unwrap().frame, ColumnFrame::World);
    assert_eq!(
        s.column("goal_next_touchdown_w_y").unwrap().frame,
        ColumnFrame::World
    );
    assert_eq!(s.column("goal_next_touchdown_time").unwrap().unit, "s");
    use GoalBlock::*;
    let width = |blocks: &[GoalBlock]| state.len() + s.goal_features(blocks).unwrap().len();
    assert_eq!(width(&[NextTouchdown]), 35, "Con.");
    assert_eq!(
        width(&[NextTouchdown, Gait]),
        37,
        "Con.+Gait (one-hot gait)"
    );
    assert_eq!(width(&[Velocity, Gait, Phase]), 37, "Vel.+Gait");
    assert_eq!(width(&[Velocity, NextTouchdown]), 38, "Vel.+Con.");
    assert_eq!(s.goal_width(), 2 * 2 * 5 + 3 + 2 + 1 + 4);

    // A dataset without the optional block: asking for it names the missing column.
    let mut plain = bolt;
    plain.goal_blocks.pop();
    let p = DatasetSchema::new(plain).unwrap();
    assert!(matches!(
        p.goal_features(&[NextTouchdown]),
        Err(DatasetError::GoalNotStored {
            block: "next_touchdown",
            ..
        })
    ));
    // The generic layout adds no column and is kept out of the sidecar JSON (Go2 datasets
    // are written exactly as before layouts existed); a non-generic one is recorded.
    let go2 = DatasetSchema::new(spec()).unwrap();
    assert!(go2.column("plan_contact_FL").is_none() && go2.column("foot_FL_w_x").is_none());
    assert!(!serde_json::to_string(go2.spec())
        .unwrap()
        .contains("state_layout"));
    let json = serde_json::to_string(p.spec()).unwrap();
    assert!(
        json.contains("\"state_layout\":\"bolt_upstream\""),
        "{json}"
    );
    let back: SchemaSpec = serde_json::from_str(&json).unwrap();
    assert_eq!(back.state_layout, StateLayout::BoltUpstream);
}

#[test]
fn schema_rejects_bad_specs() {
    let mut dup = spec();
    dup.gaits = vec!["trot".into(), "trot".into()];
    match DatasetSchema::new(dup) {
        Err(DatasetError::DuplicateColumn { column }) => assert_eq!(column, "goal_gait_trot"),
        other => panic!("expected DuplicateColumn, got {other:?}"),
    }
    let mut gains = spec();
    gains.gains.kp[3] = 0.0;
    let err = DatasetSchema::new(gains).unwrap_err().to_string();
    assert!(err.contains("FR_hip_joint"), "{err}");
    let mut short = spec();
    short.gains.kd.pop();
    assert!(matches!(
        DatasetSchema::new(short),
        Err(DatasetError::InvalidSpec {
            field: "gains.kd",
            ..
        })
    ));
    assert_eq!(
        foot_labels(&["FL_FOOT".to_string(), "foot".to_string()]),
        vec!["FL".to_string(), "foot".to_string()]
    );
}

#[test]
fn write_then_read_is_exact_and_in_schema_order() {
    let tmp = tempfile::tempdir().unwrap();
    let s = schema();
    let rows = write_sequential(&s, &[0, 1, 2, 3], tmp.path());
    let ds = Dataset::open(tmp.path()).unwrap();
    assert_eq!(ds.n_rows(), rows.len());
    // The parquet file's own path opens the same dataset.
    let same = Dataset::open(&tmp.path().join(PARQUET_FILE)).unwrap();
    assert!(same.frame().equals(ds.frame()));
    let file_names: Vec<String> = ds
        .frame()
        .get_column_names()
        .iter()
        .map(|n| n.to_string())
        .collect();
    assert_eq!(file_names, s.names());
    assert_eq!(ds.rollout_ids().unwrap(), vec![0, 1, 2, 3]);

    let all: Vec<&str> = s.names().into_iter().filter(|n| *n != "gait").collect();
    let (m, nr, nc) = ds.matrix::<f64, _>(&all).unwrap();
    assert_eq!((nr, nc), (rows.len(), all.len()));
    let gains = s.gains();
    for (i, row) in rows.iter().enumerate() {
        let st = &row.state;
        let mut expected = vec![
            row.rollout as f64,
            row.segment as f64,
            row.t,
            if row.perturbed { 1.0 } else { 0.0 },
            st.base_z,
        ];
        expected.extend(st.base_quat);
        expected.extend(st.gravity_b);
        expected.extend(st.base_lin_vel_b);
        expected.extend(st.base_ang_vel_b);
        expected.extend(&st.q);
        expected.extend(&st.dq);
        expected.extend(st.feet_b.iter().flatten());
        expected.extend(st.contact.iter().map(|&c| if c { 1.0 } else { 0.0 }));
        expected.extend(&row.tau);
        for (j, tau) in row.tau.iter().enumerate() {
            expected.push(st.q[j] + (tau + gains.kd[j] * st.dq[j]) / gains.kp[j]);
        }
        expected.extend(&row.goals);
        let got = &m[i * nc..(i + 1) * nc];
        for (c, (g, e)) in got.iter().zip(&expected).enumerate() {
            assert_eq!(g.to_bits(), e.to_bits(), "row {i} column {}", all[c]);
        }
        // τ = kp (q_d − q) − kd q̇ holds for the stored target.
        let qpd0 = got[all.iter().position(|n| *n == "qpd_FL_hip_joint").unwrap()];
        let tau0 = gains.kp[0] * (qpd0 - st.q[0]) - gains.kd[0] * st.dq[0];
        assert!((tau0 - row.tau[0]).abs() < 1e-9);
    }
    let gaits = ds.gait_indices().unwrap();
    assert!(gaits.iter().zip(&rows).all(|(g, r)| *g == r.gait));

    // The sidecar is plain JSON with units per column.
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join(SIDECAR_FILE)).unwrap())
            .unwrap();
    assert_eq!(side["rows"], rows.len());
    assert_eq!(side["spec"]["gaits"][1], "jump");
    assert_eq!(side["columns"][2]["name"], "t");
    assert_eq!(side["columns"][2]["unit"], "s");

    // f32 matrices for training, and filters.
    let state: Vec<String> = s
        .policy_state_features()
        .into_iter()
        .map(|f| f.name)
        .collect();
    let (m32, nr, nc) = ds.matrix::<f32, _>(&state).unwrap();
    assert_eq!((nr, nc), (rows.len(), 45));
    assert_eq!(m32[45], rows[1].state.gravity_b[0] as f32);
    let jump = ds.filter_gait("jump").unwrap();
    let n_jump = rows.iter().filter(|r| r.gait == 1).count();
    assert_eq!(jump.n_rows(), n_jump);
    assert_eq!(jump.rollout_ids().unwrap(), vec![1, 3]);
    let val = ds.filter_rollouts(&[2]).unwrap();
    assert_eq!(val.n_rows(), 5);
    assert_eq!(val.sidecar().rollouts, 1);
    assert!(matches!(
        ds.filter_gait("gallop"),
        Err(DatasetError::UnknownGait { .. })
    ));
}

#[test]
fn merged_file_is_bit_identical_for_any_interleaving_and_thread_count() {
    let s = schema();
    let ids: Vec<u32> = (0..7).collect();
    let reference = tempfile::tempdir().unwrap();
    write_sequential(&s, &ids, reference.path());
    let want = bytes(reference.path());

    // One writer per rollout on rayon pools of 1 and 3 threads, merged in completion order
    // or reversed.
    for threads in [1, 3] {
        for reverse in [false, true] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut parts: Vec<DatasetWriter> = pool.install(|| {
                ids.par_iter()
                    .map(|&r| {
                        let mut w = DatasetWriter::new(s.clone());
                        for row in rollout_rows(&s, r) {
                            w.push_row(&row.values()).unwrap();
                        }
                        w
                    })
                    .collect()
            });
            if reverse {
                parts.reverse();
            }
            let dir = tempfile::tempdir().unwrap();
            DatasetWriter::merge_all(s.clone(), parts)
                .unwrap()
                .finish(dir.path())
                .unwrap();
            assert!(
                bytes(dir.path()) == want,
                "{threads} threads, reverse {reverse}"
            );
        }
    }

    // Two workers, each interleaving the ticks of its rollouts, merged in either order.
    for flip in [false, true] {
        let mut a = DatasetWriter::new(s.clone());
        let mut b = DatasetWriter::new(s.clone());
        let per: Vec<Vec<Row>> = ids.iter().map(|&r| rollout_rows(&s, r)).collect();
        let longest = per.iter().map(Vec::len).max().unwrap();
        for k in 0..longest {
            for (r, rows) in per.iter().enumerate().rev() {
                if let Some(row) = rows.get(k) {
                    let w = if (r % 2 == 0) != flip { &mut a } else { &mut b };
                    w.push_row(&row.values()).unwrap();
                }
            }
        }
        let (first, second) = if flip { (b, a) } else { (a, b) };
        let mut merged = first;
        merged.merge(second).unwrap();
        let dir = tempfile::tempdir().unwrap();
        merged.finish(dir.path()).unwrap();
        assert!(bytes(dir.path()) == want, "interleaved, flip {flip}");
    }

    // A different row set changes the bytes (the comparison is not vacuous).
    let other = tempfile::tempdir().unwrap();
    write_sequential(&s, &ids[..6], other.path());
    assert!(bytes(other.path()).0 != want.0);
}

#[test]
fn merge_rejects_shared_rollouts_and_bad_rows() {
    let s = schema();
    let rows = rollout_rows(&s, 4);
    let mut a = DatasetWriter::new(s.clone());
    let mut b = DatasetWriter::new(s.clone());
    a.push_row(&rows[0].values()).unwrap();
    b.push_row(&rows[1].values()).unwrap();
    assert!(matches!(
        a.merge(b),
        Err(DatasetError::DuplicateRollout { rollout: 4 })
    ));

    let mut other_spec = spec();
    other_spec.gaits.push("pace".into());
    let c = DatasetWriter::new(Arc::new(DatasetSchema::new(other_spec).unwrap()));
    assert!(matches!(a.merge(c), Err(DatasetError::MergeSchema)));

    let mut bad = rows[2].clone();
    bad.tau.pop();
    match a.push_row(&bad.values()) {
        Err(DatasetError::RowWidth {
            field,
            expected,
            got,
        }) => assert_eq!((field, expected, got), ("tau", 12, 11)),
        other => panic!("expected RowWidth, got {other:?}"),
    }
    let mut bad = rows[2].clone();
    bad.gait = 2;
    assert!(matches!(
        a.push_row(&bad.values()),
        Err(DatasetError::UnknownGait { .. })
    ));
    assert_eq!(a.len(), 1);
}

#[test]
fn inspect_counts_rows_rollouts_gaits_and_perturbed() {
    let tmp = tempfile::tempdir().unwrap();
    let s = schema();
    // Rollouts 0..6 have 3..8 rows; odd ones jump; 2 and 5 are perturbed.
    let rows = write_sequential(&s, &[0, 1, 2, 3, 4, 5], tmp.path());
    let rep = inspect(tmp.path()).unwrap();
    assert_eq!(rep.rows, 3 + 4 + 5 + 6 + 7 + 8);
    assert_eq!(rep.rollouts, 6);
    assert_eq!(rep.gaits[0].gait, "trot");
    assert_eq!((rep.gaits[0].rows, rep.gaits[0].rollouts), (3 + 5 + 7, 3));
    assert_eq!((rep.gaits[1].rows, rep.gaits[1].rollouts), (4 + 6 + 8, 3));
    assert_eq!(rep.perturbed_rollouts, 2);
    assert_eq!(rep.perturbed_rows, 5 + 8);
    assert!((rep.perturbed_share() - 13.0 / 33.0).abs() < 1e-12);

    let t = rep.column("t").unwrap();
    assert_eq!(t.min, 0.0);
    assert!((t.max - 7.0 * 0.02).abs() < 1e-12);
    let ts: Vec<f64> = rows.iter().map(|r| r.t).collect();
    let mean = ts.iter().sum::<f64>() / ts.len() as f64;
    let std = (ts.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / ts.len() as f64).sqrt();
    assert!((t.mean - mean).abs() < 1e-12 && (t.std - std).abs() < 1e-12);
    assert!(rep.column("gait").is_none());
    assert_eq!(rep.columns.len(), s.columns().len() - 1);

    let text = rep.to_string();
    assert!(text.contains("rows      33"), "{text}");
    assert!(text.contains("jump"));
    assert!(text.contains("goal_phase"));
}

#[test]
fn a_missing_column_error_names_it() {
    use polars::prelude::{ParquetReader, ParquetWriter, SerReader};
    let tmp = tempfile::tempdir().unwrap();
    let s = schema();
    write_sequential(&s, &[0, 1], tmp.path());
    let ds = Dataset::open(tmp.path()).unwrap();
    let err = ds
        .matrix::<f32, _>(&["q_FL_hip_joint", "q_FL_knee"])
        .unwrap_err();
    assert!(err.to_string().contains("`q_FL_knee`"), "{err}");

    // Drop a column from the parquet file behind the sidecar's back.
    let path = tmp.path().join(PARQUET_FILE);
    let frame = ParquetReader::new(std::fs::File::open(&path).unwrap())
        .finish()
        .unwrap();
    let mut frame = frame.drop("dq_RL_thigh_joint").unwrap();
    ParquetWriter::new(std::fs::File::create(&path).unwrap())
        .finish(&mut frame)
        .unwrap();
    match Dataset::open(tmp.path()) {
        Err(e @ DatasetError::MissingColumn { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains("`dq_RL_thigh_joint`"), "{msg}");
            assert!(msg.contains(PARQUET_FILE), "{msg}");
        }
        other => panic!("expected MissingColumn, got {other:?}"),
    }
}

#[test]
fn sample_state_expresses_feet_and_gravity_in_the_base_frame() {
    let yaw = UnitQuaternion::from_euler_angles(0.0, 0.3, std::f64::consts::FRAC_PI_2);
    let c = yaw.quaternion().coords;
    let base = Vector3::new(1.0, 2.0, 0.3);
    let mut q = DVector::zeros(7 + 12);
    q.rows_mut(0, 3).copy_from(&base);
    q[3] = c.x;
    q[4] = c.y;
    q[5] = c.z;
    q[6] = c.w;
    q[7 + 4] = 0.7;
    let mut v = DVector::zeros(6 + 12);
    v[0] = 0.5;
    v[5] = -0.2;
    v[6 + 11] = 3.0;
    let foot_b = Vector3::new(0.19, 0.05, -0.28);
    let state = RobotState {
        t: 0.1,
        floating_base: true,
        q,
        v,
        foot_pos: vec![base + yaw * foot_b; 4],
        contact: vec![true, false, true, false],
        contact_force: vec![0.0; 4],
    };
    let s = SampleState::from_state(&state);
    assert_eq!(s.base_z, 0.3);
    // Order [x, y, z, w] (the state renormalises, hence the tolerance).
    for (a, b) in s.base_quat.iter().zip([c.x, c.y, c.z, c.w]) {
        assert!((a - b).abs() < 1e-12, "{:?}", s.base_quat);
    }
    assert_eq!(s.q[4], 0.7);
    assert_eq!(s.dq[11], 3.0);
    assert_eq!(s.base_lin_vel_b, [0.5, 0.0, 0.0]);
    assert_eq!(s.base_ang_vel_b, [0.0, 0.0, -0.2]);
    for (a, b) in s.feet_b[2].iter().zip(foot_b.iter()) {
        assert!((a - b).abs() < 1e-12);
    }
    // Pitched by 0.3 rad: gravity in base = R^T (0, 0, -1).
    let g = yaw.inverse() * Vector3::new(0.0, 0.0, -1.0);
    assert!((s.gravity_b[0] - g.x).abs() < 1e-12 && (s.gravity_b[0] - 0.3f64.sin()).abs() < 1e-12);
    assert_eq!(s.contact, vec![true, false, true, false]);
    let mut small = SampleState::zeros(6, 2);
    assert!(matches!(
        small.fill_from(&state),
        Err(DatasetError::RowWidth { field: "q", .. })
    ));
}

#[test]
fn goals_are_written_in_the_schema_column_order() {
    let s = schema();
    // Foot i: switch k lands (k even) or lifts off, at 0.1 (k + 1) + 0.01 i s.
    let switches: Vec<Vec<FootSwitch>> = (0..4)
        .map(|i| {
            (0..2)
                .map(|k| FootSwitch {
                    in_contact_after: k % 2 == 0,
                    target_base: if k % 2 == 0 {
                        [0.2 + i as f64, 0.1, -0.3]
                    } else {
                        [0.0; 3]
                    },
                    time_to_switch: 0.1 * (k + 1) as f64 + 0.01 * i as f64,
                })
                .collect()
        })
        .collect();
    let inputs = GoalInputs {
        switches: &switches,
        command: [0.4, -0.1, 0.2],
        gait_index: 1,
        n_gaits: 2,
        phase: 0.75,
        base_orientation: nalgebra::UnitQuaternion::identity(),
    };
    let mut goals = vec![0.0; s.goal_width()];
    s.write_goals(&inputs, &mut goals).unwrap();
    let goal_cols: Vec<&str> = s
        .columns_with_role(ColumnRole::Goal)
        .into_iter()
        .map(|c| c.name.as_str())
        .collect();
    let at = |n: &str| goals[goal_cols.iter().position(|c| *c == n).unwrap()];
    assert_eq!(at("goal_contact0_RL_mode"), 1.0);
    assert_eq!(at("goal_contact0_RL_target_x"), 2.2);
    assert_eq!(at("goal_contact1_RL_mode"), 0.0);
    assert_eq!(at("goal_contact1_FR_time"), 0.2 + 0.01);
    assert_eq!(at("goal_cmd_vy"), -0.1);
    assert_eq!((at("goal_gait_trot"), at("goal_gait_jump")), (0.0, 1.0));
    assert_eq!(at("goal_phase"), 0.75);

    let three_feet = &switches[..3];
    let bad = GoalInputs {
        switches: three_feet,
        ..inputs
    };
    assert!(matches!(
        s.write_goals(&bad, &mut goals),
        Err(DatasetError::RowWidth {
            expected: 4,
            got: 3,
            ..
        })
    ));
    let one_switch: Vec<Vec<FootSwitch>> = switches.iter().map(|f| f[..1].to_vec()).collect();
    let short = GoalInputs {
        switches: &one_switch,
        ..inputs
    };
    assert!(matches!(
        s.write_goals(&short, &mut goals),
        Err(DatasetError::Goal(_))
    ));
}

#[test]
fn truncation_keeps_the_first_rows_in_file_order() {
    let s = schema();
    // Rollouts pushed out of order: the cut follows the finished file's order (by rollout).
    let mut w = DatasetWriter::new(s.clone());
    for r in [3u32, 1, 0, 2] {
        for row in rollout_rows(&s, r) {
            w.push_row(&row.values()).unwrap();
        }
    }
    // Rollouts 0 and 1 (3 + 4 rows) and the first 2 of rollout 2's 5.
    w.truncate(9);
    assert_eq!(w.len(), 9);
    let got = tempfile::tempdir().unwrap();
    w.finish(got.path()).unwrap();

    let mut want = DatasetWriter::new(s.clone());
    let kept: Vec<Row> = [0u32, 1]
        .iter()
        .flat_map(|&r| rollout_rows(&s, r))
        .chain(rollout_rows(&s, 2).into_iter().take(2))
        .collect();
    for row in &kept {
        want.push_row(&row.values()).unwrap();
    }
    let dir = tempfile::tempdir().unwrap();
    want.finish(dir.path()).unwrap();
    assert!(bytes(got.path()) == bytes(dir.path()));

    // Asking for more rows than there are keeps them all.
    let mut all = DatasetWriter::new(s.clone());
    for row in rollout_rows(&s, 0) {
        all.push_row(&row.values()).unwrap();
    }
    all.truncate(100);
    assert_eq!(all.len(), 3);
}
