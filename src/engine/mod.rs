//! Stage graph, content-addressed keys, cache store, locks and the run/plan/diff/why commands.
//!
//! ```no_run
//! use gaitlab::engine::{Experiment, Pipeline, RunOptions, Store};
//! # fn pipeline() -> Pipeline { Pipeline::new() }
//! let exp = Experiment::load("experiments/smoke.toml".as_ref(), &[], &pipeline())?;
//! let store = Store::new("results");
//! print!("{}", exp.plan(&store, &[])?);
//! let report = exp.run(&store, &RunOptions::default())?;
//! println!("{}", report.summary_line());
//! # Ok::<(), gaitlab::engine::EngineError>(())
//! ```
//!
//! Invariants: keys are computed before anything runs (so `plan` tells the truth); a stage
//! writes only into its scratch folder; the manifest is written last and the folder renamed into
//! place, which is the commit point; only a committed entry is a hit.

pub mod cargo_lock;
pub mod code_inputs;
pub mod code_text;
pub mod diff;
pub mod error;
pub mod executor;
pub mod gc;
pub mod graph;
pub mod index;
pub mod key;
pub mod lock;
pub mod pipeline;
pub mod plan;
pub mod provenance;
pub mod show;
pub mod slurm;
pub mod source_graph;
pub mod stage;
pub mod store;
pub mod tree;
pub mod view;
pub mod why;

use std::path::Path;

use crate::config::{self, Resolved};

pub use error::EngineError;
pub use executor::{Outcome, RunOptions, RunReport};
pub use graph::Graph;
pub use key::KeyPreimage;
pub use pipeline::Pipeline;
pub use plan::{Plan, Status};
pub use stage::{Stage, StageContext, StageError, StageInstance, Summary};
pub use store::Store;

/// A resolved experiment and its stage graph.
pub struct Experiment {
    /// The resolved configuration.
    pub resolved: Resolved,
    /// Its stages with keys.
    pub graph: Graph,
}

impl Experiment {
    /// Resolves `path` with `--set` overrides and builds the graph through `pipeline`.
    pub fn load(path: &Path, sets: &[String], pipeline: &Pipeline) -> Result<Self, EngineError> {
        let resolved = config::load(path, sets)?;
        let graph = pipeline.build(&resolved)?;
        Ok(Self { resolved, graph })
    }

    /// The experiment's name.
    pub fn name(&self) -> &str {
        &self.resolved.config.experiment.name
    }

    /// Runs it.
    pub fn run(&self, store: &Store, opts: &RunOptions) -> Result<RunReport, EngineError> {
        executor::run(&self.graph, store, self.name(), opts)
    }

    /// Plans it.
    pub fn plan(&self, store: &Store, force: &[String]) -> Result<Plan, EngineError> {
        plan::plan(
            &self.graph,
            store,
            self.name(),
            &self.resolved.provenance,
            force,
        )
    }

    /// Explains a stage's key change.
    pub fn why(&self, store: &Store, selector: &str) -> Result<String, EngineError> {
        why::why(
            &self.graph,
            store,
            self.name(),
            &self.resolved.provenance,
            selector,
        )
    }
}
