//! What Slurm says about a job: the state names of `squeue -o %T` and the `key=value` record of
//! `scontrol show job -o` (state, reason, exit code, log file).

use std::path::PathBuf;

/// A job's state as Slurm names it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum JobState {
    /// Waiting (for resources, a dependency, priority).
    Pending,
    /// Running (also configuring, completing, suspended: not finished).
    Running,
    /// Exited 0.
    Completed,
    /// Exited non-zero.
    Failed,
    /// Cancelled (scancel, or a dependency that can never be met).
    Cancelled,
    /// Ran past its time limit.
    Timeout,
    /// Killed for memory.
    OutOfMemory,
    /// Any other state (`NODE_FAIL`, `PREEMPTED`, `BOOT_FAIL`, `DEADLINE`, ...), all final.
    Other(String),
}

impl JobState {
    /// Parses a state name (`PENDING`, `CANCELLED by 0` as scontrol may print it, ...).
    pub fn parse(name: &str) -> Self {
        let name = name.split_whitespace().next().unwrap_or("");
        match name {
            "PENDING" | "REQUEUED" | "REQUEUE_HOLD" | "REQUEUE_FED" | "RESV_DEL_HOLD" => {
                Self::Pending
            }
            "RUNNING" | "CONFIGURING" | "COMPLETING" | "SUSPENDED" | "STOPPED" | "SIGNALING"
            | "STAGE_OUT" | "RESIZING" => Self::Running,
            "COMPLETED" => Self::Completed,
            "FAILED" => Self::Failed,
            "CANCELLED" => Self::Cancelled,
            "TIMEOUT" => Self::Timeout,
            "OUT_OF_MEMORY" => Self::OutOfMemory,
            other => Self::Other(other.to_string()),
        }
    }

    /// True once the job will not change any more.
    pub fn is_final(&self) -> bool {
        !matches!(self, Self::Pending | Self::Running)
    }

    /// Slurm's name of the state.
    pub fn name(&self) -> &str {
        match self {
            Self::Pending => "PENDING",
            Self::Running => "RUNNING",
            Self::Completed => "COMPLETED",
            Self::Failed => "FAILED",
            Self::Cancelled => "CANCELLED",
            Self::Timeout => "TIMEOUT",
            Self::OutOfMemory => "OUT_OF_MEMORY",
            Self::Other(s) => s,
        }
    }
}

/// One line of `squeue -h -t all -o '%i|%T|%r'`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct QueueEntry {
    /// Job id.
    pub job: String,
    /// State.
    pub state: JobState,
    /// Slurm's reason (`Dependency`, `Resources`, `None`, ...).
    pub reason: String,
}

/// Parses `squeue -h -t all -o '%i|%T|%r'` output; lines that do not have three fields are
/// skipped (squeue prints nothing else with `-h`).
pub fn parse_queue(text: &str) -> Vec<QueueEntry> {
    text.lines()
        .filter_map(|line| {
            let mut parts = line.trim().splitn(3, '|');
            let job = parts.next()?.trim();
            let state = parts.next()?.trim();
            let reason = parts.next()?.trim();
            (!job.is_empty()).then(|| QueueEntry {
                job: job.to_string(),
                state: JobState::parse(state),
                reason: reason.to_string(),
            })
        })
        .collect()
}

/// The parts of `scontrol show job -o ID` a failure report needs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JobInfo {
    /// State.
    pub state: JobState,
    /// Reason (`NonZeroExitCode`, `DependencyNeverSatisfied`, ...).
    pub reason: String,
    /// Exit code of the batch script, when it ran.
    pub exit_code: Option<i32>,
    /// Signal that ended it, when one did (non-zero).
    pub signal: Option<i32>,
    /// Its output file.
    pub stdout: Option<PathBuf>,
}

/// Parses one `scontrol show job -o` record (`JobId=12 ... JobState=FAILED Reason=NonZeroExitCode
/// ... ExitCode=1:0 ... StdOut=/path ...`); `None` without a `JobState`.
pub fn parse_scontrol(text: &str) -> Option<JobInfo> {
    let field = |name: &str| {
        let prefix = format!("{name}=");
        text.split_whitespace()
            .find_map(|tok| tok.strip_prefix(prefix.as_str()))
    };
    let state = JobState::parse(field("JobState")?);
    let (exit_code, signal) = match field("ExitCode").and_then(|e| e.split_once(':')) {
        Some((code, sig)) => (
            code.parse().ok(),
            sig.parse::<i32>().ok().filter(|s| *s != 0),
        ),
        None => (None, None),
    };
    Some(JobInfo {
        state,
        reason: field("Reason").unwrap_or("None").to_string(),
        exit_code,
        signal,
        stdout: field("StdOut").map(PathBuf::from),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn squeue_lines_parse_into_states_and_reasons() {
        let q = parse_queue("12|COMPLETED|None\n13|PENDING|DependencyNeverSatisfied\n\n");
        assert_eq!(q.len(), 2);
        assert_eq!(q[0].state, JobState::Completed);
        assert!(q[0].state.is_final());
        assert_eq!(q[1].state, JobState::Pending);
        assert_eq!(q[1].reason, "DependencyNeverSatisfied");
        assert!(!q[1].state.is_final());
    }

    #[test]
    fn an_scontrol_record_gives_state_exit_code_signal_and_log() {
        let line = "JobId=2 JobName=gaitlab:smoke/train UserId=root(0) JobState=FAILED \
                    Reason=NonZeroExitCode Dependency=(null) ExitCode=3:0 RunTime=00:00:00 \
                    StdErr=/r/x-2.log StdIn=/dev/null StdOut=/r/x-2.log Power=";
        let info = parse_scontrol(line).expect("a record");
        assert_eq!(info.state, JobState::Failed);
        assert_eq!(info.reason, "NonZeroExitCode");
        assert_eq!(info.exit_code, Some(3));
        assert_eq!(info.signal, None);
        assert_eq!(info.stdout, Some(PathBuf::from("/r/x-2.log")));
        let killed =
            parse_scontrol("JobState=CANCELLED Reason=None ExitCode=0:15").expect("a record");
        assert_eq!(killed.state, JobState::Cancelled);
        assert_eq!(killed.signal, Some(15));
        assert_eq!(
            parse_scontrol("slurm_load_jobs error: Invalid job id"),
            None
        );
    }
}
