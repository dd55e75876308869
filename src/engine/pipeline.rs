//! The stage registry: factories that turn a resolved configuration into stage instances.
//!
//! The engine hard-codes no stage. The real pipeline registers its factories in order
//! (collect, then train, eval, plot); each factory sees the instances made before it so it can
//! wire its upstream ids:
//!
//! ```text
//! Pipeline::new()
//!     .stage("collect", |r, _| Ok(vec![StageInstance::new("collect", Collect::from(r)?)]))
//!     .stage("train", |r, made| Ok(r.config.goals.keys().flat_map(|g| ...).collect()))
//! ```

use crate::config::Resolved;

use super::code_inputs::CodeInputs;
use super::error::EngineError;
use super::graph::Graph;
use super::stage::{StageError, StageInstance};

/// A function from the resolved configuration (and the instances made by earlier factories) to
/// this factory's stage instances.
pub type StageFactory = Box<
    dyn Fn(&Resolved, &[StageInstance]) -> Result<Vec<StageInstance>, StageError> + Send + Sync,
>;

/// An ordered list of stage factories.
#[derive(Default)]
pub struct Pipeline {
    factories: Vec<(String, StageFactory)>,
}

impl Pipeline {
    /// An empty pipeline.
    pub fn new() -> Self {
        Self::default()
    }

    /// Registers a factory under a name (used in error messages).
    pub fn stage<F>(mut self, name: &str, factory: F) -> Self
    where
        F: Fn(&Resolved, &[StageInstance]) -> Result<Vec<StageInstance>, StageError>
            + Send
            + Sync
            + 'static,
    {
        self.factories.push((name.to_string(), Box::new(factory)));
        self
    }

    /// True when nothing is registered.
    pub fn is_empty(&self) -> bool {
        self.factories.is_empty()
    }

    /// Runs every factory in order and builds the graph.
    pub fn build(&self, resolved: &Resolved) -> Result<Graph, EngineError> {
        self.build_with(resolved, CodeInputs::embedded())
    }

    /// As [`Pipeline::build`], keying code on `code` (e.g. sources with an edit applied).
    pub fn build_with(&self, resolved: &Resolved, code: &CodeInputs) -> Result<Graph, EngineError> {
        if self.factories.is_empty() {
            return Err(EngineError::NoStages);
        }
        let mut made: Vec<StageInstance> = Vec::new();
        for (name, f) in &self.factories {
            let new = f(resolved, &made).map_err(|e| EngineError::Factory {
                factory: name.clone(),
                message: e.to_string(),
            })?;
            made.extend(new);
        }
        Graph::with_code(made, code)
    }
}
