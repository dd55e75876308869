//! Choosing the executor and reading the `[execution]` profile: bad settings are refused with
//! the file and key before anything reaches Slurm (these tests need no cluster).

use std::path::Path;
use std::process::Command;

const SMOKE: &str = "experiments/smoke.toml";

fn gaitlab(results: &Path, args: &[&str], env: &[(&str, &str)]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env_remove("GAITLAB_EXECUTOR")
        .env_remove("GAITLAB_PROFILE")
        .envs(env.iter().copied())
        .arg("--results")
        .arg(results)
        .args(args)
        .output()
        .expect("running gaitlab");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.success(), text)
}

#[test]
fn a_misspelt_stage_kind_is_refused_before_anything_is_submitted() {
    let dir = tempfile::tempdir().expect("temp folder");
    let profile = dir.path().join("cluster.toml");
    std::fs::write(
        &profile,
        "[execution]\nexecutor = \"slurm\"\n[execution.slurm.trian]\ncpus = 2\n",
    )
    .expect("writing the profile");
    let results = dir.path().join("results");
    let profile = profile.display().to_string();
    // Through the environment variable, with the executor taken from the profile.
    let (ok, text) = gaitlab(
        &results,
        &["run", SMOKE, "--no-progress"],
        &[("GAITLAB_PROFILE", &profile)],
    );
    assert!(!ok);
    assert!(
        text.contains("[execution.slurm.trian]") && text.contains("collect, train, eval, plot"),
        "{text}"
    );
    assert!(
        !results.join("cache/.slurm/runs").exists(),
        "nothing submitted"
    );
}

#[test]
fn an_unknown_profile_key_names_the_file_and_a_bad_executor_names_the_variable() {
    let dir = tempfile::tempdir().expect("temp folder");
    let profile = dir.path().join("cluster.toml");
    std::fs::write(&profile, "[execution]\nexecuter = \"slurm\"\n").expect("writing");
    let p = profile.display().to_string();
    let (ok, text) = gaitlab(dir.path(), &["run", SMOKE, "--profile", &p], &[]);
    assert!(!ok);
    assert!(text.contains(&p) && text.contains("executer"), "{text}");

    let (ok, text) = gaitlab(
        dir.path(),
        &["run", SMOKE, "--no-progress"],
        &[("GAITLAB_EXECUTOR", "pbs")],
    );
    assert!(!ok);
    assert!(
        text.contains("$GAITLAB_EXECUTOR") && text.contains("`pbs`"),
        "{text}"
    );

    let (ok, text) = gaitlab(dir.path(), &["run", SMOKE, "--detach"], &[]);
    assert!(!ok);
    assert!(text.contains("--detach needs the Slurm executor"), "{text}");
}

#[test]
fn the_flag_wins_over_the_environment_and_local_is_todays_executor() {
    let dir = tempfile::tempdir().expect("temp folder");
    let (ok, text) = gaitlab(
        dir.path(),
        &["run", SMOKE, "--no-progress", "--executor", "local"],
        &[("GAITLAB_EXECUTOR", "slurm")],
    );
    assert!(ok, "{text}");
    assert!(text.contains("0 cached, 11 ran, 0 failed"), "{text}");
    assert!(!text.contains("slurm:"), "{text}");
}
