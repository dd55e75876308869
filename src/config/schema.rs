//! The experiment schema: one serde struct per TOML section, every default documented.
//!
//! To add a key: add the field with `#[serde(default = ...)]` and a doc comment stating the
//! default, add its range check to the section's `Validate` impl, and document it in
//! `docs/config.md`. Unknown keys are rejected (`deny_unknown_fields`) so typos never pass.

use std::collections::BTreeMap;
use std::fmt;

use serde::de::{self, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};

use crate::goal::GoalSpec;
use crate::policy::{ActionKind, KeepWeights};

/// A whole experiment after `extends` and `--set` have been applied.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// `[experiment]`: name and seeds (required).
    pub experiment: ExperimentSection,
    /// `[robot]`: which robot description to load.
    #[serde(default)]
    pub robot: RobotSection,
    /// `[sim]`: the physics backend every simulating stage (collect, eval) runs.
    #[serde(default)]
    pub sim: SimSection,
    /// `[expert]`: the MPC expert that generates demonstrations.
    #[serde(default)]
    pub expert: ExpertSection,
    /// `[rollout]`: the distribution of expert rollouts collected into the dataset.
    #[serde(default)]
    pub rollout: RolloutSection,
    /// `[goals]`: named policies, each a goal representation (default: none).
    #[serde(default)]
    pub goals: BTreeMap<String, GoalSpec>,
    /// `[network]`: the policy network.
    #[serde(default)]
    pub network: NetworkSection,
    /// `[train]`: the behaviour-cloning optimiser.
    #[serde(default)]
    pub train: TrainSection,
    /// `[dagger]`: expert relabelling rounds after behaviour cloning (default: none, plain BC
    /// as in the paper).
    #[serde(default)]
    pub dagger: Option<DaggerSection>,
    /// `[[eval]]`: named evaluation grids (default: none).
    #[serde(default)]
    pub eval: Vec<EvalGrid>,
    /// `[plot]`: figure output.
    #[serde(default)]
    pub plot: PlotSection,
}

/// `[experiment]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentSection {
    /// Name of the experiment; names the folder `results/<name>/` (required).
    pub name: String,
    /// Free-text description shown by `show` (default: empty).
    #[serde(default)]
    pub description: String,
    /// Training seeds: one policy is trained per goal x seed (default `[0]`).
    #[serde(default = "default_seeds")]
    pub seeds: Vec<u64>,
}

fn default_seeds() -> Vec<u64> {
    vec![0]
}

/// `[sim]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSection {
    /// `rapier` (default) or `native` (the project's own dynamics, docs/physics.md).
    #[serde(default)]
    pub backend: PhysicsBackend,
}

/// The physics engines a `[sim]` section can name.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PhysicsBackend {
    /// rapier3d multibody.
    #[default]
    Rapier,
    /// CRBA/RNEA dynamics with a contact-space Gauss–Seidel solve.
    Native,
}

/// `[robot]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    /// Robot name (default `"go2"`).
    #[serde(default = "default_robot_name")]
    pub name: String,
    /// Folder holding `robot.toml` and the URDF (default `"robots/<name>"`).
    #[serde(default)]
    pub dir: Option<String>,
    /// The policy's state features, in place of robot.toml's `observation` (an ablation of
    /// the observation frame without a second robot folder).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observation: Option<Observation>,
}

/// A robot-state feature layout (robot.toml `observation`; docs/dataset.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Observation {
    /// Gravity in base, joints, base twist, joint rates, feet in base.
    Generic,
    /// reactive_planners_ccbc's Bolt state: base quaternion and feet in world axes.
    BoltUpstream,
    /// The Bolt state made yaw-invariant: base tilt and feet in the heading frame.
    BoltHeading,
}

fn default_robot_name() -> String {
    "go2".into()
}

impl Default for RobotSection {
    fn default() -> Self {
        Self {
            name: default_robot_name(),
            dir: None,
            observation: None,
        }
    }
}

impl RobotSection {
    /// The robot folder: `dir` when given, else `robots/<name>`.
    pub fn resolved_dir(&self) -> String {
        self.dir
            .clone()
            .unwrap_or_else(|| format!("robots/{}", self.name))
    }
}

/// Which expert controller generates the demonstrations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExpertKind {
    /// Contact-explicit single-rigid-body convex MPC (quadruped).
    QuadrupedMpc,
    /// DCM step location and timing adaptation (biped).
    BipedDcm,
}

impl ExpertKind {
    /// Every expert, in the order errors list them.
    pub const ALL: [Self; 2] = [Self::BipedDcm, Self::QuadrupedMpc];

    /// The name as the config spells it.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::QuadrupedMpc => "quadruped_mpc",
            Self::BipedDcm => "biped_dcm",
        }
    }

    /// The gaits this expert can be asked for, by name: what `[rollout] gaits` may hold.
    pub fn gaits(self) -> &'static [&'static str] {
        match self {
            Self::QuadrupedMpc => &["trot", "jump", "stand"],
            Self::BipedDcm => &["walk", "run"],
        }
    }

    /// How many feet the robot it drives must have.
    pub fn feet(self) -> usize {
        match self {
            Self::QuadrupedMpc => 4,
            Self::BipedDcm => 2,
        }
    }
}

/// `[expert]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpertSection {
    /// Expert kind (default `"quadruped_mpc"`).
    #[serde(default = "default_expert_kind")]
    pub kind: ExpertKind,
    /// MPC horizon in knots (default 10).
    #[serde(default = "default_horizon_knots")]
    pub horizon_knots: u32,
    /// Time between MPC knots in seconds (default 0.05).
    #[serde(default = "default_knot_dt")]
    pub knot_dt: f64,
    /// MPC re-planning rate in Hz (default 20).
    #[serde(default = "default_replan_hz")]
    pub replan_hz: f64,
    /// Friction coefficient used in the friction cones (default 0.6).
    #[serde(default = "default_mu")]
    pub mu: f64,
    /// Swing-foot apex height in metres (default 0.08).
    #[serde(default = "default_swing_height")]
    pub swing_height: f64,
    /// `[expert.weights]`: MPC cost weights.
    #[serde(default)]
    pub weights: ExpertWeights,
}

fn default_expert_kind() -> ExpertKind {
    ExpertKind::QuadrupedMpc
}
fn default_horizon_knots() -> u32 {
    10
}
fn default_knot_dt() -> f64 {
    0.05
}
fn default_replan_hz() -> f64 {
    20.0
}
fn default_mu() -> f64 {
    0.6
}
fn default_swing_height() -> f64 {
    0.055
}

impl Default for ExpertSection {
    fn default() -> Self {
        Self {
            kind: default_expert_kind(),
            horizon_knots: default_horizon_knots(),
            knot_dt: default_knot_dt(),
            replan_hz: default_replan_hz(),
            mu: default_mu(),
            swing_height: default_swing_height(),
            weights: ExpertWeights::default(),
        }
    }
}

/// `[expert.weights]`: per-axis state tracking weights and the force regulariser.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpertWeights {
    /// Base orientation (roll, pitch, yaw) weights (default `[40, 40, 10]`, tuned on Go2).
    #[serde(default = "default_w_ori")]
    pub orientation: [f64; 3],
    /// Base COM position (x, y, z) weights (default `[5, 5, 200]`).
    #[serde(default = "default_w_pos")]
    pub position: [f64; 3],
    /// Base angular velocity weights (default `[0.5, 0.5, 2]`).
    #[serde(default = "default_w_ones")]
    pub angular_velocity: [f64; 3],
    /// Base linear velocity weights (default `[20, 20, 5]`).
    #[serde(default = "default_w_linvel")]
    pub linear_velocity: [f64; 3],
    /// Ground-force regularisation weight (default 1e-4).
    #[serde(default = "default_w_force")]
    pub force: f64,
}

fn default_w_ori() -> [f64; 3] {
    [40.0, 40.0, 10.0]
}
fn default_w_pos() -> [f64; 3] {
    [5.0, 5.0, 200.0]
}
fn default_w_ones() -> [f64; 3] {
    [0.5, 0.5, 2.0]
}
fn default_w_linvel() -> [f64; 3] {
    [20.0, 20.0, 5.0]
}
fn default_w_force() -> f64 {
    1e-4
}

impl Default for ExpertWeights {
    fn default() -> Self {
        Self {
            orientation: default_w_ori(),
            position: default_w_pos(),
            angular_velocity: default_w_ones(),
            linear_velocity: default_w_linvel(),
            force: default_w_force(),
        }
    }
}

/// `[rollout]`: what the expert is asked to do while the dataset is collected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RolloutSection {
    /// Number of nominal rollouts (default 100); with `target_samples`, the most to run.
    #[serde(default = "default_n_rollouts")]
    pub n_rollouts: u32,
    /// Stop launching rollouts once the dataset holds this many rows (default: run all
    /// `n_rollouts`). Rollouts run in fixed batches of 16 in index order, so the dataset is the
    /// same at any thread count.
    #[serde(default)]
    pub target_samples: Option<u64>,
    /// Sampled (vx, vy, duration, gait) segments per rollout (default 1; the paper's biped uses 5).
    #[serde(default = "default_segments")]
    pub segments_per_rollout: u32,
    /// Forward velocity range `[lo, hi]` in m/s, sampled uniformly (default `[-0.1, 0.5]`).
    #[serde(default = "default_vx")]
    pub vx: [f64; 2],
    /// Lateral velocity range `[lo, hi]` in m/s (default `[-0.3, 0.3]`).
    #[serde(default = "default_vy")]
    pub vy: [f64; 2],
    /// Segment duration range `[lo, hi]` in s (default `[1, 3]`).
    #[serde(default = "default_duration")]
    pub duration: [f64; 2],
    /// Gait name -> sampling weight (default `{ trot = 1.0, jump = 1.0 }`).
    #[serde(default = "default_gaits")]
    pub gaits: BTreeMap<String, f64>,
    /// Probability that a segment after the first keeps the previous segment's (vx, vy) and
    /// resamples only its duration and gait (default 0: every segment draws its own velocity).
    /// Each segment's velocity stays uniform over the ranges; what changes is how many gait
    /// switches happen at a held speed, as a switching evaluation commands them, rather than
    /// together with a velocity change.
    #[serde(default)]
    pub hold_velocity: f64,
    /// Contact-consistent perturbed states sampled from each nominal state (default 1).
    #[serde(default = "default_perturbations")]
    pub perturbations_per_state: u32,
    /// Seconds between perturbed states along a nominal rollout (default 0.5).
    #[serde(default = "default_perturb_every")]
    pub perturb_every_s: f64,
    /// `[rollout.sigma]`: standard deviations of the unconstrained perturbation.
    #[serde(default)]
    pub sigma: PerturbationSigma,
    /// `[rollout.pushes]`: random pushes during collection (default: none).
    #[serde(default)]
    pub pushes: Pushes,
    /// `[rollout.action_noise]`: noise added to the torques the expert applies while its clean
    /// action is recorded (DART-style; default: none).
    #[serde(default)]
    pub action_noise: ActionNoise,
    /// Record one dataset sample every N control ticks (default 1).
    #[serde(default = "default_sample_every")]
    pub sample_every_ticks: u32,
}

fn default_n_rollouts() -> u32 {
    100
}
fn default_segments() -> u32 {
    1
}
fn default_vx() -> [f64; 2] {
    [-0.1, 0.5]
}
fn default_vy() -> [f64; 2] {
    [-0.3, 0.3]
}
fn default_duration() -> [f64; 2] {
    [1.0, 3.0]
}
fn default_gaits() -> BTreeMap<String, f64> {
    BTreeMap::from([("trot".to_string(), 1.0), ("jump".to_string(), 1.0)])
}
fn default_perturbations() -> u32 {
    1
}
fn default_perturb_every() -> f64 {
    0.5
}
fn default_sample_every() -> u32 {
    1
}

impl Default for RolloutSection {
    fn default() -> Self {
        Self {
            n_rollouts: default_n_rollouts(),
            target_samples: None,
            segments_per_rollout: default_segments(),
            vx: default_vx(),
            vy: default_vy(),
            duration: default_duration(),
            gaits: default_gaits(),
            hold_velocity: 0.0,
            perturbations_per_state: default_perturbations(),
            perturb_every_s: default_perturb_every(),
            sigma: PerturbationSigma::default(),
            pushes: Pushes::default(),
            action_noise: ActionNoise::default(),
            sample_every_ticks: default_sample_every(),
        }
    }
}

/// `[rollout.sigma]`: per-component standard deviation of δq, δv before the null-space projection.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerturbationSigma {
    /// Base position, m (default 0.02).
    #[serde(default = "default_sigma_pos")]
    pub base_pos: f64,
    /// Base orientation, rad (default 0.05).
    #[serde(default = "default_sigma_ori")]
    pub base_ori: f64,
    /// Joint positions, rad (default 0.05).
    #[serde(default = "default_sigma_ori")]
    pub joint_pos: f64,
    /// Base linear velocity, m/s (default 0.1).
    #[serde(default = "default_sigma_vel")]
    pub base_lin_vel: f64,
    /// Base angular velocity, rad/s (default 0.1).
    #[serde(default = "default_sigma_vel")]
    pub base_ang_vel: f64,
    /// Joint velocities, rad/s (default 0.2).
    #[serde(default = "default_sigma_qd")]
    pub joint_vel: f64,
}

fn default_sigma_pos() -> f64 {
    0.02
}
fn default_sigma_ori() -> f64 {
    0.05
}
fn default_sigma_vel() -> f64 {
    0.1
}
fn default_sigma_qd() -> f64 {
    0.2
}

impl Default for PerturbationSigma {
    fn default() -> Self {
        Self {
            base_pos: default_sigma_pos(),
            base_ori: default_sigma_ori(),
            joint_pos: default_sigma_ori(),
            base_lin_vel: default_sigma_vel(),
            base_ang_vel: default_sigma_vel(),
            joint_vel: default_sigma_qd(),
        }
    }
}

/// Noise injected into the expert's applied torques during collection (`[rollout.action_noise]`).
///
/// The dataset keeps the expert's clean action as the label, so it shows how the expert
/// corrects the drift a policy's own small errors cause — states a noise-free rollout never
/// visits (Laskey et al., DART).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActionNoise {
    /// Standard deviation as a fraction of each joint's torque limit (default 0 = off).
    #[serde(default)]
    pub torque_fraction: f64,
    /// Seconds each noise sample is held; white noise at 1 kHz would average out (default 0.05).
    #[serde(default = "default_noise_hold")]
    pub hold_s: f64,
}

fn default_noise_hold() -> f64 {
    0.05
}

impl Default for ActionNoise {
    fn default() -> Self {
        Self {
            torque_fraction: 0.0,
            hold_s: default_noise_hold(),
        }
    }
}

/// Random pushes on the base (`[rollout.pushes]`, `[eval.pushes]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pushes {
    /// Probability of a push per second of simulated time, or per rollout with
    /// `per = "rollout"`, in [0, 1] (default 0).
    #[serde(default)]
    pub probability: f64,
    /// What `probability` counts (default: seconds).
    #[serde(default)]
    pub per: PushPer,
    /// Push force magnitude in N: a number, or a uniform range `[lo, hi]` (default 0).
    #[serde(default)]
    pub force_n: Spread,
    /// Push duration in s: a number, or a uniform range `[lo, hi]` (default 0.1).
    #[serde(default = "default_push_duration")]
    pub duration_s: Spread,
    /// Direction of the force (default: horizontal).
    #[serde(default)]
    pub direction: PushDirectionKind,
}

/// What a push probability counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PushPer {
    /// Each second of simulated time, one push at most.
    #[default]
    Second,
    /// Each rollout (or episode), one push at most, at a uniform time.
    Rollout,
}

/// Direction of random pushes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum PushDirectionKind {
    /// Uniform in the horizontal plane.
    #[default]
    #[serde(rename = "horizontal")]
    Horizontal,
    /// Uniform on the sphere.
    #[serde(rename = "3d")]
    ThreeD,
}

/// A number, or a uniform range `[lo, hi]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Spread {
    /// Always this value.
    Fixed(f64),
    /// Uniform on `[lo, hi]`.
    Uniform([f64; 2]),
}

impl Spread {
    /// `[lo, hi]` (a fixed value is the degenerate range).
    pub fn range(&self) -> [f64; 2] {
        match *self {
            Spread::Fixed(x) => [x, x],
            Spread::Uniform(r) => r,
        }
    }
}

impl Default for Spread {
    fn default() -> Self {
        Spread::Fixed(0.0)
    }
}

fn default_push_duration() -> Spread {
    Spread::Fixed(0.1)
}

impl Default for Pushes {
    fn default() -> Self {
        Self {
            probability: 0.0,
            per: PushPer::default(),
            force_n: Spread::default(),
            duration_s: default_push_duration(),
            direction: PushDirectionKind::default(),
        }
    }
}

/// Hidden-layer nonlinearity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// max(0, x), the paper's activation (the only one the policy module implements).
    Relu,
}

/// `[network]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkSection {
    /// Hidden layer widths (default `[256, 256, 256]`).
    #[serde(default = "default_hidden")]
    pub hidden: Vec<u32>,
    /// Activation (default `"relu"`).
    #[serde(default = "default_activation")]
    pub activation: Activation,
    /// What the policy outputs (default `"torque"`).
    #[serde(default = "default_action")]
    pub action: ActionKind,
}

fn default_hidden() -> Vec<u32> {
    vec![256, 256, 256]
}
fn default_activation() -> Activation {
    Activation::Relu
}
fn default_action() -> ActionKind {
    ActionKind::Torque
}

impl Default for NetworkSection {
    fn default() -> Self {
        Self {
            hidden: default_hidden(),
            activation: default_activation(),
            action: default_action(),
        }
    }
}

/// Regression loss.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Loss {
    /// Mean absolute error (the paper's choice).
    L1,
    /// Mean squared error.
    Mse,
    /// Huber loss with delta 1.
    SmoothL1,
}

/// `[train]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainSection {
    /// Loss (default `"l1"`).
    #[serde(default = "default_loss")]
    pub loss: Loss,
    /// Adam learning rate (default 1e-3).
    #[serde(default = "default_lr")]
    pub lr: f64,
    /// Mini-batch size (default 256).
    #[serde(default = "default_batch")]
    pub batch_size: u32,
    /// Epochs (default 100).
    #[serde(default = "default_epochs")]
    pub epochs: u32,
    /// L2 weight decay (default 0).
    #[serde(default)]
    pub weight_decay: f64,
    /// Dropout probability after each hidden layer during training, in [0, 1) (default 0).
    #[serde(default)]
    pub dropout: f64,
    /// Fraction of rollouts held out for validation, in [0, 1) (default 0.2).
    #[serde(default = "default_val_fraction")]
    pub val_fraction: f64,
    /// Stop after this many epochs without validation improvement (default: never).
    #[serde(default)]
    pub early_stopping_patience: Option<u32>,
    /// Which weights the policy keeps: `"last"` (default), `"best_validation"` or
    /// `{ ema = <decay per step> }`.
    #[serde(default)]
    pub keep_weights: KeepWeights,
}

fn default_loss() -> Loss {
    Loss::L1
}
fn default_lr() -> f64 {
    1e-3
}
fn default_batch() -> u32 {
    256
}
fn default_epochs() -> u32 {
    100
}
fn default_val_fraction() -> f64 {
    0.2
}

impl Default for TrainSection {
    fn default() -> Self {
        Self {
            loss: default_loss(),
            lr: default_lr(),
            batch_size: default_batch(),
            epochs: default_epochs(),
            weight_decay: 0.0,
            dropout: 0.0,
            val_fraction: default_val_fraction(),
            early_stopping_patience: None,
            keep_weights: KeepWeights::Last,
        }
    }
}

/// How a DAgger round's policy starts training.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DaggerInit {
    /// Fresh weights on collect and every round so far (the textbook aggregate).
    #[default]
    Scratch,
    /// The previous round's weights and normalisers, trained further on the aggregate.
    FineTune,
}

/// `[dagger]`: after the BC policy (round 0), `rounds` times: run the current policy in closed
/// loop with the expert alongside on the visited states, record the expert's action as the
/// label, and train the next policy on collect and every round's data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DaggerSection {
    /// Relabelling rounds after the BC policy (required, at least 1).
    pub rounds: u32,
    /// Closed-loop episodes per round, per goal and seed (default 32).
    #[serde(default = "default_dagger_episodes")]
    pub episodes_per_round: u32,
    /// Length of a round episode in s; a fall ends it early and its states up to the fall are
    /// kept (default 10).
    #[serde(default = "default_dagger_episode_s")]
    pub episode_s: f64,
    /// Expert share β of the applied torque per round, `β τ_expert + (1 − β) τ_policy`; round
    /// k uses entry k − 1 and the last entry repeats (default `[0.0]`: the policy alone).
    #[serde(default = "default_dagger_beta")]
    pub beta: Vec<f64>,
    /// How each round's policy starts (default `"scratch"`).
    #[serde(default)]
    pub init: DaggerInit,
    /// Epochs of a `"fine_tune"` round (default: `[train] epochs`).
    #[serde(default)]
    pub fine_tune_epochs: Option<u32>,
    /// Goals that get rounds (default: every `[goals]` entry).
    #[serde(default)]
    pub goals: Vec<String>,
    /// Forward velocity range of the round episodes (default: `[rollout] vx`).
    #[serde(default)]
    pub vx: Option<[f64; 2]>,
    /// Lateral velocity range (default: `[rollout] vy`).
    #[serde(default)]
    pub vy: Option<[f64; 2]>,
    /// Gait weights (default: `[rollout] gaits`); segments and durations follow `[rollout]`, so
    /// a multi-segment rollout switches gaits in the round episodes too.
    #[serde(default)]
    pub gaits: Option<BTreeMap<String, f64>>,
    /// Whether `[rollout.pushes]` pushes the robot during round episodes (default true).
    #[serde(default = "default_true")]
    pub pushes: bool,
    /// Evaluate every round's policy on the eval grids (the learning curve in the report);
    /// false evaluates the BC policy and the last round only (default true).
    #[serde(default = "default_true")]
    pub eval_every_round: bool,
    /// Also train and evaluate, per goal and seed, a behaviour-cloning policy on as many expert
    /// labels as the last round's policy saw, all from the `[rollout]` distribution (the fair
    /// baseline of the learning curve; default false).
    #[serde(default, skip_serializing_if = "is_false")]
    pub bc_baseline: bool,
}

/// A switch left off serialises as before it existed: the keys of its section stay.
fn is_false(b: &bool) -> bool {
    !*b
}

fn default_dagger_episodes() -> u32 {
    32
}
fn default_dagger_episode_s() -> f64 {
    10.0
}
fn default_dagger_beta() -> Vec<f64> {
    vec![0.0]
}
fn default_true() -> bool {
    true
}

impl DaggerSection {
    /// β of round `k` (1-based): entry k − 1, the last entry for later rounds.
    pub fn beta_of(&self, round: u32) -> f64 {
        let i = (round.max(1) - 1) as usize;
        self.beta
            .get(i)
            .or(self.beta.last())
            .copied()
            .unwrap_or(0.0)
    }

    /// Whether goal `name` gets rounds.
    pub fn applies_to(&self, name: &str) -> bool {
        self.goals.is_empty() || self.goals.iter().any(|g| g == name)
    }

    /// The `[rollout]` section with this section's command overrides: what round episodes
    /// sample their segments from.
    pub fn episode_distribution(&self, rollout: &RolloutSection) -> RolloutSection {
        let mut r = rollout.clone();
        if let Some(vx) = self.vx {
            r.vx = vx;
        }
        if let Some(vy) = self.vy {
            r.vy = vy;
        }
        if let Some(g) = &self.gaits {
            r.gaits = g.clone();
        }
        r
    }
}

/// One axis of an evaluation grid: `{ from, to, step }` or an explicit list.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Sweep {
    /// `from`, `from + step`, ... up to and including `to` (within step/1000).
    Range {
        /// First value.
        from: f64,
        /// Last value (inclusive).
        to: f64,
        /// Spacing, > 0.
        step: f64,
    },
    /// Explicit values.
    List(Vec<f64>),
}

impl Sweep {
    /// The grid values along this axis.
    pub fn values(&self) -> Vec<f64> {
        match self {
            Sweep::List(v) => v.clone(),
            Sweep::Range { from, to, step } => {
                if step.is_nan() || *step <= 0.0 || to < from {
                    return Vec::new();
                }
                let n = ((to - from) / step + 1e-3).floor() as usize;
                (0..=n).map(|i| from + i as f64 * step).collect()
            }
        }
    }

    /// How many values [`Sweep::values`] gives, without making them (a sweep not yet validated
    /// may name billions; saturates at `usize::MAX`).
    pub fn count(&self) -> usize {
        match self {
            Sweep::List(v) => v.len(),
            Sweep::Range { from, to, step } => {
                if step.is_nan() || *step <= 0.0 || to < from {
                    return 0;
                }
                let n = ((to - from) / step + 1e-3).floor();
                if n.is_finite() && n < usize::MAX as f64 {
                    (n as usize).saturating_add(1)
                } else {
                    usize::MAX
                }
            }
        }
    }
}

impl Default for Sweep {
    fn default() -> Self {
        Sweep::List(vec![0.0])
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepRange {
    from: f64,
    to: f64,
    step: f64,
}

impl<'de> Deserialize<'de> for Sweep {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Sweep;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a list of numbers or a table { from, to, step }")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Sweep, A::Error> {
                Ok(Sweep::List(Vec::<f64>::deserialize(
                    de::value::SeqAccessDeserializer::new(seq),
                )?))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Sweep, A::Error> {
                let r = SweepRange::deserialize(de::value::MapAccessDeserializer::new(map))?;
                Ok(Sweep::Range {
                    from: r.from,
                    to: r.to,
                    step: r.step,
                })
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Sweep, E> {
                Ok(Sweep::List(vec![v]))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Sweep, E> {
                Ok(Sweep::List(vec![v as f64]))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Sweep, E> {
                Ok(Sweep::List(vec![v as f64]))
            }
        }
        d.deserialize_any(V)
    }
}

/// `[eval.switching]`: gait switches at random times during an episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Switching {
    /// Gait switches per episode (required).
    pub times_per_episode: u32,
    /// Seed of the switch-time sampler (default 0).
    #[serde(default)]
    pub seed: u64,
}

/// One `[[eval]]` grid: gaits x commands x `episodes_per_cell` closed-loop episodes, where the
/// commands are either cartesian (`vx` x `vy`) or polar (`speed` x `direction_deg`).
///
/// The two command axes are mutually exclusive (checked by validation). A cartesian grid's
/// omitted `vx`/`vy` are filled with `[0.0]` when the experiment is loaded
/// ([`EvalGrid::fill_defaults`]), so its resolved form (and its stage keys) name both axes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalGrid {
    /// Grid name, unique within the experiment (required).
    pub name: String,
    /// Gaits to evaluate (default `["trot", "jump"]`).
    #[serde(default = "default_eval_gaits")]
    pub gaits: Vec<String>,
    /// Forward velocity axis, m/s (default `[0.0]`; not with `speed`/`direction_deg`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vx: Option<Sweep>,
    /// Lateral velocity axis, m/s (default `[0.0]`; not with `speed`/`direction_deg`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vy: Option<Sweep>,
    /// Commanded speed axis of a polar grid, m/s (default: none; needs `direction_deg`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<Sweep>,
    /// Commanded direction axis of a polar grid, degrees, 0 = +x (forward), 90 = +y (left)
    /// (default: none; needs `speed`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction_deg: Option<Sweep>,
    /// Episode length in s (default 10).
    #[serde(default = "default_eval_duration")]
    pub duration_s: f64,
    /// Gait switching during episodes (default: none).
    #[serde(default)]
    pub switching: Option<Switching>,
    /// Random pushes during episodes (default: none).
    #[serde(default)]
    pub pushes: Option<Pushes>,
    /// Episodes per grid cell (default 1).
    #[serde(default = "default_episodes_per_cell")]
    pub episodes_per_cell: u32,
    /// Stages the grid's episodes are split over per controller, merged into one table
    /// byte-identical to the unsharded one (default 1: no split).
    #[serde(default = "default_shards", skip_serializing_if = "is_one_shard")]
    pub shards: u32,
}

fn default_shards() -> u32 {
    1
}

/// An unsharded grid serialises as it did before `shards` existed: its keys stay.
fn is_one_shard(shards: &u32) -> bool {
    *shards == 1
}

/// The command axes of an `[[eval]]` grid, each expanded to its values.
#[derive(Debug, Clone, PartialEq)]
pub enum CommandAxes {
    /// `vx` x `vy`, m/s.
    Cartesian {
        /// Forward velocities.
        vx: Vec<f64>,
        /// Lateral velocities.
        vy: Vec<f64>,
    },
    /// `speed` x `direction_deg`: v = speed (cos θ, sin θ).
    Polar {
        /// Speeds, m/s.
        speed: Vec<f64>,
        /// Directions, degrees counter-clockwise from +x.
        direction_deg: Vec<f64>,
    },
}

impl EvalGrid {
    /// Whether the grid commands speed x direction instead of vx x vy.
    pub fn is_polar(&self) -> bool {
        self.speed.is_some() || self.direction_deg.is_some()
    }

    /// The command axes; omitted axes of either form take their default `[0.0]`.
    pub fn axes(&self) -> CommandAxes {
        let values = |s: &Option<Sweep>| s.clone().unwrap_or_default().values();
        if self.is_polar() {
            CommandAxes::Polar {
                speed: values(&self.speed),
                direction_deg: values(&self.direction_deg),
            }
        } else {
            CommandAxes::Cartesian {
                vx: values(&self.vx),
                vy: values(&self.vy),
            }
        }
    }

    /// Episodes of the grid: gaits × commands × episodes per cell (saturating, so that an
    /// unvalidated grid cannot overflow).
    pub fn episode_count(&self) -> usize {
        let count = |s: &Option<Sweep>| s.as_ref().map_or(1, Sweep::count);
        let commands = if self.is_polar() {
            count(&self.speed).saturating_mul(count(&self.direction_deg))
        } else {
            count(&self.vx).saturating_mul(count(&self.vy))
        };
        self.gaits
            .len()
            .saturating_mul(commands)
            .saturating_mul(self.episodes_per_cell as usize)
    }

    /// Writes the documented default `[0.0]` into an omitted `vx`/`vy` of a cartesian grid, so
    /// the resolved configuration names both axes (as it did before polar grids existed).
    pub fn fill_defaults(&mut self) {
        if !self.is_polar() {
            self.vx.get_or_insert_with(Sweep::default);
            self.vy.get_or_insert_with(Sweep::default);
        }
    }
}

fn default_eval_gaits() -> Vec<String> {
    vec!["trot".into(), "jump".into()]
}
fn default_eval_duration() -> f64 {
    10.0
}
fn default_episodes_per_cell() -> u32 {
    1
}

/// Figure file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlotFormat {
    /// Raster.
    Png,
    /// Vector.
    Svg,
}

/// `[plot]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlotSection {
    /// Output formats (default `["png", "svg"]`).
    #[serde(default = "default_formats")]
    pub formats: Vec<PlotFormat>,
    /// Raster resolution in dots per inch (default 100).
    #[serde(default = "default_dpi")]
    pub dpi: u32,
    /// Figure size `[width, height]` in pixels (default `[1200, 800]`).
    #[serde(default = "default_size")]
    pub size: [u32; 2],
}

fn default_formats() -> Vec<PlotFormat> {
    vec![PlotFormat::Png, PlotFormat::Svg]
}
fn default_dpi() -> u32 {
    100
}
fn default_size() -> [u32; 2] {
    [1200, 800]
}

impl Default for PlotSection {
    fn default() -> Self {
        Self {
            formats: default_formats(),
            dpi: default_dpi(),
            size: default_size(),
        }
    }
}
