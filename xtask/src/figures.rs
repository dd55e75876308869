//! `cargo xtask figures [EXPERIMENT...]`: copies the README's figures (docs/figures/figures.toml)
//! from the cached plot stage of each experiment at today's key, and records their provenance
//! in docs/figures/provenance.json (src/engine/provenance.rs). Runs nothing: run the
//! experiments first. With experiment files given, only their figures are refreshed.

use std::collections::BTreeMap;
use std::path::Path;

use gaitlab::cli::pipeline::pipeline;
use gaitlab::engine::provenance::{copy_figures, FigureList};
use gaitlab::engine::{Experiment, Store};

/// Entry point; `args` are the experiment files to refresh (all when empty).
pub fn run(args: Vec<String>) -> Result<(), Box<dyn std::error::Error>> {
    let figures_dir = Path::new("docs/figures");
    let list = FigureList::read(&figures_dir.join("figures.toml"))?;
    let wanted: Vec<String> = if args.is_empty() {
        list.experiments()
    } else {
        args
    };
    let p = pipeline();
    let mut experiments = Vec::new();
    for exp in &wanted {
        if !list.experiments().contains(exp) {
            return Err(format!(
                "{exp} ships no figure in docs/figures/figures.toml (it lists: {})",
                list.experiments().join(", ")
            )
            .into());
        }
        experiments.push((exp.clone(), Experiment::load(Path::new(exp), &[], &p)?));
    }
    let graphs: BTreeMap<String, &gaitlab::engine::Graph> = experiments
        .iter()
        .map(|(k, e)| (k.clone(), &e.graph))
        .collect();
    let revision = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .unwrap_or_default();
    let copied = copy_figures(
        &list,
        &graphs,
        &Store::new("results"),
        figures_dir,
        &revision,
    )?;
    for f in copied {
        println!("copied {}", f.display());
    }
    println!("wrote {}", figures_dir.join("provenance.json").display());
    Ok(())
}
