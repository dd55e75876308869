//! Engine errors: configuration, graph construction, store I/O, selectors.

use std::path::PathBuf;

use crate::config::ConfigError;

/// Anything that stops the engine before or between stages (a failing stage is an outcome,
/// not an error, so `--keep-going` can carry on).
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// The experiment file did not resolve.
    #[error("{0}")]
    Config(#[from] ConfigError),
    /// The pipeline has no stage factories.
    #[error("no stages registered for this experiment kind: the pipeline is empty (register stage factories in src/cli/pipeline.rs)")]
    NoStages,
    /// A stage factory failed.
    #[error("building the `{factory}` stages: {message}")]
    Factory {
        /// Factory name.
        factory: String,
        /// Its error.
        message: String,
    },
    /// The stage instances do not form a valid DAG.
    #[error("invalid stage graph: {0}")]
    Graph(String),
    /// A stage depends on a source module that does not exist.
    #[error("stage `{instance}` depends on `src/{module}`, which has no source files")]
    UnknownModule {
        /// Instance id.
        instance: String,
        /// Module named by the stage.
        module: String,
    },
    /// `--only` / `--force` / `why` named no stage.
    #[error("no stage matches `{selector}`; stages: {available}")]
    UnknownSelector {
        /// The selector given.
        selector: String,
        /// Instance ids, comma separated.
        available: String,
    },
    /// `stage-run` was asked for an instance whose upstream output is not in the cache.
    #[error(
        "stage `{instance}` needs `{upstream}` (key {key}), which is not committed in the cache"
    )]
    UpstreamNotCommitted {
        /// The instance asked for.
        instance: String,
        /// The missing upstream instance.
        upstream: String,
        /// Its expected key.
        key: String,
    },
    /// A file or folder of the results store.
    #[error("{action} `{}`: {source}", path.display())]
    Io {
        /// What was being done.
        action: &'static str,
        /// The path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A JSON record in the store could not be written.
    #[error("encoding `{}`: {message}", path.display())]
    Encode {
        /// The path.
        path: PathBuf,
        /// The serde message.
        message: String,
    },
}

impl EngineError {
    /// Wraps an I/O error with the action and path.
    pub fn io(
        action: &'static str,
        path: impl Into<PathBuf>,
    ) -> impl FnOnce(std::io::Error) -> EngineError {
        let path = path.into();
        move |source| EngineError::Io {
            action,
            path,
            source,
        }
    }
}
