//! `gaitlab status FILE`: where each stage of an experiment stands, from the cache (committed
//! means done) and, for the rest, the jobs of its last Slurm submission.

use std::fmt::Write;

use crate::engine::graph::Graph;
use crate::engine::Store;

use super::client::SlurmClient;
use super::error::SlurmError;
use super::job_info::JobState;
use super::run_record::RunRecord;

/// One line per stage instance and a closing count line.
pub fn status(
    graph: &Graph,
    store: &Store,
    experiment: &str,
    client: &SlurmClient,
) -> Result<String, SlurmError> {
    let record = RunRecord::read(store, experiment)?.unwrap_or_default();
    let pending_jobs: Vec<String> = graph
        .nodes()
        .iter()
        .filter(|n| !store.is_committed(n.stage(), &n.key))
        .filter_map(|n| record.job_for(n.id(), &n.key).map(|j| j.job.clone()))
        .collect();
    let queue = client.queue(&pending_jobs)?;
    let width = graph
        .nodes()
        .iter()
        .map(|n| n.id().len())
        .max()
        .unwrap_or(5)
        .max(5);
    let mut out = String::new();
    let mut counts = [0usize; 5]; // done, running, pending, failed, not submitted
    for node in graph.nodes() {
        let id = node.id();
        let (what, detail) = if store.is_committed(node.stage(), &node.key) {
            counts[0] += 1;
            ("done".to_string(), format!("key {}", &node.key[..12]))
        } else if let Some(job) = record.job_for(id, &node.key) {
            let state = match queue.get(&job.job) {
                Some(e) => Some((e.state.clone(), e.reason.clone())),
                None => client
                    .show_job(&job.job)?
                    .map(|info| (info.state, info.reason)),
            };
            match state {
                Some((JobState::Running, _)) => {
                    counts[1] += 1;
                    ("running".into(), format!("job {}", job.job))
                }
                Some((JobState::Pending, reason)) => {
                    counts[2] += 1;
                    ("pending".into(), format!("job {} ({reason})", job.job))
                }
                Some((s, _)) => {
                    counts[3] += 1;
                    (
                        s.name().to_lowercase(),
                        format!("job {}, log {}", job.job, job.log.display()),
                    )
                }
                None => {
                    counts[3] += 1;
                    (
                        "lost".into(),
                        format!(
                            "job {} is no longer known to Slurm and committed nothing; log {}",
                            job.job,
                            job.log.display()
                        ),
                    )
                }
            }
        } else {
            counts[4] += 1;
            ("not submitted".into(), String::new())
        };
        let _ = writeln!(out, "{id:<width$}  {what:<13} {detail}");
    }
    let _ = writeln!(
        out,
        "{experiment}: {} done, {} running, {} pending, {} failed, {} not submitted",
        counts[0], counts[1], counts[2], counts[3], counts[4]
    );
    Ok(out)
}
