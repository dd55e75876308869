//! The plot stage: turns the eval and train stages' tables into figures, summary tables and
//! `report.md` (the work is in [`crate::stages::report`]; this file is the engine glue).
//!
//! Register it after eval, depending on every eval and train instance:
//! ```text
//! .stage("plot", |r, made| {
//!     let mut inst = StageInstance::new("plot", Plot::new(&r.config));
//!     for m in made.iter().filter(|m| m.stage.name() == "eval" || m.stage.name() == "train") {
//!         inst = inst.after(m.id.clone());
//!     }
//!     Ok(vec![inst])
//! })
//! ```

use std::path::{Path, PathBuf};

use crate::config::Config;
use crate::engine::stage::params_json;
use crate::engine::{Stage, StageContext, StageError, Summary};

use super::code_not_run::no_expert_no_physics;
use super::report::{render_report, ReportInputs, ReportParams};

/// The plot/report stage with its params (`[plot]`, eval grids, goals, training range, ...).
#[derive(Debug, Clone)]
pub struct Plot {
    params: ReportParams,
}

impl Plot {
    /// The stage for a resolved configuration.
    pub fn new(config: &Config) -> Self {
        Self {
            params: ReportParams::from_config(config),
        }
    }

    /// The stage with explicit params.
    pub fn from_params(params: ReportParams) -> Self {
        Self { params }
    }

    /// Its params.
    pub fn params_typed(&self) -> &ReportParams {
        &self.params
    }
}

impl Stage for Plot {
    fn name(&self) -> &str {
        "plot"
    }

    fn version(&self) -> u32 {
        1
    }

    fn params(&self) -> serde_json::Value {
        params_json(&self.params)
    }

    fn modules(&self) -> Vec<String> {
        // The engine derives every file this one reaches (engine::source_graph).
        vec![file!().to_string()]
    }

    fn modules_not_run(&self) -> Vec<String> {
        // The report reads tables; it never steps a robot or asks an expert.
        no_expert_no_physics()
    }

    fn run(&self, ctx: &StageContext<'_>, out: &Path) -> Result<Summary, StageError> {
        let dirs = |stage: &str| -> Vec<PathBuf> {
            ctx.upstream_of(stage).map(|u| u.dir.clone()).collect()
        };
        let inputs = ReportInputs {
            params: self.params.clone(),
            eval_dirs: dirs("eval"),
            train_dirs: dirs("train"),
        };
        Ok(render_report(&inputs, out)?)
    }
}
