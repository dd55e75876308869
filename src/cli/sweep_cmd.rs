//! `run FILE --sweep ...` and `show FILE --sweep ...`: the variants of a sweep as one local run
//! (shared instances once), then one view and index per variant; `show` tables the variants
//! with only the parameters that vary.

use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

use crate::engine::graph::{Graph, Node};
use crate::engine::slurm::{SlurmSettings, SubmitOptions};
use crate::engine::{executor, show, view, Outcome, Pipeline, RunOptions, Store};

use super::sweep::{merged_graph, variants, Variant};
use super::{slurm_cmd, CliError};

/// Where a sweep runs: in this process, or on Slurm (then with its settings).
pub enum SweepExecutor<'a> {
    /// The local executor.
    Local,
    /// The Slurm executor: settings, and whether to return after submitting.
    Slurm {
        /// `[execution.slurm]`.
        settings: &'a SlurmSettings,
        /// `--detach`.
        detach: bool,
    },
}

/// Runs every variant (of a sweep, or of several experiment files) as one DAG and refreshes
/// each variant's view.
pub fn run_sweep(
    variants: &[Variant],
    store: &Store,
    opts: &RunOptions,
    executor_kind: SweepExecutor<'_>,
    pipeline: &Pipeline,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let merged = merged_graph(variants)?;
    let graph = &merged.graph;
    let Some(first) = variants.first() else {
        return Err(CliError::Input("no experiment to run".into()));
    };
    let mut names: Vec<&str> = variants.iter().map(|v| v.experiment.name()).collect();
    names.dedup();
    let name = format!("{}~sweep", names.join("+"));
    let opts = RunOptions {
        refresh_view: false,
        index_aliases: index_aliases(variants, graph),
        ..opts.clone()
    };
    let report = match executor_kind {
        SweepExecutor::Local => {
            let report = executor::run(graph, store, &name, &opts)?;
            for (id, outcome) in &report.outcomes {
                match outcome {
                    Outcome::Failed(msg) => writeln!(out, "failed  {id}: {msg}")?,
                    Outcome::Skipped(msg) => writeln!(out, "skipped {id}: {msg}")?,
                    _ => {}
                }
            }
            writeln!(out, "{}", report.summary_line())?;
            report
        }
        SweepExecutor::Slurm { settings, detach } => {
            let commands = variants
                .iter()
                .map(|v| slurm_cmd::stage_command(store.root(), &v.file, &v.sets))
                .collect::<Result<Vec<_>, _>>()?;
            let job_command = |node: &Node| match merged.origin.get(node.id()) {
                Some((vi, id)) => (commands[*vi].clone(), id.clone()),
                // Every merged id has an origin; the first command is a safe fallback.
                None => (commands[0].clone(), node.id().to_string()),
            };
            let submit = SubmitOptions {
                run: opts.clone(),
                detach,
            };
            match slurm_cmd::submit_and_report(
                graph,
                store,
                &name,
                settings,
                &job_command,
                &submit,
                &first.file,
                out,
            )? {
                Some(report) => report,
                None => return Ok(()),
            }
        }
    };
    let instances: usize = variants
        .iter()
        .map(|v| v.experiment.graph.nodes().len())
        .sum();
    writeln!(
        out,
        "merged: {} variants, {} instances, {} distinct",
        variants.len(),
        instances,
        graph.nodes().len()
    )?;
    for v in variants {
        let name = v.view_name();
        for node in v.experiment.graph.nodes() {
            if store.is_committed(node.stage(), &node.key) {
                executor::record_index(store, &name, node)?;
            }
        }
        let dir = view::refresh(&v.experiment.graph, store, &name)?;
        super::view_freshness::ViewRecord::of(&v.experiment, &v.file, &v.sets, store)
            .write(&dir)?;
        writeln!(out, "view: {}", dir.display())?;
    }
    let index = super::results_index::write_index(store.root(), pipeline)?;
    writeln!(out, "index: {}", index.display())?;
    if report.failed() > 0 {
        return Err(CliError::StagesFailed {
            failed: report.failed(),
        });
    }
    Ok(())
}

/// Merged instance id -> (variant view, its id there) for every variant that has it.
fn index_aliases(variants: &[Variant], merged: &Graph) -> HashMap<String, Vec<(String, String)>> {
    let by_key: HashMap<(&str, &str), &str> = merged
        .nodes()
        .iter()
        .map(|n| ((n.stage(), n.key.as_str()), n.id()))
        .collect();
    let mut aliases: HashMap<String, Vec<(String, String)>> = HashMap::new();
    for v in variants {
        let view = v.view_name();
        for n in v.experiment.graph.nodes() {
            if let Some(id) = by_key.get(&(n.stage(), n.key.as_str())) {
                aliases
                    .entry(id.to_string())
                    .or_default()
                    .push((view.clone(), n.id().to_string()));
            }
        }
    }
    aliases
}

/// `show FILE --sweep ...`: the metrics tables of the variants.
pub fn show_sweep(
    file: &Path,
    sweeps: &[String],
    pipeline: &Pipeline,
    store: &Store,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let variants = variants(file, &[], sweeps, pipeline)?;
    let names: Vec<String> = variants.iter().map(|v| v.view_name()).collect();
    let shown: Vec<show::Shown<'_>> = variants
        .iter()
        .zip(&names)
        .map(|(v, name)| show::Shown {
            experiment: name,
            graph: &v.experiment.graph,
        })
        .collect();
    write!(out, "{}", show::show(&shown, store))?;
    Ok(())
}
