//! The engine with test-only stages (collect -> train per goal x seed -> eval per policy x grid
//! -> plot): invalidation through `plan`, crash safety, concurrent runs, commands.
//!
//! Some tests re-invoke this test binary as a child process (`child_entry` with the experiment
//! in its environment), which then acts as a second `gaitlab run` so it can be killed or run
//! concurrently.

use std::collections::BTreeMap;
use std::fs::{self, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use gaitlab::config::Resolved;
use gaitlab::engine::lock::KeyLock;
use gaitlab::engine::plan::explain;
use gaitlab::engine::{
    Experiment, Outcome, Pipeline, RunOptions, Stage, StageContext, StageError, StageInstance,
    Status, Store, Summary,
};

const CHILD: &str = "GAITLAB_ENGINE_TEST_CHILD";

struct TestStage {
    name: &'static str,
    params: serde_json::Value,
    modules: &'static [&'static str],
    counter: PathBuf,
}

impl Stage for TestStage {
    fn name(&self) -> &str {
        self.name
    }
    fn version(&self) -> u32 {
        1
    }
    fn params(&self) -> serde_json::Value {
        self.params.clone()
    }
    fn modules(&self) -> Vec<String> {
        self.modules.iter().map(|m| m.to_string()).collect()
    }
    fn run(&self, ctx: &StageContext<'_>, out: &Path) -> Result<Summary, StageError> {
        let mut f = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.counter)?;
        // One write per line: with O_APPEND a single write is atomic, while `writeln!` issues
        // one per piece and lines of stages running side by side interleave.
        f.write_all(format!("{} {}\n", ctx.instance, ctx.key).as_bytes())?;
        drop(f);
        if self.params.pointer("/train/lr") == Some(&serde_json::json!(0.5)) {
            fs::write(out.join("data.txt"), "garbage")?;
            return Err(format!("{} was told to fail", ctx.instance).into());
        }
        if std::env::var("TEST_SLOW_STAGE").ok().as_deref() == Some(ctx.instance) {
            fs::write(out.join("data.txt"), "PARTIAL")?;
            if let Ok(marker) = std::env::var("TEST_MARKER") {
                fs::write(marker, "started")?;
            }
            std::thread::sleep(Duration::from_secs(30));
        }
        if let Ok(ms) = std::env::var("TEST_STAGE_MS") {
            std::thread::sleep(Duration::from_millis(ms.parse().unwrap_or(0)));
        }
        let mut text = format!("{}\n{}\n", ctx.instance, self.params);
        for u in &ctx.upstream {
            text.push_str(&fs::read_to_string(u.dir.join("data.txt"))?);
        }
        fs::write(out.join("data.txt"), &text)?;
        let mut summary = Summary::default().metric("bytes", text.len() as f64);
        if self.name == "plot" {
            fs::write(
                out.join("report.md"),
                format!("# report\n{} inputs\n", ctx.upstream.len()),
            )?;
            summary = summary.publish("report.md", "report.md");
        }
        Ok(summary)
    }
}

fn pipeline(counter: &Path) -> Pipeline {
    let c1 = counter.to_path_buf();
    let c2 = counter.to_path_buf();
    let c3 = counter.to_path_buf();
    let c4 = counter.to_path_buf();
    Pipeline::new()
        .stage("collect", move |r: &Resolved, _| {
            let params = r.subset(&["robot", "expert", "rollout"]);
            let s = TestStage {
                name: "collect",
                params,
                modules: &["sim", "expert", "robot", "gait", "goal", "dataset"],
                counter: c1.clone(),
            };
            Ok(vec![StageInstance::new("collect", s)])
        })
        .stage("train", move |r: &Resolved, _| {
            let mut v = Vec::new();
            for goal in r.config.goals.keys() {
                for &seed in &r.config.experiment.seeds {
                    let params = r.subset(&["network", "train", &format!("goals.{goal}")]);
                    let s = TestStage {
                        name: "train",
                        params,
                        modules: &["policy", "goal", "dataset"],
                        counter: c2.clone(),
                    };
                    v.push(
                        StageInstance::new(format!("train/{goal}/seed{seed}"), s)
                            .after("collect")
                            .seed(seed),
                    );
                }
            }
            Ok(v)
        })
        .stage("eval", move |r: &Resolved, made: &[StageInstance]| {
            let mut v = Vec::new();
            for t in made.iter().filter(|i| i.stage.name() == "train") {
                for grid in &r.config.eval {
                    let s = TestStage {
                        name: "eval",
                        params: r.subset(&[&format!("eval.{}", grid.name)]),
                        modules: &["eval", "sim"],
                        counter: c3.clone(),
                    };
                    v.push(
                        StageInstance::new(
                            format!("eval/{}/{}", t.id.trim_start_matches("train/"), grid.name),
                            s,
                        )
                        .after(t.id.clone()),
                    );
                }
            }
            Ok(v)
        })
        .stage("plot", move |r: &Resolved, made: &[StageInstance]| {
            let s = TestStage {
                name: "plot",
                params: r.subset(&["plot"]),
                modules: &["plot"],
                counter: c4.clone(),
            };
            let mut inst = StageInstance::new("plot", s);
            for e in made.iter().filter(|i| i.stage.name() == "eval") {
                inst = inst.after(e.id.clone());
            }
            Ok(vec![inst])
        })
}

const EXPERIMENT: &str = r#"[experiment]
name = "t"
seeds = [0]

[rollout]
n_rollouts = 4

[goals]
con = "con"
vel_gait = "vel_gait"

[network]
hidden = [32, 32]

[[eval]]
name = "g"
vx = { from = 0.0, to = 0.5, step = 0.25 }
"#;

struct Env {
    dir: tempfile::TempDir,
}

impl Env {
    fn new() -> Self {
        let env = Self {
            dir: tempfile::tempdir().unwrap(),
        };
        env.write("exp.toml", EXPERIMENT);
        env
    }
    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }
    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path(name);
        fs::create_dir_all(p.parent().unwrap()).unwrap();
        fs::write(&p, text).unwrap();
        p
    }
    fn edit(&self, name: &str, from: &str, to: &str) {
        let text = fs::read_to_string(self.path(name)).unwrap();
        assert!(text.contains(from), "`{from}` not in {name}");
        self.write(name, &text.replacen(from, to, 1));
    }
    fn store(&self) -> Store {
        Store::new(self.path("results"))
    }
    fn counter(&self) -> PathBuf {
        self.path("counter.txt")
    }
    fn load(&self, name: &str, sets: &[&str]) -> Experiment {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Experiment::load(&self.path(name), &sets, &pipeline(&self.counter())).unwrap()
    }
    fn run(&self, name: &str, sets: &[&str]) -> gaitlab::engine::RunReport {
        self.load(name, sets).run(&self.store(), &quiet()).unwrap()
    }
    fn plan_runs(&self, name: &str, sets: &[&str]) -> Vec<String> {
        let plan = self.load(name, sets).plan(&self.store(), &[]).unwrap();
        plan.runs().into_iter().map(String::from).collect()
    }
    fn count(&self) -> BTreeMap<String, usize> {
        let mut m = BTreeMap::new();
        for line in fs::read_to_string(self.counter())
            .unwrap_or_default()
            .lines()
        {
            *m.entry(line.to_string()).or_insert(0) += 1;
        }
        m
    }
    fn ran_ids(&self) -> Vec<String> {
        fs::read_to_string(self.counter())
            .unwrap_or_default()
            .lines()
            .map(|l| l.split(' ').next().unwrap().to_string())
            .collect()
    }
}

fn quiet() -> RunOptions {
    RunOptions {
        progress: false,
        jobs: 2,
        ..RunOptions::default()
    }
}

const ALL: [&str; 6] = [
    "collect",
    "train/con/seed0",
    "train/vel_gait/seed0",
    "eval/con/seed0/g",
    "eval/vel_gait/seed0/g",
    "plot",
];

#[test]
fn first_run_computes_everything_and_rerun_is_a_no_op() {
    let env = Env::new();
    assert_eq!(env.plan_runs("exp.toml", &[]), ALL);
    let r = env.run("exp.toml", &[]);
    assert_eq!(
        (r.ran(), r.cached(), r.failed()),
        (6, 0, 0),
        "{}",
        r.summary_line()
    );
    let r = env.run("exp.toml", &[]);
    assert_eq!((r.ran(), r.cached()), (0, 6), "{}", r.summary_line());
    assert_eq!(
        env.count().len(),
        6,
        "each key computed once: {:?}",
        env.count()
    );
    assert!(env.plan_runs("exp.toml", &[]).is_empty());
    let report = fs::read_to_string(env.path("results/t/report.md")).unwrap();
    assert!(report.contains("2 inputs"), "{report}");
}

#[test]
fn eval_key_change_reruns_only_eval_and_later() {
    let env = Env::new();
    env.run("exp.toml", &[]);
    env.edit("exp.toml", "step = 0.25", "step = 0.125");
    let exp = env.load("exp.toml", &[]);
    let plan = exp.plan(&env.store(), &[]).unwrap();
    assert_eq!(
        plan.runs(),
        ["eval/con/seed0/g", "eval/vel_gait/seed0/g", "plot"],
        "{plan}"
    );
    let e = plan.entry("eval/con/seed0/g").unwrap();
    assert!(
        e.reasons
            .iter()
            .any(|r| r.starts_with("eval.g.vx.step changed (") && r.contains("exp.toml:17)")),
        "{plan}"
    );
    assert_eq!(
        plan.entry("plot").unwrap().reasons,
        [
            "upstream eval/con/seed0/g changed",
            "upstream eval/vel_gait/seed0/g changed"
        ],
        "{plan}"
    );
    assert_eq!(plan.entry("collect").unwrap().status, Status::Cached);
    let before = env.ran_ids().len();
    let r = exp.run(&env.store(), &quiet()).unwrap();
    assert_eq!(r.ran(), 3, "{}", r.summary_line());
    let mut ran = env.ran_ids()[before..].to_vec();
    ran.sort();
    assert_eq!(ran, ["eval/con/seed0/g", "eval/vel_gait/seed0/g", "plot"]);
}

#[test]
fn network_key_change_reruns_train_and_later() {
    let env = Env::new();
    env.run("exp.toml", &[]);
    env.edit("exp.toml", "hidden = [32, 32]", "hidden = [64, 64]");
    let plan = env.load("exp.toml", &[]).plan(&env.store(), &[]).unwrap();
    assert_eq!(plan.runs(), &ALL[1..], "{plan}");
    let t = plan.entry("train/con/seed0").unwrap();
    assert_eq!(t.reasons.len(), 1, "{plan}");
    println!("{plan}");
    assert!(
        t.reasons[0].starts_with("network.hidden changed (")
            && t.reasons[0].contains("exp.toml:13)"),
        "{plan}"
    );
    // The same change through --set is attributed to the argument.
    env.edit("exp.toml", "hidden = [64, 64]", "hidden = [32, 32]");
    let plan = env
        .load("exp.toml", &["network.hidden=[16]"])
        .plan(&env.store(), &[])
        .unwrap();
    assert_eq!(plan.runs(), &ALL[1..], "{plan}");
    assert!(
        plan.entry("train/con/seed0").unwrap().reasons[0].contains("(--set network.hidden=[16])"),
        "{plan}"
    );
}

#[test]
fn rollout_key_change_reruns_everything() {
    let env = Env::new();
    env.run("exp.toml", &[]);
    env.edit("exp.toml", "n_rollouts = 4", "n_rollouts = 5");
    let plan = env.load("exp.toml", &[]).plan(&env.store(), &[]).unwrap();
    assert_eq!(plan.runs(), ALL, "{plan}");
    assert!(
        plan.entry("collect").unwrap().reasons[0].contains("rollout.n_rollouts changed"),
        "{plan}"
    );
    assert_eq!(
        plan.entry("train/con/seed0").unwrap().reasons,
        ["upstream collect changed"]
    );
    // Reverting is a full cache hit: keys are content addressed.
    env.edit("exp.toml", "n_rollouts = 5", "n_rollouts = 4");
    assert!(env.plan_runs("exp.toml", &[]).is_empty());
}

#[test]
fn plan_names_code_changes_of_modules() {
    let env = Env::new();
    let exp = env.load("exp.toml", &[]);
    let node = exp.graph.get("collect").unwrap();
    let mut prev = node.preimage.clone();
    prev.code.insert("sim/world.rs".into(), "0".repeat(32));
    prev.version = 0;
    let reasons = explain(&prev, &node.preimage, &exp.resolved.provenance, &[]);
    assert_eq!(
        reasons,
        [
            "stage version changed (0 -> 1)",
            "code of src/sim/world.rs changed"
        ]
    );
    // A module entry keys on every file of the module and what it reaches; plot never reaches
    // the simulator, so its key ignores it.
    let sim_files = |id: &str| {
        exp.graph
            .get(id)
            .unwrap()
            .preimage
            .code
            .keys()
            .filter(|f| f.starts_with("sim/"))
            .count()
    };
    assert_eq!(sim_files("plot"), 0);
    assert!(sim_files("eval/con/seed0/g") > 3);
}

#[test]
fn failure_commits_nothing_and_keep_going_runs_independent_stages() {
    let env = Env::new();
    // TestStage fails every train whose params have train.lr = 0.5.
    let exp = env.load("exp.toml", &["train.lr=0.5"]);
    let r = exp
        .run(
            &env.store(),
            &RunOptions {
                keep_going: true,
                jobs: 1,
                ..quiet()
            },
        )
        .unwrap();
    assert!(
        matches!(r.outcome("train/con/seed0"), Some(Outcome::Failed(m)) if m.contains("told to fail")),
        "{:?}",
        r.outcomes
    );
    assert!(
        matches!(r.outcome("train/vel_gait/seed0"), Some(Outcome::Failed(_))),
        "kept going: {:?}",
        r.outcomes
    );
    assert!(
        matches!(r.outcome("eval/con/seed0/g"), Some(Outcome::Skipped(m)) if m.contains("train/con/seed0"))
    );
    assert!(matches!(r.outcome("collect"), Some(Outcome::Ran { .. })));
    let failed_key = &exp.graph.get("train/con/seed0").unwrap().key;
    assert!(!env.store().is_committed("train", failed_key));
    assert!(
        !env.store().entry_dir("train", failed_key).exists(),
        "no partial entry left"
    );
    // Without --keep-going the run stops after the first failure.
    let r = env
        .load("exp.toml", &["train.lr=0.5", "rollout.n_rollouts=9"])
        .run(&env.store(), &RunOptions { jobs: 1, ..quiet() })
        .unwrap();
    assert_eq!(
        (r.ran(), r.failed(), r.skipped()),
        (1, 1, 4),
        "{:?}",
        r.outcomes
    );
}

#[test]
fn only_and_force_select_stages() {
    let env = Env::new();
    let exp = env.load("exp.toml", &[]);
    let r = exp
        .run(
            &env.store(),
            &RunOptions {
                only: vec!["train/con".into()],
                ..quiet()
            },
        )
        .unwrap();
    assert_eq!(r.ran(), 2, "collect + train/con/seed0: {:?}", r.outcomes);
    assert!(matches!(r.outcome("plot"), Some(Outcome::Skipped(_))));
    let r = exp
        .run(
            &env.store(),
            &RunOptions {
                force: vec!["collect".into()],
                ..quiet()
            },
        )
        .unwrap();
    assert_eq!(
        r.ran(),
        5,
        "forced collect + the 4 not yet computed: {:?}",
        r.outcomes
    );
    assert_eq!(env.ran_ids().iter().filter(|i| *i == "collect").count(), 2);
    assert!(exp
        .run(
            &env.store(),
            &RunOptions {
                only: vec!["nope".into()],
                ..quiet()
            }
        )
        .is_err());
}

#[test]
fn stale_scratch_is_removed_at_start() {
    let env = Env::new();
    let exp = env.load("exp.toml", &[]);
    let key = exp.graph.get("collect").unwrap().key.clone();
    let stale = env.path(&format!("results/cache/collect/.scratch-{key}-99999-1"));
    fs::create_dir_all(stale.join("out")).unwrap();
    fs::write(stale.join("out/data.txt"), "PARTIAL").unwrap();
    // A folder without a manifest is never a hit.
    let broken = env.store().entry_dir("collect", &key);
    fs::create_dir_all(broken.join("out")).unwrap();
    assert!(!env.store().is_committed("collect", &key));
    let r = exp.run(&env.store(), &quiet()).unwrap();
    assert_eq!(r.ran(), 6);
    assert!(!stale.exists());
    let data = fs::read_to_string(env.store().out_dir("collect", &key).join("data.txt")).unwrap();
    assert!(data.starts_with("collect\n"), "{data}");
}

/// The child half of the process tests, and a test on its own: runs an experiment to the end
/// and writes the committed output digests. As a child (`GAITLAB_ENGINE_TEST_CHILD` set) it
/// runs the parent's experiment in the parent's results folder; alone it runs the standard
/// experiment in a fresh folder and checks that every stage committed once.
#[test]
fn child_entry() {
    let own = Env::new();
    let (file, results, counter, digests_out) = match std::env::var(CHILD) {
        Ok(file) => (
            PathBuf::from(file),
            PathBuf::from(std::env::var("TEST_RESULTS").unwrap()),
            PathBuf::from(std::env::var("TEST_COUNTER").unwrap()),
            std::env::var("TEST_DIGESTS").ok().map(PathBuf::from),
        ),
        Err(_) => (
            own.path("exp.toml"),
            own.path("results"),
            own.counter(),
            Some(own.path("digests.json")),
        ),
    };
    let exp = Experiment::load(&file, &[], &pipeline(&counter)).unwrap();
    let store = Store::new(&results);
    let r = exp.run(&store, &quiet()).unwrap();
    assert_eq!(r.failed(), 0, "{:?}", r.outcomes);
    let mut digests = BTreeMap::new();
    for n in exp.graph.nodes() {
        let m = store.manifest(n.stage(), &n.key).expect("committed");
        digests.insert(n.id().to_string(), m.outputs);
    }
    if let Some(out) = digests_out {
        fs::write(out, serde_json::to_string_pretty(&digests).unwrap()).unwrap();
    }
    if std::env::var(CHILD).is_err() {
        let runs = fs::read_to_string(&counter).unwrap();
        assert_eq!(
            runs.lines().count(),
            exp.graph.nodes().len(),
            "each stage ran exactly once"
        );
        assert!(
            digests.values().all(|d| !d.is_empty()),
            "every stage committed outputs"
        );
    }
}

/// A child process that is killed when dropped (so a failing test never leaves one behind).
struct Child(std::process::Child);

impl Child {
    fn wait_ok(&mut self, limit: Duration) -> bool {
        let t0 = Instant::now();
        loop {
            if let Some(status) = self.0.try_wait().unwrap() {
                return status.success();
            }
            assert!(
                t0.elapsed() < limit,
                "child process did not finish in {limit:?}"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

impl Drop for Child {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn child(env: &Env, extra: &[(&str, String)]) -> Command {
    let mut c = Command::new(std::env::current_exe().unwrap());
    c.args(["--exact", "child_entry", "--nocapture", "--test-threads=1"])
        .env(CHILD, env.path("exp.toml"))
        .env("TEST_RESULTS", env.path("results"))
        .env("TEST_COUNTER", env.counter())
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    for (k, v) in extra {
        c.env(k, v);
    }
    c
}

#[test]
fn sigkill_mid_stage_then_rerun_completes_without_reusing_partial_output() {
    let env = Env::new();
    let marker = env.path("started");
    let mut c = Child(
        child(
            &env,
            &[
                ("TEST_SLOW_STAGE", "train/con/seed0".into()),
                ("TEST_MARKER", marker.display().to_string()),
            ],
        )
        .spawn()
        .unwrap(),
    );
    let t0 = Instant::now();
    while !marker.exists() {
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "child never reached the slow stage"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    c.0.kill().unwrap(); // SIGKILL
    c.0.wait().unwrap();

    let exp = env.load("exp.toml", &[]);
    let key = exp.graph.get("train/con/seed0").unwrap().key.clone();
    let scratch: Vec<_> = fs::read_dir(env.path("results/cache/train"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        scratch
            .iter()
            .any(|n| n.starts_with(&format!(".scratch-{key}-"))),
        "killed mid-stage leaves only scratch: {scratch:?}"
    );
    assert!(!env.store().is_committed("train", &key));
    assert!(env
        .store()
        .is_committed("collect", &exp.graph.get("collect").unwrap().key));

    let r = exp.run(&env.store(), &quiet()).unwrap();
    assert_eq!(r.failed(), 0);
    assert_eq!(r.outcome("collect"), Some(&Outcome::Cached));
    assert!(matches!(
        r.outcome("train/con/seed0"),
        Some(Outcome::Ran { .. })
    ));
    let data = fs::read_to_string(env.store().out_dir("train", &key).join("data.txt")).unwrap();
    assert!(
        !data.contains("PARTIAL") && data.starts_with("train/con/seed0\n"),
        "{data}"
    );
    assert_eq!(
        env.ran_ids()
            .iter()
            .filter(|i| *i == "train/con/seed0")
            .count(),
        2,
        "killed once, recomputed once"
    );
    let left: Vec<_> = fs::read_dir(env.path("results/cache/train"))
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(".scratch"))
        .collect();
    assert!(left.is_empty(), "stale scratch cleaned");
}

#[test]
fn two_concurrent_runs_both_succeed_with_identical_outputs_and_each_key_once() {
    let env = Env::new();
    let spawn = |name: &str| {
        child(
            &env,
            &[
                ("TEST_STAGE_MS", "150".into()),
                ("TEST_DIGESTS", env.path(name).display().to_string()),
            ],
        )
        .spawn()
        .unwrap()
    };
    let mut a = Child(spawn("a.json"));
    let mut b = Child(spawn("b.json"));
    assert!(a.wait_ok(Duration::from_secs(60)));
    assert!(b.wait_ok(Duration::from_secs(60)));
    let da = fs::read_to_string(env.path("a.json")).unwrap();
    let db = fs::read_to_string(env.path("b.json")).unwrap();
    assert_eq!(da, db);
    let counts = env.count();
    assert_eq!(counts.len(), 6, "{counts:?}");
    assert!(
        counts.values().all(|&n| n == 1),
        "each key computed once: {counts:?}"
    );
}

fn cli(env: &Env, args: &[&str], counter: &Path) -> Result<String, String> {
    let mut full = vec![
        "gaitlab".to_string(),
        "--results".into(),
        env.path("results").display().to_string(),
    ];
    full.extend(args.iter().map(|a| a.to_string()));
    let mut out = Vec::new();
    match gaitlab::cli::execute(full, &pipeline(counter), &mut out) {
        Ok(()) => Ok(String::from_utf8(out).unwrap()),
        Err(e) => Err(e.to_string()),
    }
}

#[test]
fn cli_commands_diff_why_show_gc() {
    let env = Env::new();
    let counter = env.counter();
    let exp = env.path("exp.toml").display().to_string();
    let out = cli(&env, &["run", &exp, "--no-progress", "-j", "2"], &counter).unwrap();
    assert!(out.contains("stages: 0 cached, 6 ran, 0 failed"), "{out}");
    let plan = cli(&env, &["plan", &exp], &counter).unwrap();
    assert!(plan.contains("6 cached, 0 to run"), "{plan}");

    env.write("wide.toml", "extends = [\"exp.toml\"]\n\n[experiment]\nname = \"wide\"\n\n[network]\nhidden = [128, 128]\n");
    let wide = env.path("wide.toml").display().to_string();
    let diff = cli(&env, &["diff", &exp, &wide], &counter).unwrap();
    assert!(diff.contains("network.hidden"), "{diff}");
    assert!(
        diff.contains("exp.toml:13") && diff.contains("wide.toml:7"),
        "{diff}"
    );
    assert!(
        diff.contains("train/con/seed0") && !diff.contains("  collect "),
        "{diff}"
    );
    assert!(diff.contains("(5; 1 identical)"), "{diff}");
    assert!(diff.contains("experiment.name"), "{diff}");

    cli(&env, &["run", &wide, "--no-progress"], &counter).unwrap();
    env.edit("wide.toml", "[128, 128]", "[256, 128]");
    let why = cli(&env, &["why", &wide, "train/con"], &counter).unwrap();
    assert!(
        why.contains("params.network.hidden.0: 128 -> 256")
            || why.contains("params.network.hidden: [128,128] -> [256,128]"),
        "{why}"
    );
    assert!(why.contains("wide.toml:7"), "{why}");

    env.edit("wide.toml", "[256, 128]", "[128, 128]");
    let show = cli(&env, &["show", &exp, &wide], &counter).unwrap();
    assert!(
        show.contains("train (4 runs)")
            && show.contains("network.hidden")
            && show.contains("bytes"),
        "{show}"
    );
    assert!(
        !show.contains("network.activation"),
        "only varying params: {show}"
    );

    println!("{diff}\n{why}\n{show}");

    // gc: only exp.toml lives in experiments/, so wide's 5 train/eval/plot entries go.
    fs::create_dir_all(env.path("experiments")).unwrap();
    fs::copy(env.path("exp.toml"), env.path("experiments/exp.toml")).unwrap();
    let gdir = env.path("experiments").display().to_string();
    let dry = cli(&env, &["gc", "--experiments", &gdir, "--dry-run"], &counter).unwrap();
    assert!(dry.contains("gc: would remove 5 entries, kept 6"), "{dry}");
    let real = cli(&env, &["gc", "--experiments", &gdir], &counter).unwrap();
    assert!(real.contains("gc: removed 5 entries, kept 6"), "{real}");
    assert!(cli(&env, &["plan", &exp], &counter)
        .unwrap()
        .contains("6 cached"));

    // Errors come back as messages, not panics.
    env.write(
        "bad.toml",
        "[experiment]\nname = \"b\"\n[network]\nhiden = [1]\n",
    );
    let err = cli(
        &env,
        &["plan", &env.path("bad.toml").display().to_string()],
        &counter,
    )
    .unwrap_err();
    assert!(
        err.contains("bad.toml:4:") && err.contains("did you mean `hidden`?"),
        "{err}"
    );
    let err = cli(
        &env,
        &["plan", &exp, "--set", "network.hidden=[1,"],
        &counter,
    )
    .unwrap_err();
    assert!(err.contains("bad --set"), "{err}");
    assert!(cli(&env, &["frobnicate"], &counter).is_err());
}

#[test]
fn a_locked_key_waits_while_other_keys_proceed() {
    let env = Env::new();
    let exp = env.load("exp.toml", &[]);
    let store = env.store();
    let held = exp.graph.get("train/con/seed0").unwrap().key.clone();
    let other = exp.graph.get("eval/vel_gait/seed0/g").unwrap().key.clone();
    let (lock, waited) = KeyLock::acquire(&store.lock_path("train", &held)).unwrap();
    assert!(!waited);
    std::thread::scope(|s| {
        let run = s.spawn(|| exp.run(&store, &quiet()).unwrap());
        let t0 = Instant::now();
        while !store.is_committed("eval", &other) {
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "an unrelated key was blocked"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
        assert!(
            !store.is_committed("train", &held),
            "the locked key must wait"
        );
        drop(lock);
        let r = run.join().unwrap();
        assert_eq!((r.ran(), r.failed()), (6, 0), "{:?}", r.outcomes);
    });
}

struct Bare(&'static [&'static str]);

impl Stage for Bare {
    fn name(&self) -> &str {
        "bare"
    }
    fn version(&self) -> u32 {
        1
    }
    fn params(&self) -> serde_json::Value {
        serde_json::json!({})
    }
    fn modules(&self) -> Vec<String> {
        self.0.iter().map(|m| m.to_string()).collect()
    }
    fn run(&self, _: &StageContext<'_>, _: &Path) -> Result<Summary, StageError> {
        Ok(Summary::default())
    }
}

#[test]
fn invalid_graphs_and_empty_pipelines_are_errors() {
    use gaitlab::engine::Graph;
    let err = |v: Vec<StageInstance>| {
        Graph::new(v)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    };
    let e = err(vec![
        StageInstance::new("a", Bare(&[])),
        StageInstance::new("a", Bare(&[])),
    ]);
    assert!(e.contains("two stages have the id `a`"), "{e}");
    let e = err(vec![StageInstance::new("a", Bare(&[])).after("zz")]);
    assert!(e.contains("`a` depends on `zz`"), "{e}");
    let e = err(vec![
        StageInstance::new("a", Bare(&[])).after("b"),
        StageInstance::new("b", Bare(&[])).after("a"),
    ]);
    assert!(e.contains("dependency cycle among a, b"), "{e}");
    let e = err(vec![StageInstance::new("a", Bare(&["no_such_module"]))]);
    assert!(e.contains("depends on `src/no_such_module`"), "{e}");
    let g = Graph::new(vec![
        StageInstance::new("b", Bare(&["config"])).after("a"),
        StageInstance::new("a", Bare(&["engine"])),
    ])
    .unwrap();
    let ids: Vec<&str> = g.nodes().iter().map(|n| n.id()).collect();
    assert_eq!(ids, ["a", "b"], "topological order");
    assert!(g.select("c").is_err());
    // In a run of several experiments, unshared ids carry their experiment's name; the id
    // without it selects them too, and a prefix still selects a group.
    let g = Graph::new(vec![
        StageInstance::new("bare/shared", Bare(&[])),
        StageInstance::new("exp_a/bare/grid/x", Bare(&[])),
        StageInstance::new("exp_b/bare/grid/y", Bare(&[])),
    ])
    .unwrap();
    let picked = |s: &str| -> Vec<&str> {
        g.select(s)
            .unwrap()
            .into_iter()
            .map(|i| g.nodes()[i].id())
            .collect()
    };
    assert_eq!(picked("bare/grid/x"), ["exp_a/bare/grid/x"]);
    assert_eq!(picked("exp_b/bare/grid/y"), ["exp_b/bare/grid/y"]);
    assert_eq!(picked("bare/grid").len(), 2);
    assert_eq!(picked("bare/shared"), ["bare/shared"]);
    assert!(g.select("grid/x").is_err());
    let env = Env::new();
    let resolved = gaitlab::config::load(&env.path("exp.toml"), &[]).unwrap();
    let e = Pipeline::new().build(&resolved).err().unwrap().to_string();
    assert!(e.contains("no stages registered"), "{e}");
}
