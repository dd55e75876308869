//! `run FILE --sweep ...` and `show FILE --sweep ...`: the variants of a sweep as one local run
//! (shared instances once), then one view and index per variant; `show` tables the variants
//! with only the parameters that vary.

use std::io::Write;
use std::path::Path;

use crate::engine::{executor, show, view, Outcome, Pipeline, RunOptions, Store};

use super::sweep::{merged_graph, variants};
use super::CliError;

/// Runs every variant of the sweep as one DAG and refreshes `results/<name>~<variant>/` each.
pub fn run_sweep(
    file: &Path,
    sets: &[String],
    sweeps: &[String],
    pipeline: &Pipeline,
    store: &Store,
    opts: &RunOptions,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let variants = variants(file, sets, sweeps, pipeline)?;
    let graph = merged_graph(&variants)?;
    let base = variants
        .first()
        .map(|v| v.experiment.name().to_string())
        .unwrap_or_default();
    let opts = RunOptions {
        refresh_view: false,
        ..opts.clone()
    };
    let report = executor::run(&graph, store, &format!("{base}~sweep"), &opts)?;
    for (id, outcome) in &report.outcomes {
        match outcome {
            Outcome::Failed(msg) => writeln!(out, "failed  {id}: {msg}")?,
            Outcome::Skipped(msg) => writeln!(out, "skipped {id}: {msg}")?,
            _ => {}
        }
    }
    let instances: usize = variants
        .iter()
        .map(|v| v.experiment.graph.nodes().len())
        .sum();
    writeln!(
        out,
        "{} ({} variants, {} instances, {} distinct)",
        report.summary_line(),
        variants.len(),
        instances,
        graph.nodes().len()
    )?;
    for v in &variants {
        let name = v.view_name();
        for node in v.experiment.graph.nodes() {
            if store.is_committed(node.stage(), &node.key) {
                executor::record_index(store, &name, node)?;
            }
        }
        let dir = view::refresh(&v.experiment.graph, store, &name)?;
        writeln!(out, "view: {}", dir.display())?;
    }
    if report.failed() > 0 {
        return Err(CliError::StagesFailed {
            failed: report.failed(),
        });
    }
    Ok(())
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
