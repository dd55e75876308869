//! Submits an experiment's graph to Slurm, one job per stage instance that is not cached, and
//! waits for it (or returns at once with `--detach`): progress from polling `squeue`, a failed
//! job fails its stage with Slurm's state, exit code and log, its dependants are cancelled, and
//! Ctrl-C cancels what this run submitted.

use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::engine::executor::{record_index, select, Selection};
use crate::engine::graph::{Graph, Node};
use crate::engine::{view, Outcome, RunOptions, RunReport, Store};

use super::client::SlurmClient;
use super::error::SlurmError;
use super::interrupt::InterruptGuard;
use super::job_info::{JobState, QueueEntry};
use super::job_spec::{sbatch_args, StageCommand};
use super::resources::SlurmSettings;
use super::run_record::{create_log_dir, log_pattern, RunRecord, SubmittedJob};

/// Consecutive failed `squeue` polls tolerated (a busy controller) before the wait gives up.
const QUEUE_RETRIES: u32 = 30;
/// Log lines quoted in a failure message.
const LOG_TAIL_LINES: usize = 8;

/// How to submit.
#[derive(Debug, Clone)]
pub struct SubmitOptions {
    /// `--only`, `--force`, `--keep-going`, progress bars (`jobs` is Slurm's business).
    pub run: RunOptions,
    /// Return once everything is submitted instead of waiting.
    pub detach: bool,
}

/// What a Slurm run did.
#[derive(Debug, Clone)]
pub struct SlurmReport {
    /// Outcome per instance, as a local run reports them; with `--detach`, queued instances are
    /// `Skipped` with their job id.
    pub report: RunReport,
    /// The jobs this run submitted.
    pub submitted: Vec<SubmittedJob>,
    /// Jobs of an earlier, still queued submission this run waited on instead of submitting.
    pub adopted: Vec<SubmittedJob>,
    /// True when the run returned after submitting.
    pub detached: bool,
    /// True when SIGINT or SIGTERM cut the wait short.
    pub interrupted: bool,
}

struct Tracked {
    job: SubmittedJob,
    adopted: bool,
}

struct Run<'a> {
    graph: &'a Graph,
    store: &'a Store,
    client: &'a SlurmClient,
    bars: MultiProgress,
    total: ProgressBar,
    outcomes: Vec<Option<Outcome>>,
    tracked: Vec<Option<Tracked>>,
}

impl Run<'_> {
    fn say(&self, line: String) {
        if self.bars.is_hidden() {
            eprintln!("{line}");
        } else {
            let _ = self.bars.println(line);
        }
    }

    fn finish(&mut self, i: usize, outcome: Outcome) {
        self.outcomes[i] = Some(outcome);
        self.total.inc(1);
    }

    /// Waiting jobs (submitted or adopted, no outcome yet).
    fn active(&self) -> Vec<usize> {
        (0..self.outcomes.len())
            .filter(|&i| self.tracked[i].is_some() && self.outcomes[i].is_none())
            .collect()
    }

    fn job(&self, i: usize) -> &SubmittedJob {
        // Only called for indices `active` returned, which all have a job.
        match &self.tracked[i] {
            Some(t) => &t.job,
            None => unreachable!("stage {i} has no job"),
        }
    }

    /// Cancels the waiting jobs among `targets` and gives them `why` (with the job id).
    fn cancel(&mut self, targets: &[usize], why: &str) -> Result<(), SlurmError> {
        let targets: Vec<usize> = targets
            .iter()
            .copied()
            .filter(|&i| self.tracked[i].is_some() && self.outcomes[i].is_none())
            .collect();
        let jobs: Vec<String> = targets.iter().map(|&i| self.job(i).job.clone()).collect();
        self.client.cancel(&jobs)?;
        let nodes = self.graph.nodes();
        for (i, job) in targets.into_iter().zip(jobs) {
            // A job may have finished between the last poll and the cancel.
            let outcome = match self.store.manifest(nodes[i].stage(), &nodes[i].key) {
                Some(m) => Outcome::Ran {
                    seconds: m.duration_s,
                },
                None => Outcome::Skipped(format!("{why}; Slurm job {job} cancelled")),
            };
            self.finish(i, outcome);
        }
        Ok(())
    }

    /// Every node downstream of `i`.
    fn descendants(&self, i: usize) -> Vec<usize> {
        let nodes = self.graph.nodes();
        let mut bad: BTreeSet<usize> = BTreeSet::from([i]);
        let mut out = Vec::new();
        // Topological order: an upstream is always visited before its dependants.
        for (j, node) in nodes.iter().enumerate().skip(i + 1) {
            if node.upstream.iter().any(|u| bad.contains(u)) {
                bad.insert(j);
                out.push(j);
            }
        }
        out
    }

    /// The outcome of a job that is no longer queued or running.
    fn finished(&self, i: usize, seen: Option<&QueueEntry>) -> Result<Outcome, SlurmError> {
        let node = &self.graph.nodes()[i];
        let job = self.job(i);
        if let Some(m) = self.store.manifest(node.stage(), &node.key) {
            return Ok(Outcome::Ran {
                seconds: m.duration_s,
            });
        }
        let info = self.client.show_job(&job.job)?;
        let state = info
            .as_ref()
            .map(|i| i.state.clone())
            .or_else(|| seen.map(|e| e.state.clone()));
        let mut what = match &state {
            Some(s) => format!("Slurm job {} {}", job.job, s.name()),
            None => format!(
                "Slurm job {} left the queue (neither squeue nor scontrol knows it any more)",
                job.job
            ),
        };
        if let Some(info) = &info {
            match (info.exit_code, info.signal) {
                (Some(c), Some(s)) => what.push_str(&format!(" (exit code {c}, signal {s})")),
                (Some(c), None) => what.push_str(&format!(" (exit code {c})")),
                (None, Some(s)) => what.push_str(&format!(" (signal {s})")),
                (None, None) => {}
            }
            if info.reason != "None" {
                what.push_str(&format!(", reason {}", info.reason));
            }
        }
        if state == Some(JobState::Completed) {
            what.push_str(&format!(" but key {} is not committed", node.key));
        }
        Ok(Outcome::Failed(format!(
            "{what}; log {}{}",
            job.log.display(),
            log_tail(&job.log)
        )))
    }
}

/// The last lines of a job log, indented, or nothing when it cannot be read.
fn log_tail(path: &Path) -> String {
    let Ok(text) = std::fs::read_to_string(path) else {
        return String::new();
    };
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    let tail = &lines[lines.len().saturating_sub(LOG_TAIL_LINES)..];
    if tail.is_empty() {
        return String::new();
    }
    format!(
        "\n{}",
        tail.iter()
            .map(|l| format!("    | {l}"))
            .collect::<Vec<_>>()
            .join("\n")
    )
}

fn unix_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

fn stage_kinds(graph: &Graph) -> Vec<&str> {
    let mut kinds: Vec<&str> = Vec::new();
    for n in graph.nodes() {
        if !kinds.contains(&n.stage()) {
            kinds.push(n.stage());
        }
    }
    kinds
}

/// What the job of a node runs: the command and the instance id it passes to `stage-run` (the
/// node's own id, or, in a merged sweep graph, the id within the variant the command loads).
pub type JobCommandFor<'a> = dyn Fn(&Node) -> (StageCommand, String) + 'a;

/// Every node runs `command` under its own id.
pub fn same_command(command: &StageCommand) -> impl Fn(&Node) -> (StageCommand, String) + '_ {
    move |node| (command.clone(), node.id().to_string())
}

/// Submits every selected instance of `graph` that is not committed as one Slurm job running
/// `job_command(node)` on it, dependencies as `afterok`, then waits for them unless
/// `opts.detach`. Refreshes `results/<experiment>/` once the jobs are done (unless
/// `opts.run.refresh_view` is off).
pub fn run(
    graph: &Graph,
    store: &Store,
    experiment: &str,
    settings: &SlurmSettings,
    job_command: &JobCommandFor<'_>,
    opts: &SubmitOptions,
    client: &SlurmClient,
) -> Result<SlurmReport, SlurmError> {
    let t0 = Instant::now();
    settings.validate(&stage_kinds(graph))?;
    store.sweep_stale_scratch()?;
    let Selection { keep, force } = select(graph, &opts.run)?;
    let guard = InterruptGuard::install();
    let n = graph.nodes().len();
    let bars = if opts.run.progress {
        MultiProgress::new()
    } else {
        MultiProgress::with_draw_target(ProgressDrawTarget::hidden())
    };
    let total = bars.add(ProgressBar::new(keep.iter().filter(|k| **k).count() as u64));
    total.set_style(
        ProgressStyle::with_template(
            "{prefix:>24} [{bar:30}] {pos}/{len} stages {msg} ({elapsed})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    total.set_prefix(experiment.to_string());
    let mut run = Run {
        graph,
        store,
        client,
        bars,
        total,
        outcomes: vec![None; n],
        tracked: (0..n).map(|_| None).collect(),
    };
    for (i, kept) in keep.iter().enumerate() {
        if !kept {
            run.outcomes[i] = Some(Outcome::Skipped("not selected by --only".into()));
        }
    }

    let previous = match RunRecord::read(store, experiment) {
        Ok(r) => r.unwrap_or_default(),
        Err(e) => {
            run.say(format!("warning: {e}; ignoring the earlier run record"));
            RunRecord::default()
        }
    };
    let previous_ids: Vec<String> = previous.jobs.iter().map(|j| j.job.clone()).collect();
    let mut live: HashMap<String, QueueEntry> = client
        .queue(&previous_ids)?
        .into_iter()
        .filter(|(_, e)| !e.state.is_final())
        .collect();
    create_log_dir(store, experiment)?;

    let mut cached = 0usize;
    let mut interrupted = false;
    for (i, node) in graph.nodes().iter().enumerate() {
        if run.outcomes[i].is_some() {
            continue;
        }
        if !force[i] && store.is_committed(node.stage(), &node.key) {
            record_index(store, experiment, node)?;
            run.finish(i, Outcome::Cached);
            cached += 1;
            continue;
        }
        if guard.interrupted() {
            interrupted = true;
            break;
        }
        if let Some(prev) = previous
            .job_for(node.id(), &node.key)
            .filter(|p| live.contains_key(&p.job))
        {
            // An earlier job is adopted only while the chain it waits on is intact: every
            // upstream committed or itself adopted, and Slurm not yet calling it hopeless.
            let intact = node.upstream.iter().all(|&u| {
                let up = &graph.nodes()[u];
                store.is_committed(up.stage(), &up.key)
                    || run.tracked[u].as_ref().is_some_and(|t| t.adopted)
            }) && live
                .get(&prev.job)
                .is_some_and(|e| e.reason != "DependencyNeverSatisfied");
            if intact && !force[i] {
                run.tracked[i] = Some(Tracked {
                    job: prev.clone(),
                    adopted: true,
                });
                continue;
            }
            // Left alone it would wait forever on a dead dependency or race the new job.
            client.cancel(std::slice::from_ref(&prev.job))?;
            live.remove(&prev.job);
        }
        match submit(&run, node, experiment, settings, job_command, force[i]) {
            Ok(job) => {
                run.tracked[i] = Some(Tracked {
                    job,
                    adopted: false,
                })
            }
            Err(e) => {
                // Leave nothing half-submitted behind.
                let mine = submitted_by(&run, false);
                let _ = client.cancel(&mine.iter().map(|j| j.job.clone()).collect::<Vec<_>>());
                return Err(e);
            }
        }
    }
    let submitted = submitted_by(&run, false);
    let adopted = submitted_by(&run, true);
    let mut record = RunRecord {
        experiment: experiment.to_string(),
        submitted_unix_s: unix_now(),
        jobs: run
            .tracked
            .iter()
            .flatten()
            .map(|t| t.job.clone())
            .collect(),
    };
    // Keep an earlier submission's live jobs that this run neither adopted nor replaced.
    for j in &previous.jobs {
        if live.contains_key(&j.job) && !record.jobs.iter().any(|r| r.instance == j.instance) {
            record.jobs.push(j.clone());
        }
    }
    if !record.jobs.is_empty() {
        record.write(store)?;
    }
    let mut line = format!(
        "slurm: {} job(s) submitted, {} cached",
        submitted.len(),
        cached
    );
    if !adopted.is_empty() {
        line.push_str(&format!(
            ", {} already queued by an earlier submission",
            adopted.len()
        ));
    }
    if let (Some(first), Some(last)) = (submitted.first(), submitted.last()) {
        line.push_str(&format!(" (jobs {}..{})", first.job, last.job));
    }
    run.say(line);

    if opts.detach && !interrupted {
        for i in run.active() {
            let job = run.job(i).job.clone();
            run.outcomes[i] = Some(Outcome::Skipped(format!(
                "queued as Slurm job {job} (--detach)"
            )));
        }
        run.total.finish_and_clear();
        return Ok(report(run, t0, submitted, adopted, true, false));
    }

    let poll = settings.poll_interval();
    let mut failed_polls = 0u32;
    loop {
        let active = run.active();
        if active.is_empty() {
            break;
        }
        if interrupted || guard.interrupted() {
            interrupted = true;
            let mine: Vec<usize> = active
                .iter()
                .copied()
                .filter(|&i| run.tracked[i].as_ref().is_some_and(|t| !t.adopted))
                .collect();
            run.cancel(&mine, "interrupted")?;
            for i in run.active() {
                let job = run.job(i).job.clone();
                run.outcomes[i] = Some(Outcome::Skipped(format!(
                    "interrupted; Slurm job {job} of an earlier submission left queued"
                )));
            }
            break;
        }
        let ids: Vec<String> = active.iter().map(|&i| run.job(i).job.clone()).collect();
        let queue = match client.queue(&ids) {
            Ok(q) => {
                failed_polls = 0;
                q
            }
            Err(e) => {
                failed_polls += 1;
                if failed_polls > QUEUE_RETRIES {
                    return Err(e);
                }
                sleep_unless_interrupted(poll, &guard);
                continue;
            }
        };
        for &i in &active {
            if run.outcomes[i].is_some() {
                continue; // cancelled as a dependant earlier in this pass
            }
            let entry = queue.get(&run.job(i).job);
            if let Some(e) = entry.filter(|e| !e.state.is_final()) {
                if e.reason == "DependencyNeverSatisfied" {
                    run.cancel(&[i], "a dependency of this job can never be satisfied")?;
                }
                continue;
            }
            let outcome = run.finished(i, entry)?;
            let id = graph.nodes()[i].id().to_string();
            let job = run.job(i).job.clone();
            match &outcome {
                Outcome::Ran { seconds } => {
                    run.say(format!("ran    {id} ({seconds:.2} s, Slurm job {job})"));
                    run.finish(i, outcome);
                }
                Outcome::Failed(msg) => {
                    run.say(format!("FAILED {id}: {msg}"));
                    run.finish(i, outcome);
                    let below = run.descendants(i);
                    run.cancel(&below, &format!("upstream `{id}` failed"))?;
                    if !opts.run.keep_going {
                        let waiting: Vec<usize> = run
                            .active()
                            .into_iter()
                            .filter(|&j| {
                                queue
                                    .get(&run.job(j).job)
                                    .is_some_and(|e| e.state == JobState::Pending)
                            })
                            .collect();
                        run.cancel(
                            &waiting,
                            "an earlier stage failed (use --keep-going to continue)",
                        )?;
                    }
                }
                _ => run.finish(i, outcome),
            }
        }
        let (mut running, mut pending) = (0, 0);
        for i in run.active() {
            match queue.get(&run.job(i).job).map(|e| &e.state) {
                Some(JobState::Running) => running += 1,
                _ => pending += 1,
            }
        }
        run.total
            .set_message(format!("{running} running, {pending} pending on Slurm"));
        if !run.active().is_empty() {
            sleep_unless_interrupted(poll, &guard);
        }
    }
    for o in run.outcomes.iter_mut().filter(|o| o.is_none()) {
        *o = Some(Outcome::Skipped(if interrupted {
            "not submitted (interrupted)".into()
        } else {
            "not reached".into()
        }));
    }
    run.total.finish_and_clear();
    // Jobs run `stage-run --no-index`: the index is this experiment's (or sweep's) to write.
    for (i, node) in graph.nodes().iter().enumerate() {
        if matches!(run.outcomes[i], Some(Outcome::Ran { .. })) {
            record_index(store, experiment, node)?;
        }
    }
    if opts.run.refresh_view {
        view::refresh(graph, store, experiment)?;
    }
    Ok(report(run, t0, submitted, adopted, false, interrupted))
}

fn submitted_by(run: &Run<'_>, adopted: bool) -> Vec<SubmittedJob> {
    run.tracked
        .iter()
        .flatten()
        .filter(|t| t.adopted == adopted)
        .map(|t| t.job.clone())
        .collect()
}

fn submit(
    run: &Run<'_>,
    node: &Node,
    experiment: &str,
    settings: &SlurmSettings,
    job_command: &JobCommandFor<'_>,
    force: bool,
) -> Result<SubmittedJob, SlurmError> {
    let (command, instance) = job_command(node);
    let after: Vec<String> = node
        .upstream
        .iter()
        .filter_map(|&u| run.tracked[u].as_ref().map(|t| t.job.job.clone()))
        .collect();
    let pattern = log_pattern(run.store, experiment, node.id());
    let args = sbatch_args(
        &format!("gaitlab:{experiment}/{}", node.id()),
        &pattern,
        &command.workdir,
        &settings.resources(node.stage()),
        &after,
    );
    let job = run.client.submit(
        node.id(),
        &args,
        &command.script(&instance, &node.key, force),
    )?;
    let log = PathBuf::from(pattern.display().to_string().replace("%j", &job));
    Ok(SubmittedJob {
        instance: node.id().to_string(),
        key: node.key.clone(),
        job,
        log,
    })
}

/// Sleeps `total` in short slices so Ctrl-C is answered within a tenth of a second.
fn sleep_unless_interrupted(total: Duration, guard: &InterruptGuard) {
    let slice = Duration::from_millis(100);
    let until = Instant::now() + total;
    while !guard.interrupted() {
        let now = Instant::now();
        if now >= until {
            break;
        }
        std::thread::sleep(slice.min(until - now));
    }
}

fn report(
    run: Run<'_>,
    t0: Instant,
    submitted: Vec<SubmittedJob>,
    adopted: Vec<SubmittedJob>,
    detached: bool,
    interrupted: bool,
) -> SlurmReport {
    let outcomes = run
        .graph
        .nodes()
        .iter()
        .zip(run.outcomes)
        .map(|(node, o)| {
            (
                node.id().to_string(),
                o.unwrap_or(Outcome::Skipped("not reached".into())),
            )
        })
        .collect();
    SlurmReport {
        report: RunReport {
            outcomes,
            wall_s: t0.elapsed().as_secs_f64(),
        },
        submitted,
        adopted,
        detached,
        interrupted,
    }
}
