//! Errors of the policy module: every variant says what was expected and what was found.

use std::path::PathBuf;

/// Everything that can go wrong while building, training, saving, loading or running a policy.
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    /// A buffer or matrix has the wrong number of elements.
    #[error("{what}: expected {expected} values, got {got}")]
    Dimension {
        /// Which buffer.
        what: String,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A configuration value is out of range or inconsistent.
    #[error("invalid {key}: {reason}")]
    InvalidConfig {
        /// Config key (e.g. `train.batch_size`).
        key: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The dataset cannot be trained on (empty, non-finite values, too few rollouts).
    #[error("dataset: {0}")]
    Dataset(String),
    /// A layout is malformed or does not match the data / weights it goes with.
    #[error("layout: {0}")]
    Layout(String),
    /// Reading or writing a checkpoint file failed.
    #[error("{path}: {source}")]
    Io {
        /// File involved.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// A checkpoint file exists but its content is not a valid policy.
    #[error("{path}: {reason}")]
    Checkpoint {
        /// File involved.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// The tensor backend (dfdx) reported an error.
    #[error("tensor backend: {0}")]
    Backend(String),
    /// The rayon thread pool for training could not be built.
    #[error("training thread pool: {0}")]
    ThreadPool(String),
    /// A state the training code rules out was reached: a gaitlab bug, not a bad input.
    #[error("internal error (please report it): {0}")]
    Internal(String),
}
