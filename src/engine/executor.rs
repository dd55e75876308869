//! Runs a graph: topological order, up to `--jobs` stages at once, cache hits skipped, one lock
//! per key, progress bars and a closing summary.

use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{mpsc, OnceLock};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::error::EngineError;
use super::graph::{Graph, Node};
use super::index::{self, IndexRecord};
use super::lock::KeyLock;
use super::stage::{StageContext, UpstreamOutput};
use super::store::{digest_tree, Manifest, Store};
use super::view;

/// How to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Stages run at once (at least 1).
    pub jobs: usize,
    /// Run only these stages (selectors) and what they need.
    pub only: Vec<String>,
    /// Recompute these stages even when cached.
    pub force: Vec<String>,
    /// Keep running independent stages after a failure.
    pub keep_going: bool,
    /// Draw progress bars (they are hidden anyway when stderr is not a terminal).
    pub progress: bool,
    /// Recorded in manifests.
    pub command_line: Vec<String>,
    /// Rebuild `results/<experiment>/` after the run (a sweep refreshes one view per variant
    /// instead).
    pub refresh_view: bool,
    /// Write the experiment's index record of each finished instance (a Slurm job leaves that
    /// to its submitter, which knows under which experiment or sweep variant to record it).
    pub record_index: bool,
    /// Instance id -> (experiment, its id there) of every other experiment to record it
    /// under as it finishes: a run of several files or of a sweep records each instance under
    /// every variant that has it, so `plan FILE` and `why` compare against this run even when
    /// it was killed before its end.
    pub index_aliases: HashMap<String, Vec<(String, String)>>,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            jobs: std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1),
            only: Vec::new(),
            force: Vec::new(),
            keep_going: false,
            progress: true,
            command_line: std::env::args().collect(),
            refresh_view: true,
            record_index: true,
            index_aliases: HashMap::new(),
        }
    }
}

/// What happened to one stage instance.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Its key was already committed.
    Cached,
    /// Another run computed it while this one waited on the key's lock.
    Reused,
    /// It ran and was committed.
    Ran {
        /// Wall time of the stage.
        seconds: f64,
    },
    /// It failed (the message); nothing was committed.
    Failed(String),
    /// It was not run (why).
    Skipped(String),
}

/// The result of a run.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// Outcome per instance id, in topological order.
    pub outcomes: Vec<(String, Outcome)>,
    /// Wall time of the whole run.
    pub wall_s: f64,
}

impl RunReport {
    fn count(&self, f: impl Fn(&Outcome) -> bool) -> usize {
        self.outcomes.iter().filter(|(_, o)| f(o)).count()
    }
    /// Instances that were cache hits (including reuse after waiting).
    pub fn cached(&self) -> usize {
        self.count(|o| matches!(o, Outcome::Cached | Outcome::Reused))
    }
    /// Instances that ran.
    pub fn ran(&self) -> usize {
        self.count(|o| matches!(o, Outcome::Ran { .. }))
    }
    /// Instances that failed.
    pub fn failed(&self) -> usize {
        self.count(|o| matches!(o, Outcome::Failed(_)))
    }
    /// Instances skipped.
    pub fn skipped(&self) -> usize {
        self.count(|o| matches!(o, Outcome::Skipped(_)))
    }
    /// The outcome of one instance.
    pub fn outcome(&self, id: &str) -> Option<&Outcome> {
        self.outcomes.iter().find(|(i, _)| i == id).map(|(_, o)| o)
    }
    /// `stages: 3 cached, 2 ran, 0 failed, 0 skipped in 1.23 s`.
    pub fn summary_line(&self) -> String {
        format!(
            "stages: {} cached, {} ran, {} failed, {} skipped in {:.2} s",
            self.cached(),
            self.ran(),
            self.failed(),
            self.skipped(),
            self.wall_s
        )
    }
}

#[derive(Clone, Copy, PartialEq)]
enum State {
    Pending,
    Running,
    Ok,
    Bad,
}

struct Shared<'a> {
    graph: &'a Graph,
    store: &'a Store,
    experiment: &'a str,
    opts: &'a RunOptions,
    bars: MultiProgress,
    git: OnceLock<(Option<String>, Option<bool>)>,
}

impl Shared<'_> {
    fn say(&self, line: String) {
        if self.bars.is_hidden() {
            eprintln!("{line}");
        } else {
            let _ = self.bars.println(line);
        }
    }
}

/// Runs the graph's stages for `experiment`, then regenerates `results/<experiment>/`.
/// Errors are only those that stop everything (store unusable); stage failures are outcomes.
pub fn run(
    graph: &Graph,
    store: &Store,
    experiment: &str,
    opts: &RunOptions,
) -> Result<RunReport, EngineError> {
    let t0 = Instant::now();
    store.sweep_stale_scratch()?;
    let n = graph.nodes().len();
    let Selection { keep, force } = select(graph, opts)?;

    let bars = if opts.progress {
        MultiProgress::new()
    } else {
        MultiProgress::with_draw_target(ProgressDrawTarget::hidden())
    };
    let total_bar = bars.add(ProgressBar::new(keep.iter().filter(|k| **k).count() as u64));
    total_bar.set_style(
        ProgressStyle::with_template(
            "{prefix:>24} [{bar:30}] {pos}/{len} stages {msg} ({elapsed})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    total_bar.set_prefix(experiment.to_string());
    let shared = Shared {
        graph,
        store,
        experiment,
        opts,
        bars,
        git: OnceLock::new(),
    };

    let mut state = vec![State::Pending; n];
    let mut outcomes: Vec<Option<Outcome>> = vec![None; n];
    for ((kept, st), outcome) in keep.iter().zip(state.iter_mut()).zip(outcomes.iter_mut()) {
        if !kept {
            *st = State::Bad;
            *outcome = Some(Outcome::Skipped("not selected by --only".into()));
        }
    }
    let jobs = opts.jobs.max(1);
    let mut stop = false;
    std::thread::scope(|scope| {
        let (tx, rx) = mpsc::channel::<(usize, Outcome)>();
        let mut running = 0usize;
        loop {
            for i in 0..n {
                if state[i] != State::Pending {
                    continue;
                }
                let ups = &graph.nodes()[i].upstream;
                if let Some(&bad) = ups.iter().find(|&&u| state[u] == State::Bad) {
                    state[i] = State::Bad;
                    outcomes[i] = Some(Outcome::Skipped(format!(
                        "upstream `{}` did not complete",
                        graph.nodes()[bad].id()
                    )));
                    continue;
                }
                if stop {
                    state[i] = State::Bad;
                    outcomes[i] = Some(Outcome::Skipped(
                        "an earlier stage failed (use --keep-going to continue)".into(),
                    ));
                    continue;
                }
                if running < jobs && ups.iter().all(|&u| state[u] == State::Ok) {
                    state[i] = State::Running;
                    running += 1;
                    let tx = tx.clone();
                    let shared = &shared;
                    let forced = force[i];
                    scope.spawn(move || {
                        let outcome = execute(shared, &shared.graph.nodes()[i], forced);
                        let _ = tx.send((i, outcome));
                    });
                }
            }
            if running == 0 {
                break;
            }
            let Ok((i, outcome)) = rx.recv() else { break };
            running -= 1;
            let node = &graph.nodes()[i];
            match &outcome {
                Outcome::Failed(msg) => {
                    state[i] = State::Bad;
                    shared.say(format!("FAILED {}: {msg}", node.id()));
                    if !opts.keep_going {
                        stop = true;
                    }
                }
                Outcome::Ran { seconds } => {
                    state[i] = State::Ok;
                    shared.say(format!(
                        "ran    {} ({:.2} s, key {})",
                        node.id(),
                        seconds,
                        &node.key[..12]
                    ));
                }
                Outcome::Reused => {
                    state[i] = State::Ok;
                    shared.say(format!(
                        "reused {} (computed by a concurrent run)",
                        node.id()
                    ));
                }
                _ => state[i] = State::Ok,
            }
            total_bar.inc(1);
            outcomes[i] = Some(outcome);
        }
    });
    total_bar.finish_and_clear();

    if opts.refresh_view {
        view::refresh(graph, store, experiment)?;
    }
    let outcomes = graph
        .nodes()
        .iter()
        .zip(outcomes)
        .map(|(node, o)| {
            (
                node.id().to_string(),
                o.unwrap_or(Outcome::Skipped("not reached".into())),
            )
        })
        .collect();
    Ok(RunReport {
        outcomes,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// Which nodes a run covers (`--only` and their ancestors) and which it recomputes (`--force`),
/// one flag per node in graph order.
pub struct Selection {
    /// Nodes the run covers.
    pub keep: Vec<bool>,
    /// Nodes recomputed even when cached.
    pub force: Vec<bool>,
}

/// Resolves `--only` and `--force` selectors against the graph.
pub fn select(graph: &Graph, opts: &RunOptions) -> Result<Selection, EngineError> {
    let n = graph.nodes().len();
    let keep = if opts.only.is_empty() {
        vec![true; n]
    } else {
        let mut sel = Vec::new();
        for s in &opts.only {
            sel.extend(graph.select(s)?);
        }
        graph.with_ancestors(&sel)
    };
    let mut force = vec![false; n];
    for s in &opts.force {
        for i in graph.select(s)? {
            force[i] = true;
        }
    }
    Ok(Selection { keep, force })
}

/// Runs exactly one instance, `id`, the way a cluster job does: a hit when its key is already
/// committed, otherwise computed under the key's lock and committed (scratch, manifest, rename).
/// Every upstream entry must be committed already; the view is not refreshed.
pub fn run_one(
    graph: &Graph,
    store: &Store,
    experiment: &str,
    id: &str,
    force: bool,
    opts: &RunOptions,
) -> Result<Outcome, EngineError> {
    let node = graph.get(id).ok_or_else(|| EngineError::UnknownSelector {
        selector: id.to_string(),
        available: graph
            .nodes()
            .iter()
            .map(Node::id)
            .collect::<Vec<_>>()
            .join(", "),
    })?;
    for &u in &node.upstream {
        let up = &graph.nodes()[u];
        if !store.is_committed(up.stage(), &up.key) {
            return Err(EngineError::UpstreamNotCommitted {
                instance: id.to_string(),
                upstream: up.id().to_string(),
                key: up.key.clone(),
            });
        }
    }
    let bars = if opts.progress {
        MultiProgress::new()
    } else {
        MultiProgress::with_draw_target(ProgressDrawTarget::hidden())
    };
    let shared = Shared {
        graph,
        store,
        experiment,
        opts,
        bars,
        git: OnceLock::new(),
    };
    Ok(execute(&shared, node, force))
}

/// Writes the experiment's index record of `node` (its key and preimage at this run).
pub fn record_index(store: &Store, experiment: &str, node: &Node) -> Result<(), EngineError> {
    record_index_as(store, experiment, node.id(), node)
}

/// Records `node`'s key under `experiment`'s index as its instance `instance`.
fn record_index_as(
    store: &Store,
    experiment: &str,
    instance: &str,
    node: &Node,
) -> Result<(), EngineError> {
    index::write(
        store,
        experiment,
        &IndexRecord {
            instance: instance.to_string(),
            key: node.key.clone(),
            preimage: node.preimage.clone(),
        },
    )
}

fn record(shared: &Shared<'_>, node: &Node) -> Result<(), EngineError> {
    if !shared.opts.record_index {
        return Ok(());
    }
    record_index(shared.store, shared.experiment, node)?;
    for (experiment, instance) in shared
        .opts
        .index_aliases
        .get(node.id())
        .into_iter()
        .flatten()
    {
        record_index_as(shared.store, experiment, instance, node)?;
    }
    Ok(())
}

fn execute(shared: &Shared<'_>, node: &Node, force: bool) -> Outcome {
    match execute_inner(shared, node, force) {
        Ok(o) => o,
        Err(e) => Outcome::Failed(e.to_string()),
    }
}

fn execute_inner(shared: &Shared<'_>, node: &Node, force: bool) -> Result<Outcome, EngineError> {
    let store = shared.store;
    let (stage, key) = (node.stage(), node.key.as_str());
    if !force && store.is_committed(stage, key) {
        record(shared, node)?;
        return Ok(Outcome::Cached);
    }
    let (_lock, waited) = KeyLock::acquire(&store.lock_path(stage, key))?;
    if waited {
        tracing::info!(
            instance = node.id(),
            "waited for a concurrent run of the same key"
        );
    }
    // Re-check under the lock: another run may have committed between the check above and
    // taking the lock, with or without this run having to wait.
    if !force && store.is_committed(stage, key) {
        record(shared, node)?;
        return Ok(Outcome::Reused);
    }
    store.clear_scratch(stage, key)?;
    let scratch = store.new_scratch(stage, key)?;
    let out = scratch.join("out");
    let nodes = shared.graph.nodes();
    let upstream = node
        .upstream
        .iter()
        .map(|&u| {
            let n = &nodes[u];
            UpstreamOutput {
                id: n.id().into(),
                stage: n.stage().into(),
                key: n.key.clone(),
                dir: store.out_dir(n.stage(), &n.key),
            }
        })
        .collect();
    let draw_key = node.preimage.draw_key();
    let ctx = StageContext {
        instance: node.id(),
        key,
        draw_key: &draw_key,
        seed: node.instance.seed,
        experiment: shared.experiment,
        upstream,
        bars: &shared.bars,
    };
    let started = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0);
    let t0 = Instant::now();
    let result = catch_unwind(AssertUnwindSafe(|| node.instance.stage.run(&ctx, &out)));
    let seconds = t0.elapsed().as_secs_f64();
    let summary = match result {
        Ok(Ok(summary)) => summary,
        Ok(Err(e)) => {
            let _ = std::fs::remove_dir_all(&scratch);
            return Ok(Outcome::Failed(e.to_string()));
        }
        Err(panic) => {
            let _ = std::fs::remove_dir_all(&scratch);
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            return Ok(Outcome::Failed(format!("stage panicked: {msg}")));
        }
    };
    let outputs = digest_tree(&out)?;
    if let Some(missing) = summary
        .view
        .iter()
        .find(|v| !outputs.contains_key(&v.output))
    {
        let _ = std::fs::remove_dir_all(&scratch);
        return Ok(Outcome::Failed(format!(
            "the summary publishes `{}`, which the stage did not write",
            missing.output
        )));
    }
    let (git_rev, git_dirty) = shared.git.get_or_init(git_state).clone();
    let manifest = Manifest {
        key: key.to_string(),
        preimage: node.preimage.clone(),
        instance: node.id().to_string(),
        experiment: shared.experiment.to_string(),
        started_unix_s: started,
        duration_s: seconds,
        outputs,
        summary,
        git_rev,
        git_dirty,
        host: host_name(),
        command_line: shared.opts.command_line.clone(),
    };
    store.commit(&scratch, &manifest)?;
    record(shared, node)?;
    Ok(Outcome::Ran { seconds })
}

fn git_state() -> (Option<String>, Option<bool>) {
    let run = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .stderr(std::process::Stdio::null())
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let rev = run(&["rev-parse", "HEAD"]);
    let dirty = rev
        .as_ref()
        .and_then(|_| run(&["status", "--porcelain", "--untracked-files=no"]))
        .map(|s| !s.is_empty());
    (rev, dirty)
}

fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}
