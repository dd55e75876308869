//! The `Stage` trait every pipeline step implements, and the context it runs in.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};

/// Error a stage returns; any error type converts with `?`.
pub type StageError = Box<dyn std::error::Error + Send + Sync>;

/// A stage's typed params as its key's JSON. Params are plain data with string-keyed maps, so
/// serialising cannot fail; a failure is a bug in the params type, never bad input, and must
/// not yield a shared placeholder key.
pub fn params_json<T: serde::Serialize>(params: &T) -> serde_json::Value {
    serde_json::to_value(params).expect("stage params are plain, string-keyed data")
}

/// One step of the pipeline (collect, train, eval, plot, ...), holding its typed params.
///
/// The engine keys a stage instance by `name`, `version`, `params`, the code `modules` reach
/// less `modules_not_run` (every source file, the dependency versions those files link, the
/// compiler), its upstream keys and its seed; `run` must be a function of exactly those.
pub trait Stage: Send + Sync {
    /// Stage kind, e.g. `"train"`; names the cache folder `results/cache/<name>/`.
    fn name(&self) -> &str;
    /// Bump when the stage's behaviour changes in a way its modules' code does not capture.
    fn version(&self) -> u32;
    /// The subset of the configuration this stage reads. Mirror the config's nesting
    /// (e.g. `{"network": {...}, "train": {...}}`, see `Resolved::subset`) so that `plan`
    /// can name the changed key and the file:line it came from.
    fn params(&self) -> serde_json::Value;
    /// Where the stage's code starts: usually its own file (`vec![file!().to_string()]`); a
    /// module name (`"sim"`) stands for that module's whole subtree. The engine derives every
    /// file these reach (`engine::source_graph`), so nothing here is a hand-kept list.
    fn modules(&self) -> Vec<String>;
    /// Code that `modules` reach but this instance never runs, left out of its key (same forms
    /// as `modules`): the branches of a dispatch its configuration does not take
    /// (`stages::code_not_run`). Default: none.
    fn modules_not_run(&self) -> Vec<String> {
        Vec::new()
    }
    /// Computes the outputs into `out` (an empty scratch folder) and returns a summary.
    fn run(&self, ctx: &StageContext<'_>, out: &Path) -> Result<Summary, StageError>;
}

/// A stage placed in an experiment's graph: a unique id, its upstream instances and seed.
#[derive(Clone)]
pub struct StageInstance {
    /// Unique within the experiment, e.g. `"train/con/seed0"`.
    pub id: String,
    /// The stage with its params.
    pub stage: Arc<dyn Stage>,
    /// Ids of the instances whose outputs this one reads, in a fixed order.
    pub upstream: Vec<String>,
    /// Seed, when the stage is stochastic.
    pub seed: Option<u64>,
}

impl StageInstance {
    /// An instance with no upstream and no seed.
    pub fn new(id: impl Into<String>, stage: impl Stage + 'static) -> Self {
        Self {
            id: id.into(),
            stage: Arc::new(stage),
            upstream: Vec::new(),
            seed: None,
        }
    }
    /// Adds an upstream instance id.
    pub fn after(mut self, id: impl Into<String>) -> Self {
        self.upstream.push(id.into());
        self
    }
    /// Sets the seed.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = Some(seed);
        self
    }
}

impl std::fmt::Debug for StageInstance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StageInstance")
            .field("id", &self.id)
            .field("stage", &self.stage.name())
            .field("upstream", &self.upstream)
            .field("seed", &self.seed)
            .finish()
    }
}

/// What a finished stage reports: metrics for `show`, files for the human-facing view.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Scalar results (e.g. `"val_loss"`, `"survival_s_mean"`).
    #[serde(default)]
    pub metrics: BTreeMap<String, f64>,
    /// Output files copied into `results/<experiment>/`.
    #[serde(default)]
    pub view: Vec<ViewFile>,
}

impl Summary {
    /// Adds a metric.
    pub fn metric(mut self, name: impl Into<String>, value: f64) -> Self {
        self.metrics.insert(name.into(), value);
        self
    }
    /// Publishes `output` (relative to the stage's output folder) as `results/<experiment>/<name>`.
    pub fn publish(mut self, output: impl Into<String>, name: impl Into<String>) -> Self {
        self.view.push(ViewFile {
            output: output.into(),
            name: name.into(),
        });
        self
    }
}

/// One file of the human-facing view.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewFile {
    /// Path inside the stage's output folder.
    pub output: String,
    /// Path inside `results/<experiment>/`.
    pub name: String,
}

/// A committed upstream output a stage may read.
#[derive(Debug, Clone)]
pub struct UpstreamOutput {
    /// Instance id.
    pub id: String,
    /// Stage name.
    pub stage: String,
    /// Cache key.
    pub key: String,
    /// The committed output folder (read-only by convention).
    pub dir: PathBuf,
}

/// Everything a running stage may use besides its own params.
pub struct StageContext<'a> {
    /// Instance id.
    pub instance: &'a str,
    /// This instance's key.
    pub key: &'a str,
    /// What random draws are seeded from (`KeyPreimage::draw_key`): the key less code,
    /// dependencies, toolchain and upstream, so a refactor reproduces the same draws.
    pub draw_key: &'a str,
    /// Seed, if any.
    pub seed: Option<u64>,
    /// Experiment name.
    pub experiment: &'a str,
    /// Upstream outputs, in the instance's upstream order.
    pub upstream: Vec<UpstreamOutput>,
    pub(crate) bars: &'a MultiProgress,
}

impl StageContext<'_> {
    /// The upstream outputs of a given stage kind.
    pub fn upstream_of<'s>(
        &'s self,
        stage: &'s str,
    ) -> impl Iterator<Item = &'s UpstreamOutput> + 's {
        self.upstream.iter().filter(move |u| u.stage == stage)
    }

    /// A progress bar (items done / total, ETA) for a long loop; hidden when not on a terminal.
    pub fn progress(&self, total: u64, what: &str) -> ProgressBar {
        let bar = self.bars.add(ProgressBar::new(total));
        let style =
            ProgressStyle::with_template("{prefix:>24} [{bar:30}] {pos}/{len} {msg} (eta {eta})")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> ");
        bar.set_style(style);
        bar.set_prefix(self.instance.to_string());
        bar.set_message(what.to_string());
        bar
    }
}
