//! Where stages run: the executor (`local` or `slurm`) and the `[execution]` settings file.
//!
//! Execution settings live in their own file (`--profile FILE` or `$GAITLAB_PROFILE`), not in
//! the experiment: where a stage runs never changes what it computes, so it must not reach the
//! stage keys, and one cluster profile serves every experiment of a lab.
//!
//! ```toml
//! [execution]
//! executor = "slurm"
//! [execution.slurm]
//! partition = "cpu"
//! [execution.slurm.train]
//! cpus = 2
//! time = "2:00:00"
//! ```

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::engine::slurm::SlurmSettings;

use super::CliError;

/// Environment variable naming the default executor (`local` or `slurm`).
pub const EXECUTOR_ENV: &str = "GAITLAB_EXECUTOR";
/// Environment variable naming the default execution settings file.
pub const PROFILE_ENV: &str = "GAITLAB_PROFILE";

/// Where the stages of a run execute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum ExecutorKind {
    /// In this process, `--jobs` stages at once.
    #[default]
    Local,
    /// One `sbatch` job per stage instance, dependencies handled by Slurm.
    Slurm,
}

/// `[execution]`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExecutionSection {
    /// The default executor; `--executor` and `$GAITLAB_EXECUTOR` win over it.
    #[serde(default)]
    pub executor: Option<ExecutorKind>,
    /// `[execution.slurm]`: job resources (defaults, then per stage kind).
    #[serde(default)]
    pub slurm: SlurmSettings,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProfileFile {
    #[serde(default)]
    execution: ExecutionSection,
}

/// Reads an execution settings file.
pub fn read_profile(path: &Path) -> Result<ExecutionSection, CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| CliError::Profile {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    toml::from_str::<ProfileFile>(&text)
        .map(|p| p.execution)
        .map_err(|e| CliError::Profile {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
}

/// The execution settings of a run: `--profile`, else `$GAITLAB_PROFILE`, else none.
pub fn load(flag: Option<&Path>) -> Result<ExecutionSection, CliError> {
    let path: Option<PathBuf> = flag
        .map(Path::to_path_buf)
        .or_else(|| std::env::var_os(PROFILE_ENV).map(PathBuf::from));
    match path {
        Some(p) => read_profile(&p),
        None => Ok(ExecutionSection::default()),
    }
}

/// The executor of a run: `--executor`, else `$GAITLAB_EXECUTOR`, else the profile's, else local.
pub fn executor(
    flag: Option<ExecutorKind>,
    profile: &ExecutionSection,
) -> Result<ExecutorKind, CliError> {
    if let Some(k) = flag {
        return Ok(k);
    }
    if let Ok(v) = std::env::var(EXECUTOR_ENV) {
        return match v.trim() {
            "local" => Ok(ExecutorKind::Local),
            "slurm" => Ok(ExecutorKind::Slurm),
            other => Err(CliError::Input(format!(
                "${EXECUTOR_ENV}: expected `local` or `slurm`, got `{other}`"
            ))),
        };
    }
    Ok(profile.executor.unwrap_or_default())
}
