//! The Slurm executor: every stage instance that is not cached becomes one `sbatch` job that
//! runs `gaitlab stage-run` on that instance, with `--dependency=afterok:` on its upstream jobs,
//! the whole DAG submitted at once. The content-addressed cache on the shared results folder
//! stays the source of truth: a job commits through the same scratch → manifest → rename
//! protocol under the key's lock, and a job whose key is already committed exits as a hit.
//!
//! Progress comes from polling `squeue` (and `scontrol show job` for exit codes and logs), never
//! `sacct`, which needs accounting storage many clusters lack.

pub mod client;
pub mod error;
pub mod executor;
pub mod interrupt;
pub mod job_info;
pub mod job_spec;
pub mod resources;
pub mod run_record;
pub mod status;

pub use client::{JobId, SlurmClient};
pub use error::SlurmError;
pub use executor::{run, same_command, JobCommandFor, SlurmReport, SubmitOptions};
pub use job_spec::StageCommand;
pub use resources::{Resources, SlurmSettings, StageResources};
