//! A run of the smoke experiment killed with SIGKILL at several points and then resumed writes
//! exactly the outputs of a run that was never interrupted: a stage killed mid-way leaves no
//! entry that a later run could take for a hit (scratch → manifest → rename).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

mod common;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn gaitlab(results: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_gaitlab"));
    c.current_dir(root())
        .args(["--results"])
        .arg(results)
        .args([
            "run",
            "experiments/smoke.toml",
            "--no-progress",
            "--jobs",
            "2",
        ]);
    c
}

/// Runs to the end; panics with its stderr if it fails.
fn run_to_end(results: &Path, what: &str) {
    let out = gaitlab(results).output().expect("gaitlab runs");
    assert!(
        out.status.success(),
        "{what} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Folders under `cache/<stage>/`: committed entries (not scratch, trash or the index).
fn entries(results: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(results.join("cache"))
        .into_iter()
        .flatten()
        .flatten()
        .filter(|stage| stage.file_name() != "index")
        .flat_map(|stage| {
            std::fs::read_dir(stage.path())
                .into_iter()
                .flatten()
                .flatten()
        })
        .map(|e| e.path())
        .collect()
}

fn committed(results: &Path) -> usize {
    entries(results)
        .iter()
        .filter(|p| !p.file_name().unwrap().to_string_lossy().starts_with('.'))
        .filter(|p| p.join("manifest.json").is_file())
        .count()
}

/// Whether process `pid` has a stage's scratch folder open (`.scratch-<key>-<pid>-<nanos>`).
fn scratch_open(results: &Path, pid: u32) -> bool {
    entries(results).iter().any(|p| {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        name.starts_with(".scratch-") && name.contains(&format!("-{pid}-"))
    })
}

/// Every file under `cache/**/out/`, relative to the cache, with its bytes.
fn outputs(results: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = common::files(&results.join("cache"));
    files.retain(|p, _| p.components().any(|c| c.as_os_str() == "out"));
    files
}

/// Watches `child` and SIGKILLs it while a stage is being computed (a scratch folder is open)
/// once at least `after` entries are committed. Returns whether it killed mid-stage, or `None`
/// when the run ended first.
fn kill_mid_stage(child: &mut Child, results: &Path, after: usize) -> Option<bool> {
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        if child.try_wait().expect("child state").is_some() {
            return None;
        }
        if committed(results) >= after && scratch_open(results, child.id()) {
            child.kill().expect("SIGKILL");
            child.wait().expect("reaped");
            return Some(true);
        }
        assert!(
            Instant::now() < deadline,
            "the run neither progressed nor ended"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn a_run_killed_at_several_points_then_resumed_writes_what_an_uninterrupted_run_writes() {
    let clean = tempfile::tempdir().unwrap();
    run_to_end(clean.path(), "the uninterrupted run");
    let total = committed(clean.path());

    let killed = tempfile::tempdir().unwrap();
    let mut progress = Vec::new();
    // Kill inside the first stage, then inside a stage after each further commit.
    for round in 0..6 {
        let before = committed(killed.path());
        let mut child = gaitlab(killed.path())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("gaitlab starts");
        let after = if round == 0 { 0 } else { before + 1 };
        if kill_mid_stage(&mut child, killed.path(), after).is_none() {
            break;
        }
        progress.push(committed(killed.path()));
    }
    eprintln!("committed entries after each kill: {progress:?} of {total}");
    assert!(
        progress.len() >= 3,
        "only {} kills landed: {progress:?} of {total}",
        progress.len()
    );
    assert!(
        progress.iter().any(|&n| n > 0 && n < total),
        "no kill landed mid-DAG: {progress:?} of {total}"
    );
    run_to_end(killed.path(), "the resumed run");

    let (a, b) = (outputs(clean.path()), outputs(killed.path()));
    assert!(a.len() > 20, "{:?}", a.keys());
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "the two runs cached different outputs"
    );
    for (f, bytes) in &a {
        assert!(bytes == &b[f], "{} differs after the kills", f.display());
    }
}

#[test]
fn a_run_of_several_files_killed_mid_dag_has_recorded_each_files_finished_stages() {
    // `plan FILE` and `why` explain a key change against the experiment's index record; a run
    // of several files must leave one per finished instance under every file's experiment as
    // it goes, not only at its end.
    let results = tempfile::tempdir().unwrap();
    let wide = results.path().join("smoke_wide.toml");
    std::fs::write(
        &wide,
        format!(
            "extends = [{:?}]\n[experiment]\nname = \"smoke_wide\"\n[network]\nhidden = [24, 24]\n",
            root().join("experiments/smoke.toml").display().to_string()
        ),
    )
    .unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .current_dir(root())
        .args(["--results"])
        .arg(results.path())
        .args(["run", "experiments/smoke.toml"])
        .arg(&wide)
        .args(["--no-progress", "--jobs", "2"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("gaitlab starts");
    assert!(
        kill_mid_stage(&mut child, results.path(), 3).is_some(),
        "the run ended before it could be killed"
    );
    let index = results.path().join("cache/index");
    for experiment in ["smoke", "smoke_wide"] {
        let records: Vec<PathBuf> = std::fs::read_dir(index.join(experiment))
            .unwrap_or_else(|e| panic!("no index records for `{experiment}`: {e}"))
            .map(|e| e.unwrap().path())
            .collect();
        assert!(!records.is_empty(), "no index records for `{experiment}`");
        for r in &records {
            let record: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(r).unwrap()).unwrap();
            let (instance, key) = (
                record["instance"].as_str().unwrap(),
                record["key"].as_str().unwrap(),
            );
            let stage = instance.split('/').next().unwrap();
            assert!(
                results
                    .path()
                    .join("cache")
                    .join(stage)
                    .join(key)
                    .join("manifest.json")
                    .is_file(),
                "`{experiment}` records {instance} at {key}, which is not committed"
            );
        }
    }
    // The shared collect ran once and is recorded under both experiments by its own id.
    for experiment in ["smoke", "smoke_wide"] {
        assert!(
            index.join(experiment).join("collect.json").is_file(),
            "`{experiment}` has no record of the shared collect"
        );
    }
}
