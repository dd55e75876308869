//! The Slurm client programs gaitlab calls (`sbatch`, `squeue`, `scontrol`, `scancel`), each
//! run as a child process; they find the cluster through `SLURM_CONF` or `/etc/slurm`.

use std::collections::HashMap;
use std::io::Write;
use std::process::{Command, Output, Stdio};

use super::error::SlurmError;
use super::job_info::{parse_queue, parse_scontrol, JobInfo, QueueEntry};

/// A Slurm job id as `sbatch --parsable` prints it (without the cluster suffix).
pub type JobId = String;

/// Runs the Slurm client programs found on `PATH`.
#[derive(Debug, Clone, Default)]
pub struct SlurmClient;

fn run(program: &str, args: &[String], stdin: Option<&str>) -> Result<Output, SlurmError> {
    let spawn_error = |source| SlurmError::Spawn {
        program: program.to_string(),
        source,
    };
    let mut child = Command::new(program)
        .args(args)
        .stdin(if stdin.is_some() {
            Stdio::piped()
        } else {
            Stdio::null()
        })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(spawn_error)?;
    if let (Some(text), Some(mut pipe)) = (stdin, child.stdin.take()) {
        pipe.write_all(text.as_bytes()).map_err(spawn_error)?;
    }
    child.wait_with_output().map_err(spawn_error)
}

fn failure(program: &str, args: &[String], out: &Output) -> SlurmError {
    SlurmError::Command {
        command: format!("{program} {}", args.join(" ")),
        status: out.status.to_string(),
        stderr: String::from_utf8_lossy(&out.stderr).trim().to_string(),
    }
}

impl SlurmClient {
    /// `sbatch --parsable ARGS` with `script` on stdin; returns the job id. `instance` names the
    /// stage in errors.
    pub fn submit(
        &self,
        instance: &str,
        args: &[String],
        script: &str,
    ) -> Result<JobId, SlurmError> {
        let mut all = vec!["--parsable".to_string()];
        all.extend(args.iter().cloned());
        let out = run("sbatch", &all, Some(script))?;
        if !out.status.success() {
            return Err(failure("sbatch", &all, &out));
        }
        let text = String::from_utf8_lossy(&out.stdout).trim().to_string();
        // `--parsable` prints `ID` or `ID;CLUSTER`.
        let id = text.split(';').next().unwrap_or("").trim();
        if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
            return Err(SlurmError::BadJobId {
                instance: instance.to_string(),
                output: text,
            });
        }
        Ok(id.to_string())
    }

    /// States of the given jobs from one `squeue` call. A job Slurm no longer knows (purged
    /// after `MinJobAge`) is absent from the map.
    pub fn queue(&self, jobs: &[JobId]) -> Result<HashMap<JobId, QueueEntry>, SlurmError> {
        if jobs.is_empty() {
            return Ok(HashMap::new());
        }
        let args = vec![
            "-h".to_string(),
            "-t".into(),
            "all".into(),
            "-j".into(),
            jobs.join(","),
            "-o".into(),
            "%i|%T|%r".into(),
        ];
        let out = run("squeue", &args, None)?;
        let text = String::from_utf8_lossy(&out.stdout);
        // squeue exits non-zero when none of the ids is known any more; that is an empty answer.
        let stderr = String::from_utf8_lossy(&out.stderr);
        if !out.status.success() && !stderr.contains("Invalid job id") {
            return Err(failure("squeue", &args, &out));
        }
        Ok(parse_queue(&text)
            .into_iter()
            .map(|e| (e.job.clone(), e))
            .collect())
    }

    /// `scontrol show job -o ID`, or `None` when Slurm no longer knows the job.
    pub fn show_job(&self, job: &str) -> Result<Option<JobInfo>, SlurmError> {
        let args = vec![
            "show".to_string(),
            "job".into(),
            "-o".into(),
            job.to_string(),
        ];
        let out = run("scontrol", &args, None)?;
        if !out.status.success() {
            let stderr = String::from_utf8_lossy(&out.stderr);
            if stderr.contains("Invalid job id") {
                return Ok(None);
            }
            return Err(failure("scontrol", &args, &out));
        }
        Ok(parse_scontrol(&String::from_utf8_lossy(&out.stdout)))
    }

    /// `scancel` the given jobs (finished ones are ignored by Slurm).
    pub fn cancel(&self, jobs: &[JobId]) -> Result<(), SlurmError> {
        if jobs.is_empty() {
            return Ok(());
        }
        let out = run("scancel", jobs, None)?;
        if !out.status.success() {
            let stderr = String::from_utf8_lossy(&out.stderr);
            // Cancelling a job that just finished is not an error worth stopping for.
            if !stderr.contains("already completing or completed")
                && !stderr.contains("Invalid job id")
            {
                return Err(failure("scancel", jobs, &out));
            }
        }
        Ok(())
    }
}
