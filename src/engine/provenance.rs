//! Shipped figures and their provenance: which experiment, stage and key produced each figure
//! the README shows, so a test can tell — from keys alone, nothing run — when code or configs no
//! longer produce what is shipped.
//!
//! `docs/figures/figures.toml` lists what is shipped (written by hand):
//!
//! ```toml
//! [[figure]]
//! file = "heatmap_ood_grid_trot.png"          # in docs/figures/
//! experiment = "experiments/quadruped_ood.toml"
//! output = "heatmap_ood_grid_trot.png"        # file of the experiment's plot stage output
//! ```
//!
//! `cargo xtask figures` copies each from the committed cache entry of the experiment's plot
//! stage at today's key and writes `docs/figures/provenance.json`: per figure the key, per
//! experiment every stage's key preimage. [`check`] recomputes the keys and names, for a stale
//! figure, the inputs that changed. A figure that cannot be regenerated yet is marked
//! `stale = "why"` in figures.toml; the README must then say **Stale:** next to it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::config::Provenance;

use super::error::EngineError;
use super::graph::Graph;
use super::key::KeyPreimage;
use super::plan::explain;
use super::store::{write_atomic, Store};

/// The stage whose outputs are shipped.
const PLOT_STAGE: &str = "plot";

/// One figure the README ships (an entry of figures.toml).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShippedFigure {
    /// File name in `docs/figures/`.
    pub file: String,
    /// Experiment file (relative to the repository root).
    pub experiment: String,
    /// Path inside the plot stage's output folder.
    pub output: String,
    /// Set when the shipped file is known not to match today's code; the reason.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stale: Option<String>,
}

/// `docs/figures/figures.toml`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigureList {
    /// The figures.
    #[serde(default)]
    pub figure: Vec<ShippedFigure>,
}

/// `docs/figures/provenance.json`: what produced the shipped files.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ShippedProvenance {
    /// Figure file -> the plot key it was copied from.
    pub figures: BTreeMap<String, String>,
    /// Experiment file -> stage id -> key preimage, at the time of copying.
    pub experiments: BTreeMap<String, BTreeMap<String, KeyPreimage>>,
    /// `git rev-parse HEAD` when copied (informational).
    #[serde(default)]
    pub revision: String,
}

impl FigureList {
    /// Reads figures.toml.
    pub fn read(path: &Path) -> Result<Self, EngineError> {
        let text = std::fs::read_to_string(path).map_err(EngineError::io("reading", path))?;
        toml::from_str(&text)
            .map_err(|e| EngineError::Graph(format!("{}: {}", path.display(), e.message())))
    }

    /// The experiment files, each once, in order of first mention.
    pub fn experiments(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for f in &self.figure {
            if !out.contains(&f.experiment) {
                out.push(f.experiment.clone());
            }
        }
        out
    }
}

impl ShippedProvenance {
    /// Reads provenance.json (an absent file is an empty record).
    pub fn read(path: &Path) -> Result<Self, EngineError> {
        match std::fs::read_to_string(path) {
            Ok(text) => serde_json::from_str(&text)
                .map_err(|e| EngineError::Graph(format!("{}: {e}", path.display()))),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Self::default()),
            Err(e) => Err(EngineError::io("reading", path)(e)),
        }
    }
}

/// Copies every non-stale figure of `list` whose experiment is in `graphs` from the committed
/// plot entry at today's key into `figures_dir`, and records keys and preimages in
/// `figures_dir/provenance.json` (entries of other listed experiments are kept, entries the
/// list no longer names are dropped).
pub fn copy_figures(
    list: &FigureList,
    graphs: &BTreeMap<String, &Graph>,
    store: &Store,
    figures_dir: &Path,
    revision: &str,
) -> Result<Vec<PathBuf>, EngineError> {
    let record_path = figures_dir.join("provenance.json");
    let mut record = ShippedProvenance::read(&record_path)?;
    let mut copied = Vec::new();
    for (exp, graph) in graphs {
        let plot = graph.get(PLOT_STAGE).ok_or_else(|| {
            EngineError::Graph(format!("{exp} has no plot stage (no [[eval]] grids)"))
        })?;
        if !store.is_committed(PLOT_STAGE, &plot.key) {
            return Err(EngineError::Graph(format!(
                "{exp}: its plot stage at today's key {} is not in the cache; run `cargo xtask \
                 run {exp}` first",
                plot.key
            )));
        }
        let out = store.out_dir(PLOT_STAGE, &plot.key);
        for fig in list.figure.iter().filter(|f| &f.experiment == exp) {
            if fig.stale.is_some() {
                continue;
            }
            let from = out.join(&fig.output);
            let to = figures_dir.join(&fig.file);
            std::fs::copy(&from, &to).map_err(EngineError::io("copying figure", &from))?;
            record.figures.insert(fig.file.clone(), plot.key.clone());
            copied.push(to);
        }
        let preimages = graph
            .nodes()
            .iter()
            .map(|n| (n.id().to_string(), n.preimage.clone()))
            .collect();
        record.experiments.insert(exp.clone(), preimages);
    }
    // Experiments and figures the list no longer names would otherwise stay forever.
    let listed = list.experiments();
    record.experiments.retain(|e, _| listed.contains(e));
    record
        .figures
        .retain(|f, _| list.figure.iter().any(|x| &x.file == f));
    record.revision = revision.to_string();
    let text = serde_json::to_string_pretty(&record)
        .map_err(|e| EngineError::Graph(format!("provenance: {e}")))?;
    write_atomic(&record_path, &format!("{text}\n"))?;
    Ok(copied)
}

/// Problems with the shipped figures: a figure whose recorded key is not today's plot key
/// (with the changed inputs, traced to the stages where they changed), a figure never copied,
/// or a stale one the README does not flag. `graphs` maps experiment file -> (graph,
/// provenance); `readme` is the README text.
pub fn check(
    list: &FigureList,
    record: &ShippedProvenance,
    graphs: &BTreeMap<String, (&Graph, &Provenance)>,
    readme: &str,
) -> Vec<String> {
    let mut problems = Vec::new();
    for fig in &list.figure {
        if let Some(why) = &fig.stale {
            if !flagged_stale(readme, &fig.file) {
                problems.push(format!(
                    "docs/figures/{} is marked stale ({why}) but the README does not say \
                     **Stale:** next to it",
                    fig.file
                ));
            }
            continue;
        }
        let Some((graph, prov)) = graphs.get(&fig.experiment) else {
            problems.push(format!(
                "{}: experiment {} not loaded",
                fig.file, fig.experiment
            ));
            continue;
        };
        let Some(plot) = graph.get(PLOT_STAGE) else {
            problems.push(format!(
                "{}: {} has no plot stage",
                fig.file, fig.experiment
            ));
            continue;
        };
        match record.figures.get(&fig.file) {
            None => problems.push(format!(
                "docs/figures/{} has no provenance: regenerate it with `cargo xtask figures`",
                fig.file
            )),
            Some(k) if *k == plot.key => {}
            Some(_) => {
                let old = record.experiments.get(&fig.experiment);
                let reasons = root_causes(graph, old, prov);
                problems.push(format!(
                    "docs/figures/{} is stale: {} no longer computes it ({}); rerun `cargo xtask \
                     run {}` and `cargo xtask figures`, or mark it stale",
                    fig.file,
                    fig.experiment,
                    reasons.join("; "),
                    fig.experiment
                ));
            }
        }
    }
    problems
}

/// The changes at the stages whose own inputs changed (not just their upstream keys).
fn root_causes(
    graph: &Graph,
    old: Option<&BTreeMap<String, KeyPreimage>>,
    prov: &Provenance,
) -> Vec<String> {
    let Some(old) = old else {
        return vec!["no recorded preimages".into()];
    };
    let mut out = Vec::new();
    for n in graph.nodes() {
        match old.get(n.id()) {
            None => out.push(format!("{}: new stage", n.id())),
            Some(prev) if prev.key() != n.key => {
                let ids: Vec<String> = n
                    .upstream
                    .iter()
                    .map(|&u| graph.nodes()[u].id().to_string())
                    .collect();
                let own: Vec<String> = explain(prev, &n.preimage, prov, &ids)
                    .into_iter()
                    .filter(|r| !r.starts_with("upstream "))
                    .collect();
                if !own.is_empty() {
                    let shown: Vec<String> = own.iter().take(4).cloned().collect();
                    let more = own.len().saturating_sub(4);
                    let tail = if more > 0 {
                        format!(" and {more} more")
                    } else {
                        String::new()
                    };
                    out.push(format!("{}: {}{tail}", n.id(), shown.join(", ")));
                }
            }
            _ => {}
        }
    }
    if out.is_empty() {
        out.push("key changed".into());
    }
    out
}

/// Whether `**Stale:**` appears within the README paragraph that shows `docs/figures/<file>`.
fn flagged_stale(readme: &str, file: &str) -> bool {
    let needle = format!("docs/figures/{file}");
    let paras: Vec<&str> = readme.split("\n\n").collect();
    paras.iter().enumerate().any(|(i, p)| {
        p.contains(&needle)
            && paras[i.saturating_sub(1)..(i + 2).min(paras.len())]
                .iter()
                .any(|q| q.contains("**Stale:**"))
    })
}
