//! `--executor slurm` against a real single-node Slurm that `scripts/slurm-local.sh` starts for
//! each test (private munged, own ports, everything under one /tmp folder): the smoke experiment
//! gives the same bytes as a local run, a failing stage is reported with its log and its
//! dependants cancelled, a finished experiment submits nothing, a killed job leaves no hit,
//! Ctrl-C cancels what the run submitted, and a detached submission is followed and adopted.
//!
//! Without Slurm installed these tests print `SKIPPED` and pass, except under CI (`CI` set),
//! where a missing or broken Slurm fails them: `.ci/run` installs the packages first.

use std::collections::BTreeMap;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

#[allow(dead_code)] // these tests use only the folder walker
mod common;
use common::files;

const SMOKE: &str = "experiments/smoke.toml";
/// A collect stage of a few seconds, long enough to catch while it runs.
const SLOW_COLLECT: &str = "rollout.n_rollouts=16";
const SMOKE_STAGES: usize = 11;

/// One cluster at a time: the box has two cores and each test starts its own cluster.
static SERIAL: Mutex<()> = Mutex::new(());

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A running throwaway cluster; stopped (its own daemons only) on drop.
struct Cluster {
    dir: tempfile::TempDir,
    conf: PathBuf,
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free local port")
}

impl Cluster {
    /// Starts a cluster, or returns `None` (after saying so) when Slurm is not available here.
    /// Under CI an unavailable Slurm is a failure, never a skip.
    fn start(test: &str) -> Option<Self> {
        let dir = tempfile::Builder::new()
            .prefix("gaitlab-slurm-")
            .tempdir_in("/tmp")
            .expect("a folder under /tmp");
        let out = Command::new(root().join("scripts/slurm-local.sh"))
            .arg("start")
            .arg(dir.path())
            .env("GAITLAB_SLURM_CTLD_PORT", free_port().to_string())
            .env("GAITLAB_SLURM_D_PORT", free_port().to_string())
            .output()
            .expect("running scripts/slurm-local.sh");
        if !out.status.success() {
            let why = String::from_utf8_lossy(&out.stderr).into_owned();
            if std::env::var_os("CI").is_some() {
                panic!("{test}: Slurm is required under CI but did not start:\n{why}");
            }
            eprintln!("SKIPPED {test}: no usable Slurm on this machine:\n{why}");
            return None;
        }
        let conf = dir.path().join("slurm.conf");
        Some(Self { dir, conf })
    }

    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf).current_dir(root());
        c
    }

    /// `gaitlab --results RESULTS ARGS...` as a child process (so the job's callback binary is
    /// the real `gaitlab`), with the cluster's SLURM_CONF.
    fn gaitlab(&self, results: &Path, args: &[&str]) -> Command {
        let mut c = self.command(env!("CARGO_BIN_EXE_gaitlab"));
        c.arg("--results").arg(results).args(args);
        c
    }

    /// Every job the cluster knows: id -> (state, name).
    fn jobs(&self) -> BTreeMap<u64, (String, String)> {
        let out = self
            .command("squeue")
            .args(["-h", "-t", "all", "-o", "%i|%T|%j"])
            .output()
            .expect("squeue");
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| {
                let mut p = l.split('|');
                let id = p.next()?.trim().parse().ok()?;
                Some((id, (p.next()?.to_string(), p.next()?.to_string())))
            })
            .collect()
    }

    /// `scontrol show job -o ID`.
    fn show_job(&self, job: u64) -> String {
        let out = self
            .command("scontrol")
            .args(["show", "job", "-o", &job.to_string()])
            .output()
            .expect("scontrol");
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    /// The id of the job running stage `instance` of the smoke experiment.
    fn job_of(&self, instance: &str) -> Option<u64> {
        let name = format!("gaitlab:smoke/{instance}");
        self.jobs()
            .into_iter()
            .filter(|(_, (_, n))| *n == name)
            .map(|(id, _)| id)
            .max()
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(root().join("scripts/slurm-local.sh"))
            .arg("stop")
            .arg(self.dir.path())
            .output();
    }
}

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

fn run_ok(mut cmd: Command) -> String {
    let out = cmd.output().expect("running gaitlab");
    let t = text(&out);
    assert!(out.status.success(), "gaitlab failed:\n{t}");
    t
}

fn slurm_run(c: &Cluster, results: &Path, extra: &[&str]) -> Command {
    let mut args = vec!["run", SMOKE, "--executor", "slurm", "--no-progress"];
    args.extend(extra);
    c.gaitlab(results, &args)
}

/// Committed cache outputs: `<stage>/<key>/out/...` -> bytes (manifests, which hold timings,
/// hosts and command lines, left out).
fn committed_outputs(results: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    files(&results.join("cache"))
        .into_iter()
        .filter(|(p, _)| {
            let s = p.to_string_lossy();
            !s.starts_with('.') && !s.starts_with("index/") && s.contains("/out/")
        })
        .collect()
}

fn committed_keys(results: &Path, stage: &str) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(results.join("cache").join(stage)) else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter(|e| e.path().join("manifest.json").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect()
}

fn wait_until(what: &str, timeout: Duration, mut done: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !done() {
        assert!(t0.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn spawn(cmd: &mut Command) -> Child {
    cmd.stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting gaitlab")
}

/// Waits until the collect stage is mid-run: its scratch folder exists.
fn wait_for_collect_scratch(results: &Path) {
    let dir = results.join("cache/collect");
    wait_until("collect to start writing", Duration::from_secs(60), || {
        std::fs::read_dir(&dir).is_ok_and(|d| {
            d.flatten()
                .any(|e| e.file_name().to_string_lossy().starts_with(".scratch-"))
        })
    });
}

#[test]
fn smoke_through_slurm_writes_the_same_bytes_as_a_local_run() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some(c) = Cluster::start("smoke_through_slurm_writes_the_same_bytes_as_a_local_run") else {
        return;
    };
    let local = tempfile::tempdir().expect("temp folder");
    let slurm = tempfile::tempdir().expect("temp folder");
    let t0 = Instant::now();
    run_ok(c.gaitlab(local.path(), &["run", SMOKE, "--no-progress"]));
    let local_s = t0.elapsed().as_secs_f64();
    // The executor and the resources come from the example profile alone.
    let t0 = Instant::now();
    let log = run_ok(c.gaitlab(
        slurm.path(),
        &[
            "run",
            SMOKE,
            "--no-progress",
            "--profile",
            "docs/slurm-local.toml",
        ],
    ));
    let slurm_s = t0.elapsed().as_secs_f64();
    eprintln!("smoke wall time: local {local_s:.2} s, slurm {slurm_s:.2} s");
    assert!(
        log.contains(&format!("{SMOKE_STAGES} job(s) submitted, 0 cached")),
        "{log}"
    );
    assert!(
        log.contains(&format!("0 cached, {SMOKE_STAGES} ran, 0 failed")),
        "{log}"
    );
    let jobs = c.jobs();
    assert_eq!(jobs.len(), SMOKE_STAGES, "{jobs:?}");
    assert!(jobs.values().all(|(s, _)| s == "COMPLETED"), "{jobs:?}");
    let train = c.show_job(c.job_of("train/con/seed0").expect("train submitted"));
    assert!(
        train.contains("NumCPUs=2") && train.contains("TimeLimit=02:00:00"),
        "[execution.slurm.train] reached sbatch: {train}"
    );
    let plot = c.show_job(c.job_of("plot").expect("plot submitted"));
    assert!(
        plot.contains("NumCPUs=1") && plot.contains("TimeLimit=00:10:00"),
        "{plot}"
    );

    let records = std::fs::read_dir(slurm.path().join("cache/index/smoke"))
        .expect("the submitter wrote the index")
        .count();
    assert_eq!(records, SMOKE_STAGES);
    let (a, b) = (
        committed_outputs(local.path()),
        committed_outputs(slurm.path()),
    );
    assert!(a.len() > SMOKE_STAGES, "too few outputs: {:?}", a.keys());
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "the same entries and files"
    );
    for (path, bytes) in &a {
        assert!(b[path] == *bytes, "{} differs", path.display());
    }
    let (va, vb) = (
        files(&local.path().join("smoke")),
        files(&slurm.path().join("smoke")),
    );
    assert!(!va.is_empty());
    assert_eq!(va, vb, "the views are byte-identical");
}

#[test]
fn a_failing_stage_reports_its_log_and_its_dependants_are_cancelled() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some(c) =
        Cluster::start("a_failing_stage_reports_its_log_and_its_dependants_are_cancelled")
    else {
        return;
    };
    let results = tempfile::tempdir().expect("temp folder");
    run_ok(c.gaitlab(
        results.path(),
        &["run", SMOKE, "--only", "collect", "--no-progress"],
    ));
    // A corrupt committed dataset makes every train stage fail inside its own code.
    let keys = committed_keys(results.path(), "collect");
    assert_eq!(keys.len(), 1);
    let samples = results
        .path()
        .join("cache/collect")
        .join(&keys[0])
        .join("out/dataset/samples.parquet");
    std::fs::write(&samples, b"not parquet").expect("overwriting the dataset");

    let out = slurm_run(&c, results.path(), &["--keep-going"])
        .output()
        .expect("gaitlab");
    let log = text(&out);
    assert!(!out.status.success(), "{log}");
    let failed: Vec<&str> = log.lines().filter(|l| l.starts_with("failed ")).collect();
    assert!(!failed.is_empty(), "{log}");
    for line in &failed {
        assert!(line.contains("train/"), "only train stages fail: {line}");
        assert!(
            line.contains("FAILED (exit code 1)") && line.contains("; log "),
            "state, exit code and log in: {line}"
        );
        let path = line
            .split("; log ")
            .nth(1)
            .expect("a log path")
            .trim()
            .to_string();
        let job_log = std::fs::read_to_string(&path).expect("the job log exists");
        assert!(job_log.contains("samples.parquet"), "{job_log}");
    }
    assert!(
        log.contains("samples.parquet"),
        "the log's tail is quoted: {log}"
    );
    // Every stage downstream of a failed train stage was cancelled, none left pending.
    for stage in ["eval/tiny/con/seed0", "eval/tiny/vel_gait/seed0", "plot"] {
        assert!(
            log.lines().any(
                |l| l.starts_with(&format!("skipped {stage}: upstream `train/"))
                    && l.contains("cancelled")
            ),
            "{stage} cancelled:\n{log}"
        );
        let job = c.job_of(stage).expect("submitted");
        assert_eq!(c.jobs()[&job].0, "CANCELLED", "{stage}");
    }
    // --keep-going: the expert evaluation, which needs no policy, still ran.
    assert!(log.contains("ran    eval/tiny/expert"), "{log}");
    assert!(
        c.jobs()
            .values()
            .all(|(s, _)| s != "PENDING" && s != "RUNNING"),
        "{:?}",
        c.jobs()
    );
    // `status` tells the same story from the cache and the run record.
    let status = run_ok(c.gaitlab(results.path(), &["status", SMOKE]));
    let line = |id: &str| {
        status
            .lines()
            .find(|l| l.split_whitespace().next() == Some(id))
            .unwrap_or_else(|| panic!("no line for {id}:\n{status}"))
            .to_string()
    };
    assert!(line("collect").contains("done"), "{status}");
    assert!(line("eval/tiny/expert").contains("done"), "{status}");
    let train = line("train/con/seed0");
    assert!(
        train.contains("failed") && train.contains(".log"),
        "{train}"
    );
    assert!(line("plot").contains("cancelled"), "{status}");
}

#[test]
fn a_second_submission_of_a_finished_experiment_submits_nothing() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some(c) = Cluster::start("a_second_submission_of_a_finished_experiment_submits_nothing")
    else {
        return;
    };
    let results = tempfile::tempdir().expect("temp folder");
    run_ok(slurm_run(&c, results.path(), &[]));
    let before = c.jobs();
    for extra in [&[][..], &["--detach"][..]] {
        // The executor from the environment this time.
        let mut args = vec!["run", SMOKE, "--no-progress"];
        args.extend(extra);
        let mut cmd = c.gaitlab(results.path(), &args);
        cmd.env("GAITLAB_EXECUTOR", "slurm");
        let log = run_ok(cmd);
        assert!(
            log.contains(&format!("0 job(s) submitted, {SMOKE_STAGES} cached")),
            "{log}"
        );
    }
    assert_eq!(c.jobs(), before, "no new job reached Slurm");
    let status = run_ok(c.gaitlab(results.path(), &["status", SMOKE]));
    assert!(
        status.contains(&format!("smoke: {SMOKE_STAGES} done, 0 running")),
        "{status}"
    );
}

#[test]
fn a_job_killed_mid_stage_leaves_no_hit_and_a_rerun_completes() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some(c) = Cluster::start("a_job_killed_mid_stage_leaves_no_hit_and_a_rerun_completes")
    else {
        return;
    };
    let results = tempfile::tempdir().expect("temp folder");
    let child = spawn(&mut slurm_run(&c, results.path(), &["--set", SLOW_COLLECT]));
    wait_for_collect_scratch(results.path());
    let job = c.job_of("collect").expect("collect submitted");
    let status = c
        .command("scancel")
        .arg(job.to_string())
        .status()
        .expect("scancel");
    assert!(status.success());
    let out = child.wait_with_output().expect("gaitlab exits");
    let log = text(&out);
    assert!(!out.status.success(), "{log}");
    assert!(
        log.contains(&format!("failed  collect: Slurm job {job} CANCELLED")),
        "{log}"
    );
    assert!(
        log.contains("skipped plot: upstream `collect` failed"),
        "{log}"
    );
    assert!(
        committed_keys(results.path(), "collect").is_empty(),
        "a killed job commits nothing"
    );

    let log = run_ok(slurm_run(&c, results.path(), &["--set", SLOW_COLLECT]));
    // eval/tiny/expert needs no upstream, so the first run may have finished it.
    assert!(log.contains("ran    collect ("), "{log}");
    assert!(log.contains("ran    plot ("), "{log}");
    assert!(log.contains(" 0 failed, 0 skipped"), "{log}");
    assert_eq!(committed_keys(results.path(), "collect").len(), 1);
    let leftovers: Vec<String> = std::fs::read_dir(results.path().join("cache/collect"))
        .expect("collect folder")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".scratch-"))
        .collect();
    assert!(leftovers.is_empty(), "stale scratch removed: {leftovers:?}");
}

#[test]
fn ctrl_c_cancels_every_job_the_run_submitted() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some(c) = Cluster::start("ctrl_c_cancels_every_job_the_run_submitted") else {
        return;
    };
    let results = tempfile::tempdir().expect("temp folder");
    let child = spawn(&mut slurm_run(&c, results.path(), &["--set", SLOW_COLLECT]));
    wait_for_collect_scratch(results.path());
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill -INT");
    assert!(status.success());
    let out = child.wait_with_output().expect("gaitlab exits");
    let log = text(&out);
    assert!(!out.status.success(), "{log}");
    assert!(log.contains("interrupted"), "{log}");
    wait_until("the cancelled jobs to end", Duration::from_secs(30), || {
        c.jobs()
            .values()
            .all(|(s, _)| s != "PENDING" && s != "RUNNING" && s != "COMPLETING")
    });
    let jobs = c.jobs();
    assert_eq!(jobs.len(), SMOKE_STAGES, "{jobs:?}");
    let collect = c.job_of("collect").expect("collect submitted");
    assert_eq!(jobs[&collect].0, "CANCELLED");
    assert!(committed_keys(results.path(), "collect").is_empty());
}

#[test]
fn a_detached_run_is_followed_by_status_and_adopted_by_the_next_run() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some(c) =
        Cluster::start("a_detached_run_is_followed_by_status_and_adopted_by_the_next_run")
    else {
        return;
    };
    let results = tempfile::tempdir().expect("temp folder");
    let log = run_ok(slurm_run(
        &c,
        results.path(),
        &["--detach", "--set", SLOW_COLLECT],
    ));
    assert!(log.contains("queued  collect as Slurm job"), "{log}");
    let status = run_ok(c.gaitlab(results.path(), &["status", SMOKE, "--set", SLOW_COLLECT]));
    assert!(
        status.contains("pending") || status.contains("running"),
        "{status}"
    );
    let submitted = c.jobs().len();
    assert_eq!(submitted, SMOKE_STAGES);
    let log = run_ok(slurm_run(&c, results.path(), &["--set", SLOW_COLLECT]));
    assert!(log.contains("0 job(s) submitted"), "{log}");
    assert!(
        log.contains("already queued by an earlier submission"),
        "{log}"
    );
    assert_eq!(c.jobs().len(), submitted, "nothing submitted twice");
    let status = run_ok(c.gaitlab(results.path(), &["status", SMOKE, "--set", SLOW_COLLECT]));
    assert!(status.contains(&format!("{SMOKE_STAGES} done")), "{status}");
}

#[test]
fn a_sweep_on_slurm_submits_shared_stages_once_and_matches_a_local_sweep() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some(c) =
        Cluster::start("a_sweep_on_slurm_submits_shared_stages_once_and_matches_a_local_sweep")
    else {
        return;
    };
    let sweep = ["--sweep", "train.epochs=2,3"];
    let slurm = tempfile::tempdir().expect("temp folder");
    let log = run_ok(slurm_run(&c, slurm.path(), &sweep));
    // Two variants of 11 stages share collect and the expert evaluation.
    let distinct = 2 * SMOKE_STAGES - 2;
    assert!(
        log.contains(&format!("{distinct} job(s) submitted, 0 cached")),
        "{log}"
    );
    let jobs = c.jobs();
    assert_eq!(jobs.len(), distinct, "{jobs:?}");
    assert!(jobs.values().all(|(s, _)| s == "COMPLETED"), "{jobs:?}");
    let collects = jobs
        .values()
        .filter(|(_, n)| n == "gaitlab:smoke~sweep/collect")
        .count();
    assert_eq!(collects, 1, "one collect job: {jobs:?}");
    // Each variant's index is its own; the plain experiment's is untouched by the jobs.
    let index = slurm.path().join("cache/index");
    assert!(!index.join("smoke").exists());
    // The index folder spells `=` as `~` (engine::index).
    for v in ["smoke~train.epochs~2", "smoke~train.epochs~3"] {
        let records = std::fs::read_dir(index.join(v))
            .expect("a variant index")
            .count();
        assert_eq!(records, SMOKE_STAGES, "{v}");
    }

    let local = tempfile::tempdir().expect("temp folder");
    let mut args = vec!["run", SMOKE, "--no-progress"];
    args.extend(sweep);
    run_ok(c.gaitlab(local.path(), &args));
    assert_eq!(
        committed_outputs(local.path()),
        committed_outputs(slurm.path())
    );
    for v in ["smoke~train.epochs=2", "smoke~train.epochs=3"] {
        let view = files(&slurm.path().join(v));
        assert!(!view.is_empty(), "{v}");
        assert_eq!(files(&local.path().join(v)), view, "{v}");
    }
}
