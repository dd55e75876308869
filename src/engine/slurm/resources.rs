//! `[execution.slurm]`: the resources every job asks for, with per-stage-kind tables
//! (`[execution.slurm.train] cpus = 2, time = "2:00:00"`) overriding the defaults.

use std::collections::BTreeMap;
use std::time::Duration;

use serde::{Deserialize, Serialize};

use super::error::SlurmError;

/// CPUs a job asks for when neither `[execution.slurm]` nor its stage kind says.
pub const DEFAULT_CPUS: u32 = 1;
/// Seconds between two `squeue` polls when `poll_s` is not set.
pub const DEFAULT_POLL_S: f64 = 1.0;

/// `[execution.slurm]`: defaults for every job, then one table per stage kind.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SlurmSettings {
    /// Partition (`--partition`); default: the cluster's default partition.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub partition: Option<String>,
    /// CPUs per job (`--cpus-per-task`); default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpus: Option<u32>,
    /// Memory per job (`--mem`, e.g. `"4G"`); default: the partition's default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mem: Option<String>,
    /// Time limit per job (`--time`, e.g. `"2:00:00"`); default: the partition's default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<String>,
    /// Extra `sbatch` flags for every job (e.g. `["--account=lab"]`); default none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub extra: Vec<String>,
    /// Seconds between `squeue` polls while waiting; default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poll_s: Option<f64>,
    /// Per stage kind (`collect`, `train`, `eval`, `plot`): overrides of the values above.
    #[serde(flatten)]
    pub stages: BTreeMap<String, StageResources>,
}

/// `[execution.slurm.<kind>]`: what one stage kind's jobs ask for; unset values inherit.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageResources {
    /// Partition for this kind's jobs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub partition: Option<String>,
    /// CPUs per job.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpus: Option<u32>,
    /// Memory per job.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mem: Option<String>,
    /// Time limit per job.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<String>,
    /// Extra `sbatch` flags, appended after the defaults' `extra`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub extra: Vec<String>,
}

/// The resolved request of one job.
#[derive(Debug, Clone, PartialEq)]
pub struct Resources {
    /// `--partition`, when set.
    pub partition: Option<String>,
    /// `--cpus-per-task`.
    pub cpus: u32,
    /// `--mem`, when set.
    pub mem: Option<String>,
    /// `--time`, when set.
    pub time: Option<String>,
    /// Extra flags, in order.
    pub extra: Vec<String>,
}

impl SlurmSettings {
    /// What a job of stage kind `kind` asks for: the kind's table over the defaults.
    pub fn resources(&self, kind: &str) -> Resources {
        let own = self.stages.get(kind).cloned().unwrap_or_default();
        let mut extra = self.extra.clone();
        extra.extend(own.extra);
        Resources {
            partition: own.partition.or_else(|| self.partition.clone()),
            cpus: own.cpus.or(self.cpus).unwrap_or(DEFAULT_CPUS),
            mem: own.mem.or_else(|| self.mem.clone()),
            time: own.time.or_else(|| self.time.clone()),
            extra,
        }
    }

    /// Checks the settings against the experiment's stage kinds, so a misspelt table
    /// (`[execution.slurm.trian]`) or a zero value fails before anything is submitted.
    pub fn validate(&self, kinds: &[&str]) -> Result<(), SlurmError> {
        if let Some((kind, _)) = self
            .stages
            .iter()
            .find(|(k, _)| !kinds.contains(&k.as_str()))
        {
            return Err(SlurmError::UnknownStageKind {
                kind: kind.clone(),
                available: kinds.join(", "),
            });
        }
        let cpus = std::iter::once(("execution.slurm.cpus".to_string(), self.cpus)).chain(
            self.stages
                .iter()
                .map(|(k, r)| (format!("execution.slurm.{k}.cpus"), r.cpus)),
        );
        for (key, c) in cpus {
            if c == Some(0) {
                return Err(SlurmError::BadSetting {
                    key,
                    expected: "at least 1 CPU".into(),
                    got: "0".into(),
                });
            }
        }
        if let Some(p) = self.poll_s {
            if !(p.is_finite() && p > 0.0) {
                return Err(SlurmError::BadSetting {
                    key: "execution.slurm.poll_s".into(),
                    expected: "a positive number of seconds".into(),
                    got: p.to_string(),
                });
            }
        }
        Ok(())
    }

    /// The time between two polls of the queue.
    pub fn poll_interval(&self) -> Duration {
        Duration::from_secs_f64(self.poll_s.unwrap_or(DEFAULT_POLL_S))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> SlurmSettings {
        toml::from_str(text).expect("valid settings")
    }

    #[test]
    fn a_stage_kind_table_overrides_the_defaults_and_appends_extra_flags() {
        let s = parse(
            "partition = \"cpu\"\nextra = [\"--account=lab\"]\n\
             [train]\ncpus = 2\ntime = \"2:00:00\"\nextra = [\"--qos=long\"]\n",
        );
        let train = s.resources("train");
        assert_eq!(train.cpus, 2);
        assert_eq!(train.time.as_deref(), Some("2:00:00"));
        assert_eq!(train.partition.as_deref(), Some("cpu"));
        assert_eq!(train.extra, ["--account=lab", "--qos=long"]);
        let eval = s.resources("eval");
        assert_eq!(eval.cpus, DEFAULT_CPUS);
        assert_eq!(eval.time, None);
        assert_eq!(eval.extra, ["--account=lab"]);
    }

    #[test]
    fn a_misspelt_stage_kind_and_zero_cpus_are_rejected() {
        let s = parse("[trian]\ncpus = 2\n");
        let e = s.validate(&["collect", "train"]).unwrap_err().to_string();
        assert!(
            e.contains("execution.slurm.trian") && e.contains("collect, train"),
            "{e}"
        );
        let s = parse("[train]\ncpus = 0\n");
        let e = s.validate(&["train"]).unwrap_err().to_string();
        assert!(e.contains("execution.slurm.train.cpus"), "{e}");
    }

    #[test]
    fn an_unknown_key_inside_a_stage_kind_table_is_an_error() {
        let e = toml::from_str::<SlurmSettings>("[train]\ncpu = 2\n").unwrap_err();
        assert!(e.to_string().contains("cpu"), "{e}");
    }
}
