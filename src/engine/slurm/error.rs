//! Errors of the Slurm executor: a client command that could not run or failed, unreadable
//! settings, the store.

use std::path::PathBuf;

use crate::engine::EngineError;

/// What stops a Slurm run (a failed job is an outcome of its stage, not an error).
#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    /// A Slurm client program could not be started.
    #[error("cannot run `{program}`: {source} (is Slurm's client installed and on PATH, and SLURM_CONF set?)")]
    Spawn {
        /// The program.
        program: String,
        /// Why.
        source: std::io::Error,
    },
    /// A Slurm client program exited with an error.
    #[error("`{command}` failed ({status}): {stderr}")]
    Command {
        /// The command line.
        command: String,
        /// Its exit status.
        status: String,
        /// What it printed on stderr.
        stderr: String,
    },
    /// `sbatch --parsable` printed something other than a job id.
    #[error("`sbatch` for stage `{instance}` printed `{output}`, expected a job id")]
    BadJobId {
        /// The stage instance being submitted.
        instance: String,
        /// What sbatch printed.
        output: String,
    },
    /// `[execution.slurm.<kind>]` names a stage kind the experiment does not have.
    #[error("`[execution.slurm.{kind}]` names no stage kind of this experiment; expected one of: {available}")]
    UnknownStageKind {
        /// The kind named.
        kind: String,
        /// The experiment's stage kinds.
        available: String,
    },
    /// A setting has a value Slurm cannot take.
    #[error("`{key}` in the execution settings: expected {expected}, got {got}")]
    BadSetting {
        /// Dotted key.
        key: String,
        /// What is accepted.
        expected: String,
        /// What was given.
        got: String,
    },
    /// The run record of a detached run.
    #[error("{action} `{}`: {message}", path.display())]
    Record {
        /// What was being done.
        action: &'static str,
        /// The record file.
        path: PathBuf,
        /// Why it failed.
        message: String,
    },
    /// The results store.
    #[error("{0}")]
    Engine(#[from] EngineError),
}
