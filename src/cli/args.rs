//! Command-line arguments (clap derive), shared by `gaitlab` and `cargo xtask`.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// gaitlab: multi-gait locomotion policies by behaviour cloning, declared as TOML experiments.
#[derive(Debug, Parser)]
#[command(name = "gaitlab", version, about, long_about = None)]
pub struct Cli {
    /// Results folder (cache and human-facing views).
    #[arg(long, global = true, default_value = "results")]
    pub results: PathBuf,
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The `--set` overrides every experiment-reading command accepts.
#[derive(Debug, Clone, Args)]
pub struct Overrides {
    /// Override a configuration value: `--set network.hidden=[512,512]` (TOML value syntax,
    /// bare words are strings). Repeatable; later wins.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run an experiment: every stage not already cached.
    Run {
        /// Experiment file; several run as one DAG (instances with equal keys run once), each
        /// with its own view.
        #[arg(required = true, num_args = 1..)]
        files: Vec<PathBuf>,
        #[command(flatten)]
        overrides: Overrides,
        /// Stages run at once (default: number of CPUs).
        #[arg(long, short = 'j')]
        jobs: Option<usize>,
        /// Run only this stage (instance id, stage name or id prefix; in a run of several files, an
        /// id with or without its experiment name) and what it needs. Repeatable.
        #[arg(long, value_name = "STAGE")]
        only: Vec<String>,
        /// Recompute this stage even if cached. Repeatable.
        #[arg(long, value_name = "STAGE")]
        force: Vec<String>,
        /// After a failure, keep running stages that do not depend on it.
        #[arg(long)]
        keep_going: bool,
        /// Do not draw progress bars.
        #[arg(long)]
        no_progress: bool,
        /// Where stages run: `local` (this process) or `slurm` (one `sbatch` job per stage).
        /// Default: $GAITLAB_EXECUTOR, else the profile's `[execution] executor`, else local.
        #[arg(long, value_enum)]
        executor: Option<super::execution_profile::ExecutorKind>,
        /// Execution settings file with an `[execution]` section (Slurm resources per stage
        /// kind; docs/cluster.md). Default: $GAITLAB_PROFILE.
        #[arg(long, value_name = "FILE")]
        profile: Option<PathBuf>,
        /// With the Slurm executor: return once the jobs are submitted (`status` follows them).
        #[arg(long)]
        detach: bool,
        /// Run every combination of these values as one DAG (`--sweep train.lr=1e-4,4e-4`;
        /// instances with equal keys run once); views in `results/<name>~<variant>/`. Repeatable.
        #[arg(long, value_name = "KEY=V1,V2")]
        sweep: Vec<String>,
    },
    /// Run exactly one stage instance if its key is not committed (what a Slurm job runs).
    StageRun {
        /// Experiment file.
        file: PathBuf,
        #[command(flatten)]
        overrides: Overrides,
        /// The instance id, e.g. `train/con/seed0`.
        #[arg(long, value_name = "ID")]
        stage: String,
        /// Fail unless the instance's key is this one (the key the submitter computed).
        #[arg(long)]
        key: Option<String>,
        /// Recompute even if committed.
        #[arg(long)]
        force: bool,
        /// Do not draw progress bars.
        #[arg(long)]
        no_progress: bool,
        /// Do not write the experiment's index record (the submitter of a job writes it).
        #[arg(long)]
        no_index: bool,
    },
    /// Where each stage of an experiment stands: done (committed), or its last Slurm job's state.
    Status {
        /// Experiment file.
        file: PathBuf,
        #[command(flatten)]
        overrides: Overrides,
    },
    /// Show every stage as `cached` or `runs`, with the reason.
    Plan {
        /// Experiment file.
        file: PathBuf,
        #[command(flatten)]
        overrides: Overrides,
        /// Count this stage as forced. Repeatable.
        #[arg(long, value_name = "STAGE")]
        force: Vec<String>,
    },
    /// Compare two experiments: configuration values with their file:line, and stage keys.
    Diff {
        /// First experiment file.
        a: PathBuf,
        /// Second experiment file.
        b: PathBuf,
    },
    /// Explain why a stage's key differs from what this experiment cached last.
    Why {
        /// Experiment file.
        file: PathBuf,
        /// Stage (instance id, stage name or id prefix).
        stage: String,
        #[command(flatten)]
        overrides: Overrides,
    },
    /// Table of finished runs' metrics, with only the parameters that vary.
    Show {
        /// Experiment files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Table the variants of a sweep of the (one) experiment file instead. Repeatable.
        #[arg(long, value_name = "KEY=V1,V2")]
        sweep: Vec<String>,
    },
    /// Remove cache entries no experiment file still reaches.
    Gc {
        /// Folder of experiment files.
        #[arg(long, default_value = "experiments")]
        experiments: PathBuf,
        /// List what would be removed without removing it.
        #[arg(long)]
        dry_run: bool,
    },
    /// Robot descriptions.
    #[command(subcommand)]
    Robot(RobotCommand),
    /// Run one closed-loop episode and report survival, velocity and contact statistics.
    Episode(super::episode_args::EpisodeArgs),
    /// Datasets written by the collect stage.
    #[command(subcommand)]
    Dataset(DatasetCommand),
    // Inspection commands (`robot inspect`, `episode`, `dataset inspect`) go here: add a variant
    // with its arguments and a module `src/cli/<command>.rs` with a `run(args, out)` function,
    // dispatched in `src/cli/mod.rs::execute`.
}

/// `gaitlab robot ...`.
#[derive(Debug, Subcommand)]
pub enum RobotCommand {
    /// Masses, frames, foot positions and Jacobians at a configuration.
    Inspect {
        /// Robot folder or name under `robots/`.
        dir: String,
        /// Configuration: a full q or joint angles only, comma-separated (default: nominal).
        #[arg(long, allow_hyphen_values = true)]
        q: Option<String>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

/// `gaitlab dataset ...`.
#[derive(Debug, Subcommand)]
pub enum DatasetCommand {
    /// Rows, rollouts, per-gait counts and column statistics of a dataset.
    Inspect {
        /// Dataset folder (or its parquet file), e.g. results/cache/collect/<key>/out/dataset.
        path: PathBuf,
    },
    /// A trained policy's open-loop action error on the dataset's expert rows, per gait and
    /// phase bin, on its training and its held-out rollouts (torque-equivalent N·m).
    PolicyError {
        /// Dataset folder the policy was trained on.
        path: PathBuf,
        /// Policy checkpoint: a train stage output or `results/<experiment>/policies/<goal>_seed<s>`.
        #[arg(long)]
        policy: PathBuf,
        /// Phase bins per gait cycle.
        #[arg(long, default_value_t = 10)]
        bins: usize,
    },
}
