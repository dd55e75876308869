//! The `gaitlab` command line (`run`, `stage-run`, `status`, `plan`, `diff`, `why`, `show`,
//! `gc`); `cargo xtask` forwards to the same entry point.

pub mod args;
mod controllers;
pub mod episode_args;
pub(crate) mod episode_cmd;
mod episode_controller;
pub mod execution_profile;
pub mod pipeline;
mod results_index;
mod robot_cmd;
mod slurm_cmd;
mod stage_run_cmd;
pub mod sweep;
mod sweep_cmd;
mod trained_policy;
mod view_freshness;

use std::ffi::OsString;
use std::io::Write;
use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches};

use crate::engine::{self, Experiment, Pipeline, RunOptions, Store};

pub use args::{Cli, Command};

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad arguments, or `--help` / `--version` (clap renders those).
    #[error("{0}")]
    Usage(#[from] clap::Error),
    /// The engine or the configuration.
    #[error("{0}")]
    Engine(#[from] engine::EngineError),
    /// Some stages failed.
    #[error("{failed} stage(s) failed")]
    StagesFailed {
        /// How many.
        failed: usize,
    },
    /// Writing the output.
    #[error("writing output: {0}")]
    Output(#[from] std::io::Error),
    /// A robot description or model.
    #[error("{0}")]
    Robot(#[from] crate::robot::RobotError),
    /// The simulator.
    #[error("{0}")]
    Sim(#[from] crate::sim::SimError),
    /// A figure or animation.
    #[error("{0}")]
    Plot(#[from] crate::plot::PlotError),
    /// A bad command-line value (the message names the flag).
    #[error("{0}")]
    Input(String),
    /// The Slurm executor.
    #[error("{0}")]
    Slurm(#[from] engine::slurm::SlurmError),
    /// The execution settings file.
    #[error("execution settings `{}`: {message}", path.display())]
    Profile {
        /// The file.
        path: std::path::PathBuf,
        /// What is wrong.
        message: String,
    },
    /// `stage-run --stage` named no instance of the experiment.
    #[error("`{}` has no stage instance `{instance}`; instances: {available}", file.display())]
    UnknownInstance {
        /// Experiment file.
        file: std::path::PathBuf,
        /// The id given.
        instance: String,
        /// The experiment's instance ids.
        available: String,
    },
    /// `stage-run --key` differs from the key computed now.
    #[error("stage `{instance}` of `{}`: submitted for key {expected}, but this binary and configuration give key {got} (code or configuration changed after submission; submit again)", file.display())]
    StaleKey {
        /// Experiment file.
        file: std::path::PathBuf,
        /// Instance id.
        instance: String,
        /// The key the job was submitted for.
        expected: String,
        /// The key computed now.
        got: String,
    },
    /// SIGINT or SIGTERM stopped a Slurm run; its unfinished jobs were cancelled.
    #[error("interrupted: cancelled the unfinished jobs among the {submitted} this run submitted")]
    Interrupted {
        /// Jobs the run had submitted.
        submitted: usize,
    },
}

/// `gaitlab` / `cargo xtask`: runs the command in the process arguments with the registered
/// pipeline; errors go to stderr with a non-zero exit code.
pub fn main() -> ExitCode {
    let _ = tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .try_init();
    let args: Vec<OsString> = std::env::args_os().collect();
    let stdout = std::io::stdout();
    let result = execute(args, &pipeline::pipeline(), &mut stdout.lock());
    report(result)
}

/// Prints an error the way `main` does and returns the exit code.
pub fn report(result: Result<(), CliError>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(CliError::Usage(e)) => {
            let _ = e.print();
            ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2))
        }
        Err(e) => {
            let msg = e.to_string();
            if msg.starts_with("error") {
                eprint!("{msg}");
                if !msg.ends_with('\n') {
                    eprintln!();
                }
            } else {
                eprintln!("error: {msg}");
            }
            ExitCode::FAILURE
        }
    }
}

/// Parses `args` (program name first) and runs the command against `pipeline`, writing the
/// command's output to `out`.
pub fn execute<I, T>(args: I, pipeline: &Pipeline, out: &mut dyn Write) -> Result<(), CliError>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let args: Vec<OsString> = args.into_iter().map(Into::into).collect();
    let invoked_as_xtask = args
        .first()
        .and_then(|a| std::path::Path::new(a).file_stem())
        .is_some_and(|s| s == "xtask");
    let mut command = Cli::command();
    if invoked_as_xtask {
        command = command.bin_name("cargo xtask");
    }
    let matches = command.try_get_matches_from(args)?;
    let cli = Cli::from_arg_matches(&matches)?;
    let store = Store::new(&cli.results);
    match cli.command {
        Command::Run {
            files,
            overrides,
            jobs,
            only,
            force,
            keep_going,
            no_progress,
            executor,
            profile,
            detach,
            sweep,
        } => {
            let settings = execution_profile::load(profile.as_deref())?;
            let kind = execution_profile::executor(executor, &settings)?;
            if detach && kind != execution_profile::ExecutorKind::Slurm {
                return Err(CliError::Input(
                    "--detach needs the Slurm executor (--executor slurm)".into(),
                ));
            }
            let mut opts = RunOptions {
                only,
                force,
                keep_going,
                progress: !no_progress,
                ..RunOptions::default()
            };
            if let Some(j) = jobs {
                opts.jobs = j.max(1);
            }
            if !sweep.is_empty() || files.len() > 1 {
                let variants = sweep::experiments(&files, &overrides.set, &sweep, pipeline)?;
                let (store, on) = match kind {
                    execution_profile::ExecutorKind::Local => {
                        (store, sweep_cmd::SweepExecutor::Local)
                    }
                    execution_profile::ExecutorKind::Slurm => (
                        Store::new(slurm_cmd::absolute(&cli.results)?),
                        sweep_cmd::SweepExecutor::Slurm {
                            settings: &settings.slurm,
                            detach,
                        },
                    ),
                };
                return sweep_cmd::run_sweep(&variants, &store, &opts, on, pipeline, out);
            }
            let file = files[0].clone();
            let exp = Experiment::load(&file, &overrides.set, pipeline)?;
            if kind == execution_profile::ExecutorKind::Slurm {
                let store = Store::new(slurm_cmd::absolute(&cli.results)?);
                let command = slurm_cmd::stage_command(store.root(), &file, &overrides.set)?;
                let submit = engine::slurm::SubmitOptions { run: opts, detach };
                return slurm_cmd::run_on_slurm(
                    &exp,
                    &store,
                    &settings.slurm,
                    &command,
                    &submit,
                    &slurm_cmd::RunOrigin {
                        file: &file,
                        sets: &overrides.set,
                        pipeline,
                    },
                    out,
                );
            }
            let report = exp.run(&store, &opts)?;
            for (id, outcome) in &report.outcomes {
                if let engine::Outcome::Failed(msg) | engine::Outcome::Skipped(msg) = outcome {
                    let what = if matches!(outcome, engine::Outcome::Failed(_)) {
                        "failed "
                    } else {
                        "skipped"
                    };
                    writeln!(out, "{what} {id}: {msg}")?;
                }
            }
            writeln!(out, "{}", report.summary_line())?;
            let view =
                view_freshness::ViewRecord::record_view(&exp, &file, &overrides.set, &store)?;
            writeln!(out, "view: {}", view.display())?;
            let index = results_index::write_index(store.root(), pipeline)?;
            writeln!(out, "index: {}", index.display())?;
            if report.failed() > 0 {
                return Err(CliError::StagesFailed {
                    failed: report.failed(),
                });
            }
        }
        Command::StageRun {
            file,
            overrides,
            stage,
            key,
            force,
            no_progress,
            no_index,
        } => {
            let a = stage_run_cmd::StageRunArgs {
                file: &file,
                sets: &overrides.set,
                stage: &stage,
                key: key.as_deref(),
                force,
                progress: !no_progress,
                record_index: !no_index,
            };
            stage_run_cmd::stage_run(&a, pipeline, &store, out)?;
        }
        Command::Status { file, overrides } => {
            let exp = Experiment::load(&file, &overrides.set, pipeline)?;
            slurm_cmd::status(&exp, &store, out)?;
        }
        Command::Plan {
            file,
            overrides,
            force,
        } => {
            let exp = Experiment::load(&file, &overrides.set, pipeline)?;
            write!(out, "{}", exp.plan(&store, &force)?)?;
        }
        Command::Diff { a, b } => {
            let ea = Experiment::load(&a, &[], pipeline)?;
            let eb = Experiment::load(&b, &[], pipeline)?;
            write!(
                out,
                "{}",
                engine::diff::diff(&ea.resolved, &ea.graph, &eb.resolved, &eb.graph)
            )?;
        }
        Command::Why {
            file,
            stage,
            overrides,
        } => {
            let exp = Experiment::load(&file, &overrides.set, pipeline)?;
            write!(out, "{}", exp.why(&store, &stage)?)?;
        }
        Command::Show { files, sweep } if !sweep.is_empty() => {
            let [file] = files.as_slice() else {
                return Err(CliError::Input(
                    "show --sweep takes exactly one experiment file".into(),
                ));
            };
            sweep_cmd::show_sweep(file, &sweep, pipeline, &store, out)?;
        }
        Command::Show { files, .. } => {
            let exps = files
                .iter()
                .map(|f| Experiment::load(f, &[], pipeline))
                .collect::<Result<Vec<_>, _>>()?;
            let shown: Vec<engine::show::Shown<'_>> = exps
                .iter()
                .map(|e| engine::show::Shown {
                    experiment: e.name(),
                    graph: &e.graph,
                })
                .collect();
            write!(out, "{}", engine::show::show(&shown, &store))?;
        }
        Command::Robot(args::RobotCommand::Inspect { dir, q, json }) => {
            robot_cmd::inspect_robot(&episode_cmd::robot_dir(&dir), q.as_deref(), json, out)?;
        }
        Command::Episode(a) => episode_cmd::episode(&a, out)?,
        Command::Dataset(args::DatasetCommand::Inspect { path }) => {
            let report =
                crate::dataset::inspect(&path).map_err(|e| CliError::Input(e.to_string()))?;
            write!(out, "{report}")?;
        }
        Command::Dataset(args::DatasetCommand::PolicyError { path, policy, bins }) => {
            let ds =
                crate::dataset::Dataset::open(&path).map_err(|e| CliError::Input(e.to_string()))?;
            let dir = policy.join(crate::stages::train::POLICY_DIR);
            let dir = if dir.is_dir() { dir } else { policy };
            let ckpt = crate::policy::PolicyCheckpoint::load(&dir)
                .map_err(|e| CliError::Input(format!("--policy: {e}")))?;
            let report = crate::eval::open_loop::open_loop_error(&ds, &ckpt, bins)
                .map_err(|e| CliError::Input(e.to_string()))?;
            write!(out, "{report}")?;
        }
        Command::Gc {
            experiments,
            dry_run,
        } => {
            let r = engine::gc::gc(&store, &experiments, pipeline, dry_run)?;
            for (f, why) in &r.skipped {
                writeln!(out, "skipped {}: {why}", f.display())?;
            }
            let verb = if dry_run { "would remove" } else { "removed" };
            for (stage, key) in &r.removed {
                writeln!(out, "{verb} {stage}/{key}")?;
            }
            writeln!(
                out,
                "gc: {verb} {} entries, kept {}, {} busy, {} stale scratch folders cleaned",
                r.removed.len(),
                r.kept,
                r.busy,
                r.scratch
            )?;
        }
    }
    Ok(())
}
