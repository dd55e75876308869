//! `run --executor slurm` and `status`: the CLI side of the Slurm executor (how a job calls
//! gaitlab back, what is printed).

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::engine::slurm::{self, SlurmClient, SlurmSettings, StageCommand, SubmitOptions};
use crate::engine::{Experiment, Outcome, Store};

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

/// Submits the experiment and (unless detached) waits, printing what a local run prints.
pub fn run_on_slurm(
    exp: &Experiment,
    store: &Store,
    settings: &SlurmSettings,
    command: &StageCommand,
    opts: &SubmitOptions,
    file: &Path,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let r = slurm::run(
        &exp.graph,
        store,
        exp.name(),
        settings,
        command,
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
        return Ok(());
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
    writeln!(out, "view: {}", store.root().join(exp.name()).display())?;
    if r.interrupted {
        return Err(CliError::Interrupted {
            submitted: r.submitted.len(),
        });
    }
    if r.report.failed() > 0 {
        return Err(CliError::StagesFailed {
            failed: r.report.failed(),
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
