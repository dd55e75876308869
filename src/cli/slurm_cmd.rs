//! `run --executor slurm` and `status`: the CLI side of the Slurm executor (how a job calls
//! gaitlab back, what is printed).

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::engine::slurm::{self, SlurmClient, SlurmSettings, StageCommand, SubmitOptions};
use crate::engine::{Experiment, Graph, Outcome, Pipeline, RunReport, Store};

use super::CliError;

/// Environment variable naming the gaitlab binary jobs run (default: this program).
pub const BIN_ENV: &str = "GAITLAB_BIN";

/// An absolute path (relative to the current directory), as jobs start elsewhere.
pub fn absolute(path: &Path) -> Result<PathBuf, CliError> {
    std::path::absolute(path)
        .map_err(|e| CliError::Input(format!("cannot make `{}` absolute: {e}", path.display())))
}

/// How a job runs one stage: this binary (or `$GAITLAB_BIN`), the absolute results folder,
/// `stage-run`, the experiment file and its `--set` overrides, in the current directory.
pub fn stage_command(
    results: &Path,
    file: &Path,
    sets: &[String],
) -> Result<StageCommand, CliError> {
    let program = match std::env::var_os(BIN_ENV) {
        Some(p) => PathBuf::from(p),
        None => std::env::current_exe().map_err(|e| {
            CliError::Input(format!("cannot find this program's path for the jobs: {e}"))
        })?,
    };
    let workdir = std::env::current_dir()
        .map_err(|e| CliError::Input(format!("cannot read the current folder: {e}")))?;
    let mut args = vec![
        "--results".to_string(),
        absolute(results)?.display().to_string(),
        "stage-run".into(),
        file.display().to_string(),
    ];
    for s in sets {
        args.push("--set".into());
        args.push(s.clone());
    }
    Ok(StageCommand {
        program,
        args,
        workdir,
    })
}

/// Submits `graph` to Slurm (each node's job from `job_command`) and, unless detached, waits,
/// printing each failed or skipped stage and the summary as a local run does. Returns the report,
/// or `None` after a detached submission; an interrupted wait is an error.
#[allow(clippy::too_many_arguments)] // the run's parts, each used once; a struct would only rename them
pub fn submit_and_report(
    graph: &Graph,
    store: &Store,
    experiment: &str,
    settings: &SlurmSettings,
    job_command: &slurm::JobCommandFor<'_>,
    opts: &SubmitOptions,
    file: &Path,
    out: &mut dyn Write,
) -> Result<Option<RunReport>, CliError> {
    let r = slurm::run(
        graph,
        store,
        experiment,
        settings,
        job_command,
        opts,
        &SlurmClient,
    )?;
    if r.detached {
        for j in r.submitted.iter().chain(&r.adopted) {
            writeln!(out, "queued  {} as Slurm job {}", j.instance, j.job)?;
        }
        writeln!(
            out,
            "slurm: {} job(s) submitted, {} already queued, {} cached; follow with `gaitlab --results {} status {}`",
            r.submitted.len(),
            r.adopted.len(),
            r.report.cached(),
            store.root().display(),
            file.display()
        )?;
        return Ok(None);
    }
    for (id, outcome) in &r.report.outcomes {
        match outcome {
            Outcome::Failed(msg) => writeln!(out, "failed  {id}: {msg}")?,
            Outcome::Skipped(msg) => writeln!(out, "skipped {id}: {msg}")?,
            _ => {}
        }
    }
    writeln!(
        out,
        "{} (slurm: {} job(s) submitted)",
        r.report.summary_line(),
        r.submitted.len()
    )?;
    if r.interrupted {
        return Err(CliError::Interrupted {
            submitted: r.submitted.len(),
        });
    }
    Ok(Some(r.report))
}

/// Where a Slurm run's experiment came from: what its view record and the index re-plan.
pub struct RunOrigin<'a> {
    /// The experiment file.
    pub file: &'a Path,
    /// Its `--set` overrides.
    pub sets: &'a [String],
    /// The pipeline that builds its graph.
    pub pipeline: &'a Pipeline,
}

/// `run --executor slurm` of one experiment.
pub fn run_on_slurm(
    exp: &Experiment,
    store: &Store,
    settings: &SlurmSettings,
    command: &StageCommand,
    opts: &SubmitOptions,
    origin: &RunOrigin<'_>,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let RunOrigin {
        file,
        sets,
        pipeline,
    } = *origin;
    let job_command = slurm::same_command(command);
    let Some(report) = submit_and_report(
        &exp.graph,
        store,
        exp.name(),
        settings,
        &job_command,
        opts,
        file,
        out,
    )?
    else {
        return Ok(());
    };
    let view = super::view_freshness::ViewRecord::record_view(exp, file, sets, store)?;
    writeln!(out, "view: {}", view.display())?;
    let index = super::results_index::write_index(store.root(), pipeline)?;
    writeln!(out, "index: {}", index.display())?;
    if report.failed() > 0 {
        return Err(CliError::StagesFailed {
            failed: report.failed(),
        });
    }
    Ok(())
}

/// `gaitlab status FILE`.
pub fn status(exp: &Experiment, store: &Store, out: &mut dyn Write) -> Result<(), CliError> {
    write!(
        out,
        "{}",
        slurm::status::status(&exp.graph, store, exp.name(), &SlurmClient)?
    )?;
    Ok(())
}
