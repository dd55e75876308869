//! Sharded evaluation: a grid split over 4 shard instances merges into outputs byte-identical
//! to the unsharded eval's, every shard runs as its own cached stage, and consumers see only
//! the merge.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

mod common;
use common::entries;

/// The smoke experiment with a five-episode grid split into `shards`.
fn experiment(dir: &Path, shards: u32) -> PathBuf {
    let smoke = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/smoke.toml");
    let text = format!(
        "extends = [{smoke:?}]\n\n[[eval]]\nname = \"tiny\"\ngaits = [\"trot\"]\n\
         vx = [0.0, 0.1, 0.2, 0.3, 0.4]\nvy = [0.0]\nduration_s = 0.5\nshards = {shards}\n",
        smoke = smoke.display().to_string()
    );
    let path = dir.join(format!("sharded{shards}.toml"));
    std::fs::write(&path, text).expect("writes the experiment");
    path
}

/// Controller name -> (episodes.parquet, episodes.csv, eval.json) bytes of every committed eval.
fn eval_outputs(results: &Path) -> BTreeMap<String, [Vec<u8>; 3]> {
    entries(results, "eval")
        .into_iter()
        .map(|e| {
            let out = e.join("out");
            let read = |f: &str| std::fs::read(out.join(f)).expect("eval output file");
            let info: serde_json::Value =
                serde_json::from_slice(&read("eval.json")).expect("eval.json parses");
            let name = info["policy"].as_str().expect("policy name").to_string();
            (
                name,
                [
                    read("episodes.parquet"),
                    read("episodes.csv"),
                    read("eval.json"),
                ],
            )
        })
        .collect()
}

#[test]
fn four_shards_merge_into_the_unsharded_tables_byte_for_byte() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (one, four) = (dir.path().join("one"), dir.path().join("four"));
    let log = common::run_experiment(&one, &experiment(dir.path(), 1).display().to_string(), &[]);
    assert!(log.contains("0 failed"), "{log}");
    let log = common::run_experiment(&four, &experiment(dir.path(), 4).display().to_string(), &[]);
    assert!(log.contains("0 failed"), "{log}");

    let (a, b) = (eval_outputs(&one), eval_outputs(&four));
    let names: Vec<&String> = a.keys().collect();
    assert_eq!(
        names,
        ["con", "con_gait", "expert", "vel_gait", "vel_gait_con"],
        "the expert and the four goals of the base file"
    );
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "the merges stand where the evals stood"
    );
    for (name, files) in &a {
        for (i, file) in ["episodes.parquet", "episodes.csv", "eval.json"]
            .iter()
            .enumerate()
        {
            assert!(
                files[i] == b[name][i],
                "{name}: merged {file} differs from the unsharded one"
            );
        }
        let csv = String::from_utf8_lossy(&files[1]);
        assert_eq!(csv.lines().count(), 1 + 5, "five episodes: {csv}");
    }

    // Four shards per controller, each its own cache entry; none without sharding.
    assert_eq!(entries(&four, "eval_shard").len(), 5 * 4);
    assert!(entries(&one, "eval_shard").is_empty());
    // The trainings are shared: sharding changes nothing upstream of eval.
    assert_eq!(entries(&one, "train"), {
        let t: Vec<PathBuf> = entries(&four, "train");
        t.iter()
            .map(|p| one.join("cache/train").join(p.file_name().expect("key")))
            .collect::<Vec<_>>()
    });

    // A rerun is all cache hits, shards included.
    let again =
        common::run_experiment(&four, &experiment(dir.path(), 4).display().to_string(), &[]);
    assert!(again.contains("0 ran"), "{again}");
}

#[test]
fn more_shards_than_episodes_is_refused_at_its_line() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = experiment(dir.path(), 6);
    let mut out = Vec::new();
    let err = gaitlab::cli::execute(
        ["gaitlab", "plan", path.to_str().expect("utf-8 path")],
        &gaitlab::cli::pipeline::pipeline(),
        &mut out,
    )
    .expect_err("six shards of five episodes");
    let text = err.to_string();
    assert!(text.contains("shards"), "{text}");
    assert!(text.contains("from 1 to the grid's 5 episodes"), "{text}");
    assert!(
        text.contains(":9"),
        "points at the line of `shards`: {text}"
    );
}
