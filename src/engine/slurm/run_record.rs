//! The record of what a Slurm run submitted, `results/cache/.slurm/runs/<experiment>.json`, and
//! where job logs go, `results/cache/.slurm/logs/<experiment>/`. `status` reads the record to
//! show a detached run; a later run adopts its still-queued jobs instead of submitting twice.
//! The folder starts with a dot so cache listings and `gc` never take it for a stage.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::engine::store::{write_atomic, Store};

use super::error::SlurmError;

/// One submitted job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SubmittedJob {
    /// Stage instance id.
    pub instance: String,
    /// The key the job computes.
    pub key: String,
    /// Slurm job id.
    pub job: String,
    /// Its output file.
    pub log: PathBuf,
}

/// Every job the last Slurm run of an experiment submitted or adopted.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Experiment name.
    pub experiment: String,
    /// When the run submitted, seconds since the Unix epoch.
    pub submitted_unix_s: f64,
    /// Its jobs, in topological order.
    pub jobs: Vec<SubmittedJob>,
}

fn safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '~'
            }
        })
        .collect()
}

/// `results/cache/.slurm`.
pub fn slurm_dir(store: &Store) -> PathBuf {
    store.cache_dir().join(".slurm")
}

/// The record file of an experiment.
pub fn record_path(store: &Store, experiment: &str) -> PathBuf {
    slurm_dir(store)
        .join("runs")
        .join(format!("{}.json", safe(experiment)))
}

/// The log file pattern of one instance's job (`%j` is the job id).
pub fn log_pattern(store: &Store, experiment: &str, instance: &str) -> PathBuf {
    slurm_dir(store)
        .join("logs")
        .join(safe(experiment))
        .join(format!("{}-%j.log", safe(instance)))
}

impl RunRecord {
    /// Reads an experiment's record; `None` when it has none.
    pub fn read(store: &Store, experiment: &str) -> Result<Option<Self>, SlurmError> {
        let path = record_path(store, experiment);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => {
                return Err(SlurmError::Record {
                    action: "reading the Slurm run record",
                    path,
                    message: e.to_string(),
                })
            }
        };
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| SlurmError::Record {
                action: "parsing the Slurm run record",
                path,
                message: e.to_string(),
            })
    }

    /// Writes it atomically.
    pub fn write(&self, store: &Store) -> Result<(), SlurmError> {
        let path = record_path(store, &self.experiment);
        let text = serde_json::to_string_pretty(self).map_err(|e| SlurmError::Record {
            action: "encoding the Slurm run record",
            path: path.clone(),
            message: e.to_string(),
        })?;
        write_atomic(&path, &text)?;
        Ok(())
    }

    /// The job recorded for an instance at a key.
    pub fn job_for(&self, instance: &str, key: &str) -> Option<&SubmittedJob> {
        self.jobs
            .iter()
            .find(|j| j.instance == instance && j.key == key)
    }
}

/// Makes the log folder of an experiment.
pub fn create_log_dir(store: &Store, experiment: &str) -> Result<(), SlurmError> {
    let dir = log_pattern(store, experiment, "x")
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| slurm_dir(store));
    std::fs::create_dir_all(&dir).map_err(crate::engine::EngineError::io(
        "creating the Slurm log folder",
        &dir,
    ))?;
    Ok(())
}
