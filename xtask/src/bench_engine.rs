//! `cargo xtask bench-engine [REPS]`: time of a no-op rerun of a finished experiment (every stage
//! cached): config resolution + graph + key computation + cache checks + view refresh.
//!
//! The experiment is synthetic (the real stages live in `src/stages/`): collect -> 4 goals x
//! 3 seeds train -> 3 eval grids each -> plot, 50 stage instances, each writing small files.

use std::fs;
use std::path::Path;
use std::time::Instant;

use gaitlab::config::Resolved;
use gaitlab::engine::{
    Experiment, Pipeline, RunOptions, Stage, StageContext, StageError, StageInstance, Store,
    Summary,
};

struct Synthetic {
    name: &'static str,
    params: serde_json::Value,
    modules: &'static [&'static str],
}

impl Stage for Synthetic {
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
        let mut text = format!("{} {}\n", ctx.instance, self.params);
        for u in &ctx.upstream {
            text.push_str(&fs::read_to_string(u.dir.join("data.txt"))?);
        }
        fs::write(out.join("data.txt"), &text)?;
        let mut s = Summary::default().metric("bytes", text.len() as f64);
        if self.name == "plot" {
            fs::write(out.join("report.md"), "# report\n")?;
            s = s.publish("report.md", "report.md");
        }
        Ok(s)
    }
}

fn pipeline() -> Pipeline {
    Pipeline::new()
        .stage("collect", |r: &Resolved, _| {
            let params = r.subset(&["robot", "expert", "rollout"]);
            Ok(vec![StageInstance::new(
                "collect",
                Synthetic {
                    name: "collect",
                    params,
                    modules: &["sim", "expert", "gait", "robot", "goal", "dataset"],
                },
            )])
        })
        .stage("train", |r: &Resolved, _| {
            let mut v = Vec::new();
            for goal in r.config.goals.keys() {
                for &seed in &r.config.experiment.seeds {
                    let params = r.subset(&["network", "train", &format!("goals.{goal}")]);
                    v.push(
                        StageInstance::new(
                            format!("train/{goal}/seed{seed}"),
                            Synthetic {
                                name: "train",
                                params,
                                modules: &["policy", "goal", "dataset"],
                            },
                        )
                        .after("collect")
                        .seed(seed),
                    );
                }
            }
            Ok(v)
        })
        .stage("eval", |r: &Resolved, made: &[StageInstance]| {
            let mut v = Vec::new();
            for t in made.iter().filter(|i| i.stage.name() == "train") {
                for grid in &r.config.eval {
                    let params = r.subset(&[&format!("eval.{}", grid.name)]);
                    let id = format!("eval/{}/{}", t.id.trim_start_matches("train/"), grid.name);
                    v.push(
                        StageInstance::new(
                            id,
                            Synthetic {
                                name: "eval",
                                params,
                                modules: &["eval", "sim"],
                            },
                        )
                        .after(t.id.clone()),
                    );
                }
            }
            Ok(v)
        })
        .stage("plot", |r: &Resolved, made: &[StageInstance]| {
            let mut inst = StageInstance::new(
                "plot",
                Synthetic {
                    name: "plot",
                    params: r.subset(&["plot"]),
                    modules: &["plot"],
                },
            );
            for e in made.iter().filter(|i| i.stage.name() == "eval") {
                inst = inst.after(e.id.clone());
            }
            Ok(vec![inst])
        })
}

const EXPERIMENT: &str = r#"
[experiment]
name = "bench"
seeds = [0, 1, 2]

[goals]
con = "con"
vel_gait = "vel_gait"
vel_gait_con = "vel_gait_con"
con_gait = "con_gait"

[[eval]]
name = "in_dist"
vx = { from = -0.1, to = 0.5, step = 0.1 }
vy = { from = -0.3, to = 0.3, step = 0.1 }

[[eval]]
name = "ood"
vx = { from = -0.4, to = 1.2, step = 0.1 }
vy = { from = -0.6, to = 0.6, step = 0.1 }

[[eval]]
name = "switching"
switching = { times_per_episode = 3 }
"#;

/// Runs the benchmark and prints the numbers.
pub fn run(args: Vec<String>) -> Result<(), Box<dyn std::error::Error>> {
    let reps: usize = args.first().map(|s| s.parse()).transpose()?.unwrap_or(20);
    let dir = std::env::temp_dir().join(format!("gaitlab-bench-engine-{}", std::process::id()));
    fs::create_dir_all(&dir)?;
    let file = dir.join("bench.toml");
    fs::write(&file, EXPERIMENT)?;
    let store = Store::new(dir.join("results"));
    let pipeline = pipeline();
    let opts = RunOptions {
        progress: false,
        ..RunOptions::default()
    };

    let t = Instant::now();
    let exp = Experiment::load(&file, &[], &pipeline)?;
    let first = exp.run(&store, &opts)?;
    let cold = t.elapsed().as_secs_f64();
    println!("cold run: {} ({cold:.3} s)", first.summary_line());

    let mut times = Vec::with_capacity(reps);
    for _ in 0..reps {
        let t = Instant::now();
        let exp = Experiment::load(&file, &[], &pipeline)?;
        let r = exp.run(&store, &opts)?;
        times.push(t.elapsed().as_secs_f64());
        if r.ran() != 0 || r.cached() != exp.graph.nodes().len() {
            return Err(format!("rerun was not a no-op: {}", r.summary_line()).into());
        }
    }
    times.sort_by(|a, b| a.total_cmp(b));
    let n = exp.graph.nodes().len();
    println!(
        "no-op rerun of {n} cached stages ({reps} reps): median {:.1} ms, min {:.1} ms, max {:.1} ms",
        times[reps / 2] * 1e3,
        times[0] * 1e3,
        times[reps - 1] * 1e3
    );
    fs::remove_dir_all(&dir)?;
    Ok(())
}
