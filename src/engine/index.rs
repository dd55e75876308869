//! The record of each experiment's last run: `results/cache/index/<experiment>/<instance>.json`
//! points at the key (and preimage) an instance had last time, so `plan` and `why` can explain
//! what changed since.

use std::fs;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::error::EngineError;
use super::key::KeyPreimage;
use super::store::{write_atomic, Store};

/// The last key of one stage instance in one experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IndexRecord {
    /// Instance id.
    pub instance: String,
    /// Its key at the last run.
    pub key: String,
    /// The preimage of that key.
    pub preimage: KeyPreimage,
}

fn encode(id: &str) -> String {
    id.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '~'
            }
        })
        .collect()
}

/// Path of an instance's record.
pub fn record_path(store: &Store, experiment: &str, instance: &str) -> PathBuf {
    store
        .cache_dir()
        .join("index")
        .join(encode(experiment))
        .join(format!("{}.json", encode(instance)))
}

/// Reads the last record, if any.
pub fn read(store: &Store, experiment: &str, instance: &str) -> Option<IndexRecord> {
    let text = fs::read_to_string(record_path(store, experiment, instance)).ok()?;
    serde_json::from_str(&text).ok()
}

/// Writes the record (skipped when identical, so a no-op rerun writes nothing).
pub fn write(store: &Store, experiment: &str, record: &IndexRecord) -> Result<(), EngineError> {
    let path = record_path(store, experiment, &record.instance);
    if read(store, experiment, &record.instance).as_ref() == Some(record) {
        return Ok(());
    }
    let text = serde_json::to_string_pretty(record).map_err(|e| EngineError::Encode {
        path: path.clone(),
        message: e.to_string(),
    })?;
    write_atomic(&path, &text)
}
