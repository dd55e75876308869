//! `run --sweep`: the cartesian product of swept values as one DAG in which the stages the
//! variants share (collect, the expert evaluation) run once, each variant's view equal to a
//! plain run with the same `--set`.

use std::path::Path;
use std::process::Command;

#[allow(dead_code)] // these tests use only the folder walker
mod common;
use common::files;

const SMOKE: &str = "experiments/smoke.toml";
/// The 2 × 2 sweep of smoke that the tests run (and rerun).
const SWEEP_RUN: [&str; 7] = [
    "run",
    SMOKE,
    "--no-progress",
    "--sweep",
    "train.epochs=2,3",
    "--sweep",
    "network.hidden=[16,16],[32,32]",
];

fn gaitlab(results: &Path, args: &[&str]) -> (String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("--results")
        .arg(results)
        .args(args)
        .output()
        .expect("running gaitlab");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    );
    assert!(out.status.success(), "gaitlab {args:?}:\n{stdout}{stderr}");
    (stdout, stderr)
}

fn committed(results: &Path, stage: &str) -> usize {
    std::fs::read_dir(results.join("cache").join(stage))
        .map(|d| {
            d.flatten()
                .filter(|e| e.path().join("manifest.json").is_file())
                .count()
        })
        .unwrap_or(0)
}

#[test]
fn a_sweep_runs_its_shared_collect_once_and_each_view_matches_a_plain_run() {
    let sweep = tempfile::tempdir().expect("temp folder");
    let (out, err) = gaitlab(sweep.path(), &SWEEP_RUN);
    let ran_collect = err
        .lines()
        .filter(|l| l.starts_with("ran    collect "))
        .count();
    assert_eq!(ran_collect, 1, "collect runs once:\n{err}");
    assert_eq!(committed(sweep.path(), "collect"), 1);
    // 4 goals × 4 variants train; the expert evaluation needs no policy and is shared too.
    assert_eq!(committed(sweep.path(), "train"), 16);
    assert_eq!(committed(sweep.path(), "eval"), 1 + 16);
    assert!(
        out.contains("merged: 4 variants, 44 instances, 38 distinct"),
        "{out}"
    );
    for v in [
        "train.epochs=2_network.hidden=16-16",
        "train.epochs=3_network.hidden=32-32",
    ] {
        assert!(
            sweep.path().join(format!("smoke~{v}/report.md")).is_file(),
            "{v}"
        );
    }

    // A variant's view is what a plain run of the same overrides writes.
    let plain = tempfile::tempdir().expect("temp folder");
    gaitlab(
        plain.path(),
        &[
            "run",
            SMOKE,
            "--no-progress",
            "--set",
            "train.epochs=2",
            "--set",
            "network.hidden=[16,16]",
        ],
    );
    assert_eq!(
        files(&plain.path().join("smoke")),
        files(
            &sweep
                .path()
                .join("smoke~train.epochs=2_network.hidden=16-16")
        ),
    );

    let (again, _) = gaitlab(sweep.path(), &SWEEP_RUN);
    assert!(again.contains("38 cached, 0 ran"), "{again}");
    let (table, _) = gaitlab(
        sweep.path(),
        &[
            "show",
            SMOKE,
            "--sweep",
            "train.epochs=2,3",
            "--sweep",
            "network.hidden=[16,16],[32,32]",
        ],
    );
    assert!(
        table.contains("train.epochs") && table.contains("network.hidden"),
        "the varying parameters are the table's columns:\n{table}"
    );
    assert!(
        !table.contains("train.batch_size"),
        "fixed parameters are left out:\n{table}"
    );
}

#[test]
fn several_experiments_run_as_one_dag_sharing_their_common_stages() {
    let results = tempfile::tempdir().expect("temp folder");
    // An ablation of the smoke experiment: same data, another network.
    let wide = results.path().join("smoke_wide.toml");
    let smoke = Path::new(env!("CARGO_MANIFEST_DIR")).join(SMOKE);
    std::fs::write(
        &wide,
        format!(
            "extends = [{:?}]\n[experiment]\nname = \"smoke_wide\"\n[network]\nhidden = [24, 24]\n",
            smoke.display().to_string()
        ),
    )
    .expect("writing the ablation");
    let wide_arg = wide.display().to_string();
    let (out, err) = gaitlab(results.path(), &["run", SMOKE, &wide_arg, "--no-progress"]);
    let ran = |stage: &str| {
        err.lines()
            .filter(|l| l.starts_with(&format!("ran    {stage}")))
            .count()
    };
    assert_eq!(ran("collect "), 1, "the shared collect runs once:\n{err}");
    assert_eq!(ran("eval/tiny/expert "), 1, "{err}");
    assert_eq!(
        committed(results.path(), "train"),
        8,
        "4 goals x 2 networks"
    );
    assert_eq!(committed(results.path(), "plot"), 2);
    assert!(out.contains("merged: 2 variants"), "{out}");
    // Each experiment's view is where a run of it alone puts it, with the same files.
    let alone = tempfile::tempdir().expect("temp folder");
    gaitlab(alone.path(), &["run", SMOKE, "--no-progress"]);
    assert_eq!(
        files(&alone.path().join("smoke")),
        files(&results.path().join("smoke"))
    );
    assert!(results.path().join("smoke_wide/report.md").is_file());

    // Two files naming one experiment would write one view twice: refused, naming both.
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("--results")
        .arg(results.path())
        .args(["run", SMOKE, SMOKE, "--no-progress"])
        .output()
        .expect("running gaitlab");
    let msg = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && msg.contains("both name experiment `smoke`"),
        "{msg}"
    );
}
