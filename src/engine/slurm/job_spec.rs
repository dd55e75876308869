//! One stage instance as an `sbatch` submission: the batch script (which runs `gaitlab
//! stage-run` on that instance and key) and the flags (name, log, resources, dependencies).

use std::path::{Path, PathBuf};

use super::resources::Resources;

/// How a job calls gaitlab back: the program and the arguments before `--stage`, e.g.
/// `/shared/bin/gaitlab --results /shared/results stage-run experiments/x.toml --set k=v`.
#[derive(Debug, Clone, PartialEq)]
pub struct StageCommand {
    /// The gaitlab binary (on a path every node sees).
    pub program: PathBuf,
    /// Arguments up to and including the experiment file and its `--set` overrides.
    pub args: Vec<String>,
    /// Working directory of the job (`--chdir`): relative paths in the experiment resolve here.
    pub workdir: PathBuf,
}

/// Quotes a word for a POSIX shell (single quotes; embedded ones closed and escaped).
fn shell_quote(word: &str) -> String {
    format!("'{}'", word.replace('\'', r"'\''"))
}

impl StageCommand {
    /// The batch script of one instance: exec gaitlab on exactly `instance` at `key`.
    pub fn script(&self, instance: &str, key: &str, force: bool) -> String {
        let mut words = vec![self.program.display().to_string()];
        words.extend(self.args.iter().cloned());
        words.extend([
            "--stage".to_string(),
            instance.to_string(),
            "--key".into(),
            key.to_string(),
            // The submitter records the index, under the experiment or sweep it runs.
            "--no-index".into(),
        ]);
        if force {
            words.push("--force".into());
        }
        let line: Vec<String> = words.iter().map(|w| shell_quote(w)).collect();
        format!(
            "#!/bin/sh\n# gaitlab stage {instance} (key {key})\nexec {}\n",
            line.join(" ")
        )
    }
}

/// The `sbatch` flags of one job; `log` is its output file (`%j` stands for the job id).
pub fn sbatch_args(
    name: &str,
    log: &Path,
    workdir: &Path,
    resources: &Resources,
    after: &[String],
) -> Vec<String> {
    let mut args = vec![
        format!("--job-name={name}"),
        format!("--output={}", log.display()),
        format!("--chdir={}", workdir.display()),
        "--nodes=1".to_string(),
        "--ntasks=1".to_string(),
        format!("--cpus-per-task={}", resources.cpus),
    ];
    if let Some(p) = &resources.partition {
        args.push(format!("--partition={p}"));
    }
    if let Some(m) = &resources.mem {
        args.push(format!("--mem={m}"));
    }
    if let Some(t) = &resources.time {
        args.push(format!("--time={t}"));
    }
    if !after.is_empty() {
        args.push(format!("--dependency=afterok:{}", after.join(":")));
        // Slurm would otherwise keep a dependant of a failed job pending forever.
        args.push("--kill-on-invalid-dep=yes".to_string());
    }
    args.extend(resources.extra.iter().cloned());
    args
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_script_runs_exactly_one_instance_at_its_key_with_quoted_words() {
        let cmd = StageCommand {
            program: "/opt/gaitlab".into(),
            args: vec![
                "--results".into(),
                "/r".into(),
                "stage-run".into(),
                "x.toml".into(),
                "--set".into(),
                "experiment.name='a b'".into(),
            ],
            workdir: "/w".into(),
        };
        let s = cmd.script("train/con/seed0", "abc", false);
        assert!(s.starts_with("#!/bin/sh\n"));
        assert!(
            s.contains(
                "exec '/opt/gaitlab' '--results' '/r' 'stage-run' 'x.toml' '--set' \
             'experiment.name='\\''a b'\\''' '--stage' 'train/con/seed0' '--key' 'abc' \
             '--no-index'\n"
            ),
            "{s}"
        );
        assert!(cmd.script("plot", "k", true).contains("'--force'"));
    }

    #[test]
    fn flags_carry_resources_dependencies_and_extra_flags_last() {
        let r = Resources {
            partition: Some("cpu".into()),
            cpus: 2,
            mem: Some("4G".into()),
            time: Some("2:00:00".into()),
            extra: vec!["--account=lab".into()],
        };
        let a = sbatch_args(
            "gaitlab:smoke/train",
            Path::new("/r/l-%j.log"),
            Path::new("/w"),
            &r,
            &["12".into(), "13".into()],
        );
        for flag in [
            "--cpus-per-task=2",
            "--partition=cpu",
            "--mem=4G",
            "--time=2:00:00",
            "--dependency=afterok:12:13",
            "--kill-on-invalid-dep=yes",
            "--output=/r/l-%j.log",
            "--chdir=/w",
        ] {
            assert!(a.contains(&flag.to_string()), "{flag} missing from {a:?}");
        }
        assert_eq!(a.last().map(String::as_str), Some("--account=lab"));
        let none = sbatch_args("n", Path::new("l"), Path::new("/w"), &r, &[]);
        assert!(!none.iter().any(|f| f.starts_with("--dependency")));
    }
}
