//! Bolt's upstream observation (31 state features + the next-touchdown goal): the row the
//! collect path writes into the dataset, read back from parquet, must be exactly the
//! observation `PolicyController` builds online from the same simulator state with its own
//! planner — walking, then running (flight phases), with a switch in between.

use std::path::Path;
use std::sync::Arc;

use gaitlab::config::schema::{ExpertKind, ExpertSection};
use gaitlab::dataset::{Dataset, DatasetWriter, RowValues, SampleState};
use gaitlab::eval::{GoalPlanner, PolicyController};
use gaitlab::expert::build_expert;
use gaitlab::goal::{FeatureScaling, FootSwitch, GoalBlock, GoalInputs};
use gaitlab::policy::{
    ActionKind, MlpWeights, Normaliser, OutputLayout, Policy, PolicyCheckpoint, TrainingMetadata,
};
use gaitlab::robot::{RobotDescription, StateLayout};
use gaitlab::sim::{Controller, SimOptions, Simulator};
use gaitlab::stages::collect::dataset_schema;
use gaitlab::stages::policy_io::{input_columns, input_layout};

fn bolt() -> Arc<RobotDescription> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/bolt");
    Arc::new(RobotDescription::load(&dir).expect("robots/bolt loads"))
}

fn untrained_policy(inputs: &[(String, FeatureScaling)], outputs: Vec<String>) -> Policy {
    let (d, a) = (inputs.len(), outputs.len());
    let metadata = TrainingMetadata::default();
    let ckpt = PolicyCheckpoint::new(
        MlpWeights::init(d, &[8], a, 0).unwrap(),
        input_layout(inputs).unwrap(),
        OutputLayout::new(outputs, ActionKind::Torque).unwrap(),
        Normaliser::identity(d),
        Normaliser::identity(a),
        metadata,
    )
    .unwrap();
    Policy::new(&ckpt)
}

#[test]
fn bolt_online_observation_equals_the_dataset_row_of_the_same_state() {
    let desc = bolt();
    assert_eq!(desc.observation, StateLayout::BoltUpstream);
    // Vel.+Con.: both the next-touchdown block and a plain one.
    let blocks = vec![GoalBlock::Velocity, GoalBlock::NextTouchdown];
    let expect = [
        "plan_contact_FL",
        "plan_contact_FR",
        "goal_cmd_vx",
        "goal_cmd_vy",
        "goal_cmd_yaw_rate",
        "goal_next_touchdown_w_x",
    ];
    let (ds, n) = online_equals_row(
        desc,
        blocks,
        ("base_quat", &expect, "goal_next_touchdown_time"),
    );
    let col = |c: &str| ds.column_f64(c).unwrap();
    for z in col("foot_FL_w_z").iter().chain(&col("foot_FR_w_z")) {
        assert!(*z < -0.15, "foot z {z} relative to the base");
    }
    let (tz, tt) = (
        col("goal_next_touchdown_w_z"),
        col("goal_next_touchdown_time"),
    );
    for r in 0..n {
        assert!(tz[r] < -0.15, "touchdown target z {} at row {r}", tz[r]);
        assert!((0.0..0.45).contains(&tt[r]), "time to touchdown {}", tt[r]);
    }
}

#[test]
fn bolt_heading_observation_equals_the_dataset_row_of_the_same_state() {
    let mut desc = (*bolt()).clone();
    desc.observation = StateLayout::BoltHeading;
    let blocks = vec![GoalBlock::Velocity, GoalBlock::NextTouchdownHeading];
    let expect = [
        "plan_contact_FL",
        "plan_contact_FR",
        "goal_cmd_vx",
        "goal_cmd_vy",
        "goal_cmd_yaw_rate",
        "goal_next_touchdown_h_x",
    ];
    let (ds, n) = online_equals_row(
        Arc::new(desc),
        blocks,
        ("base_tilt", &expect, "goal_next_touchdown_h_time"),
    );
    let col = |c: &str| ds.column_f64(c).unwrap();
    assert!(
        ds.column_f64("foot_FL_w_z").is_err(),
        "world-axes feet are not stored"
    );
    for z in col("foot_FL_h_z").iter().chain(&col("foot_FR_h_z")) {
        assert!(*z < -0.15, "foot z {z} relative to the base");
    }
    let (tz, tt) = (
        col("goal_next_touchdown_h_z"),
        col("goal_next_touchdown_h_time"),
    );
    for r in 0..n {
        assert!(tz[r] < -0.15, "touchdown target z {} at row {r}", tz[r]);
        assert!((0.0..0.45).contains(&tt[r]), "time to touchdown {}", tt[r]);
    }
}

/// Runs the expert walking then running, writes each state's row and builds the online
/// observation of the same state; asserts they are equal and returns the dataset and its rows.
/// `names`: the quaternion columns' prefix, columns 29..35, the last column.
fn online_equals_row(
    desc: Arc<RobotDescription>,
    blocks: Vec<GoalBlock>,
    names: (&str, &[&str; 6], &str),
) -> (Dataset, usize) {
    let gaits = vec!["run".to_string(), "walk".to_string()];
    let schema = Arc::new(dataset_schema(&desc, &gaits, &blocks).unwrap());
    let inputs = input_columns(&schema, &blocks).unwrap();
    assert_eq!(schema.policy_state_features().len(), 31);
    assert_eq!(inputs.len(), 31 + 3 + 4);
    let quat = names.0;
    let names_all: Vec<&str> = inputs.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names_all[..2], ["base_z", &format!("{quat}_x")]);
    assert_eq!(&names_all[29..35], names.1);
    assert_eq!(names_all[37], names.2);
    let names = names_all;

    let section = ExpertSection {
        kind: ExpertKind::BipedDcm,
        ..ExpertSection::default()
    };
    let cmd = [0.3, 0.0, 0.0];
    let switch = [(0.4, "run".to_string())];
    let k = GoalBlock::switches_read(&blocks);
    let mut expert = build_expert(&desc, &section, "walk", cmd, k).unwrap();
    expert.request_gait(switch[0].0, &switch[0].1).unwrap();
    let planner = GoalPlanner::build(&desc, &section, "walk", cmd, k).unwrap();
    let policy = untrained_policy(&inputs, schema.action_columns(ActionKind::Torque));
    let mut online =
        PolicyController::new(policy, planner, &schema, blocks.clone(), cmd, &switch).unwrap();

    let mut sim = Simulator::new(desc.clone(), SimOptions::default()).unwrap();
    sim.set_state(
        &desc.nominal_q(),
        &nalgebra::DVector::zeros(desc.model.nv()),
    )
    .unwrap();
    let mut writer = DatasetWriter::new(schema.clone());
    let mut sample = SampleState::zeros(6, 2);
    let mut switches: Vec<Vec<FootSwitch>> = Vec::new();
    let mut goals = vec![0.0; schema.goal_width()];
    let mut tau = vec![0.0; 6];
    let mut scratch = vec![0.0; 6];
    let mut observed: Vec<Vec<f64>> = Vec::new();
    expert.reset(sim.state());
    for _ in 0..900 {
        let state = sim.state().clone();
        expert.act(&state, &mut tau).unwrap();
        expert.goal_switches(&state, k, &mut switches);
        sample.fill_from(&state).unwrap();
        sample.set_planned_contact(&switches).unwrap();
        let (gait, phase) = expert.gait_phase(state.t);
        let gi = schema.gait_index(gait).unwrap();
        let gi_inputs = GoalInputs {
            switches: &switches,
            command: cmd,
            gait_index: gi,
            n_gaits: gaits.len(),
            phase,
            base_orientation: state.base_orientation(),
        };
        schema.write_goals(&gi_inputs, &mut goals).unwrap();
        writer
            .push_row(&RowValues {
                rollout: 0,
                segment: 0,
                t: state.t,
                gait: gi,
                perturbed: false,
                state: &sample,
                tau: &tau,
                goals: &goals,
            })
            .unwrap();
        online.act(&state, &mut scratch).unwrap();
        observed.push(online.observation().to_vec());
        sim.step(&tau).unwrap();
    }
    let dir = tempfile::tempdir().unwrap();
    writer.finish(dir.path()).unwrap();
    let ds = Dataset::open(dir.path()).unwrap();
    assert_eq!(ds.schema().state_layout(), desc.observation);
    let (x, n, d) = ds.matrix::<f64, _>(&names).unwrap();
    assert_eq!((n, d), (observed.len(), 38));
    for (r, obs) in observed.iter().enumerate() {
        assert_eq!(&x[r * d..(r + 1) * d], &obs[..], "row {r}");
    }

    // The content is Bolt's: feet below the base, the quaternion a unit one, the planned
    // contact alternating between the feet and both off in running's flight, the next
    // touchdown below the base and at most one step away.
    let col = |c: &str| ds.column_f64(c).unwrap();
    let (fl, fr) = (col("plan_contact_FL"), col("plan_contact_FR"));
    let has = |a: f64, b: f64| fl.iter().zip(&fr).any(|(x, y)| (*x, *y) == (a, b));
    assert!(has(1.0, 0.0) && has(0.0, 1.0), "both feet take stance");
    assert!(
        has(0.0, 0.0),
        "running has flight phases with no planned contact"
    );
    assert!(!has(1.0, 1.0), "no double support in the plan");
    let q: Vec<Vec<f64>> = ["x", "y", "z", "w"]
        .iter()
        .map(|a| col(&format!("{quat}_{a}")))
        .collect();
    for r in 0..n {
        let norm2: f64 = q.iter().map(|q| q[r] * q[r]).sum();
        assert!((norm2 - 1.0).abs() < 1e-9);
    }
    (ds, n)
}

/// The paper's Table I contact goal G¹ on Bolt (`contact`, horizon 1): per foot, the mode after
/// its next switch, the target in the base frame (zeros for a lift-off) and the time to it.
#[test]
fn bolt_contact_goal_g1_has_the_table_i_layout() {
    let desc = bolt();
    let gaits = vec!["run".to_string(), "walk".to_string()];
    let blocks = vec![GoalBlock::Contact { horizon: 1 }];
    let schema = dataset_schema(&desc, &gaits, &blocks).unwrap();
    let inputs = input_columns(&schema, &blocks).unwrap();
    assert_eq!(inputs.len(), 31 + 2 * 5);
    let goal: Vec<(&str, FeatureScaling)> =
        inputs[31..].iter().map(|(n, s)| (n.as_str(), *s)).collect();
    let (raw, norm) = (FeatureScaling::Raw, FeatureScaling::Normalised);
    assert_eq!(
        goal,
        [
            ("goal_contact0_FL_mode", raw),
            ("goal_contact0_FL_target_x", norm),
            ("goal_contact0_FL_target_y", norm),
            ("goal_contact0_FL_target_z", norm),
            ("goal_contact0_FL_time", norm),
            ("goal_contact0_FR_mode", raw),
            ("goal_contact0_FR_target_x", norm),
            ("goal_contact0_FR_target_y", norm),
            ("goal_contact0_FR_target_z", norm),
            ("goal_contact0_FR_time", norm),
        ]
    );
    // FL stands and lifts off in 0.1 s; FR swings and lands at its target in 0.05 s.
    let plan = vec![
        vec![FootSwitch {
            in_contact_after: false,
            target_base: [0.0; 3],
            time_to_switch: 0.1,
        }],
        vec![FootSwitch {
            in_contact_after: true,
            target_base: [0.15, -0.1, -0.3],
            time_to_switch: 0.05,
        }],
    ];
    let inputs = GoalInputs {
        switches: &plan,
        command: [0.0; 3],
        gait_index: 1,
        n_gaits: 2,
        phase: 0.0,
        base_orientation: nalgebra::UnitQuaternion::identity(),
    };
    let mut out = vec![f64::NAN; 10];
    gaitlab::goal::write_blocks(&blocks, &inputs, &mut out, 0).unwrap();
    assert_eq!(out, [0.0, 0.0, 0.0, 0.0, 0.1, 1.0, 0.15, -0.1, -0.3, 0.05]);
}
