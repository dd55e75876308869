//! What the report reads from the experiment configuration, in the config's own nesting, so a
//! changed value is named by its config key (`plot.formats`, `eval.ood.vx`, `goals.con`).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::config::schema::{
    Config, EvalGrid, NetworkSection, PlotSection, RobotSection, TrainSection,
};
use crate::goal::GoalSpec;

/// `[experiment]` keys the report shows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExperimentInfo {
    /// Experiment name; names `results/<name>/`.
    pub name: String,
    /// Free-text description.
    pub description: String,
    /// Training seeds.
    pub seeds: Vec<u64>,
}

/// `[rollout]` keys the report shows (the training range is `vx` × `vy`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RolloutInfo {
    /// Nominal expert rollouts collected.
    pub n_rollouts: u32,
    /// Commanded segments per rollout.
    pub segments_per_rollout: u32,
    /// Training range of the forward velocity, m/s.
    pub vx: [f64; 2],
    /// Training range of the lateral velocity, m/s.
    pub vy: [f64; 2],
    /// Segment duration range, s.
    pub duration: [f64; 2],
    /// Gait sampling weights.
    pub gaits: BTreeMap<String, f64>,
    /// Perturbed states per nominal state.
    pub perturbations_per_state: u32,
    /// Probability that a later segment keeps the previous segment's (vx, vy).
    pub hold_velocity: f64,
}

/// The typed params of the plot stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReportParams {
    /// `[experiment]`.
    pub experiment: ExperimentInfo,
    /// `[robot]`.
    pub robot: RobotSection,
    /// `[rollout]` (subset).
    pub rollout: RolloutInfo,
    /// `[goals]`: policy name -> goal representation (fixes each policy's colour and label).
    pub goals: BTreeMap<String, GoalSpec>,
    /// `[network]`.
    pub network: NetworkSection,
    /// `[train]`.
    pub train: TrainSection,
    /// `[[eval]]` grids by name.
    pub eval: BTreeMap<String, EvalGrid>,
    /// `[plot]`.
    pub plot: PlotSection,
}

impl ReportParams {
    /// Names of the `[[eval]]` grids that command speed × direction (drawn as Fig. 5).
    pub fn polar_grids(&self) -> std::collections::BTreeSet<String> {
        self.eval
            .iter()
            .filter(|(_, g)| g.is_polar())
            .map(|(n, _)| n.clone())
            .collect()
    }

    /// The report params of a resolved configuration.
    pub fn from_config(config: &Config) -> Self {
        let r = &config.rollout;
        Self {
            experiment: ExperimentInfo {
                name: config.experiment.name.clone(),
                description: config.experiment.description.clone(),
                seeds: config.experiment.seeds.clone(),
            },
            robot: config.robot.clone(),
            rollout: RolloutInfo {
                n_rollouts: r.n_rollouts,
                segments_per_rollout: r.segments_per_rollout,
                vx: r.vx,
                vy: r.vy,
                duration: r.duration,
                gaits: r.gaits.clone(),
                perturbations_per_state: r.perturbations_per_state,
                hold_velocity: r.hold_velocity,
            },
            goals: config.goals.clone(),
            network: config.network.clone(),
            train: config.train.clone(),
            eval: config
                .eval
                .iter()
                .map(|g| (g.name.clone(), g.clone()))
                .collect(),
            plot: config.plot.clone(),
        }
    }
}
