//! `gaitlab stage-run FILE --stage ID [--key KEY]`: computes exactly one stage instance through
//! the cache's commit protocol (per-key lock, scratch, manifest, rename), exiting as a hit when
//! its key is already committed. This is what each Slurm job runs.

use std::io::Write;
use std::path::Path;

use crate::engine::{executor, Experiment, Outcome, Pipeline, RunOptions, Store};

use super::CliError;

/// `SLURM_CPUS_PER_TASK` sizes the thread pool of a job unless `RAYON_NUM_THREADS` is set, so a
/// one-CPU job does not run a thread per core of a shared node (outputs do not depend on it).
fn size_thread_pool_from_slurm() {
    if std::env::var_os("RAYON_NUM_THREADS").is_some() {
        return;
    }
    let Some(n) = std::env::var("SLURM_CPUS_PER_TASK")
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        .filter(|n| *n > 0)
    else {
        return;
    };
    // Fails only when a pool already exists, which then stays as it is.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build_global();
}

/// The arguments of `stage-run` besides the results store.
pub struct StageRunArgs<'a> {
    /// Experiment file.
    pub file: &'a Path,
    /// `--set` overrides.
    pub sets: &'a [String],
    /// Instance id.
    pub stage: &'a str,
    /// The key the submitter computed, when given.
    pub key: Option<&'a str>,
    /// Recompute even when committed.
    pub force: bool,
    /// Draw progress bars.
    pub progress: bool,
    /// Write the experiment's index record.
    pub record_index: bool,
}

/// Runs one instance; a failed stage is an error (non-zero exit, so `afterok` dependants stop).
pub fn stage_run(
    a: &StageRunArgs<'_>,
    pipeline: &Pipeline,
    store: &Store,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    size_thread_pool_from_slurm();
    let exp = Experiment::load(a.file, a.sets, pipeline)?;
    let node = exp
        .graph
        .get(a.stage)
        .ok_or_else(|| CliError::UnknownInstance {
            file: a.file.to_path_buf(),
            instance: a.stage.to_string(),
            available: exp
                .graph
                .nodes()
                .iter()
                .map(|n| n.id().to_string())
                .collect::<Vec<_>>()
                .join(", "),
        })?;
    if let Some(expected) = a.key {
        if expected != node.key {
            return Err(CliError::StaleKey {
                file: a.file.to_path_buf(),
                instance: a.stage.to_string(),
                expected: expected.to_string(),
                got: node.key.clone(),
            });
        }
    }
    let opts = RunOptions {
        progress: a.progress,
        record_index: a.record_index,
        ..RunOptions::default()
    };
    let key = &node.key[..12];
    match executor::run_one(&exp.graph, store, exp.name(), a.stage, a.force, &opts)? {
        Outcome::Ran { seconds } => {
            writeln!(out, "ran    {} ({seconds:.2} s, key {key})", a.stage)?
        }
        Outcome::Cached => writeln!(out, "cached {} (key {key})", a.stage)?,
        Outcome::Reused => writeln!(
            out,
            "reused {} (key {key}, computed by a concurrent run)",
            a.stage
        )?,
        Outcome::Failed(msg) => {
            writeln!(out, "failed {}: {msg}", a.stage)?;
            return Err(CliError::StagesFailed { failed: 1 });
        }
        Outcome::Skipped(msg) => {
            writeln!(out, "skipped {}: {msg}", a.stage)?;
            return Err(CliError::StagesFailed { failed: 1 });
        }
    }
    Ok(())
}
