//! A run of the smoke experiment killed with SIGKILL at several points and then resumed writes
//! exactly the outputs of a run that was never interrupted: a stage killed mid-way leaves no
//! entry that a later run could take for a hit (scratch → manifest → rename).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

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
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    c
}

/// How many stage entries are committed (a manifest is written last, before the rename).
fn committed(results: &Path) -> usize {
    let cache = results.join("cache");
    std::fs::read_dir(&cache)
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
        .filter(|entry| entry.path().join("manifest.json").is_file())
        .count()
}

/// Every file under `cache/**/out/`, relative to the cache, sorted.
fn outputs(results: &Path) -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else {
                out.push(p);
            }
        }
    }
    let cache = results.join("cache");
    let mut files = Vec::new();
    walk(&cache, &mut files);
    let mut files: Vec<PathBuf> = files
        .into_iter()
        .filter(|p| p.components().any(|c| c.as_os_str() == "out"))
        .map(|p| p.strip_prefix(&cache).unwrap().to_path_buf())
        .collect();
    files.sort();
    files
}

#[test]
fn a_run_killed_at_several_points_then_resumed_writes_what_an_uninterrupted_run_writes() {
    let clean = tempfile::tempdir().unwrap();
    let started = Instant::now();
    let status = gaitlab(clean.path()).status().expect("gaitlab runs");
    assert!(status.success(), "the uninterrupted run failed");
    let whole = started.elapsed();

    let total = committed(clean.path());
    let killed = tempfile::tempdir().unwrap();
    let mut kills = 0;
    let mut progress: Vec<usize> = Vec::new();
    for fraction in [0.2, 0.3, 0.4, 0.5, 0.6, 0.7] {
        let mut child = gaitlab(killed.path()).spawn().expect("gaitlab starts");
        std::thread::sleep(whole.mul_f64(fraction).max(Duration::from_millis(200)));
        if child.try_wait().expect("child state").is_none() {
            child.kill().expect("SIGKILL");
            kills += 1;
        }
        child.wait().expect("reaped");
        progress.push(committed(killed.path()));
    }
    eprintln!("committed stages after each kill: {progress:?} of {total}");
    assert!(
        kills >= 2,
        "only {kills} of the runs were still going when killed"
    );
    // Killed between stages, not only before the first or after the last.
    assert!(
        progress.iter().any(|&n| n > 0 && n < total),
        "no kill landed mid-DAG: {progress:?} of {total}"
    );
    let status = gaitlab(killed.path()).status().expect("gaitlab resumes");
    assert!(status.success(), "the resumed run failed");

    let files = outputs(clean.path());
    assert!(files.len() > 20, "{files:?}");
    assert_eq!(
        files,
        outputs(killed.path()),
        "the two runs cached different outputs"
    );
    for f in &files {
        let a = std::fs::read(clean.path().join("cache").join(f)).unwrap();
        let b = std::fs::read(killed.path().join("cache").join(f)).unwrap();
        assert!(a == b, "{} differs after the kills", f.display());
    }
}
