//! The figures README.md ships are what today's code and configs compute: their recorded plot
//! keys equal the keys computed now (nothing is run), or they are marked stale and the README
//! says so next to them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use gaitlab::cli::pipeline::pipeline;
use gaitlab::config::Provenance;
use gaitlab::engine::provenance::{check, FigureList, ShippedProvenance};
use gaitlab::engine::{Experiment, Graph};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn shipped_figures_match_todays_keys_or_are_flagged_stale() {
    // Experiment files name robot folders relative to the repository root.
    std::env::set_current_dir(root()).unwrap();
    let dir = root().join("docs/figures");
    let list = FigureList::read(&dir.join("figures.toml")).unwrap();
    let record = ShippedProvenance::read(&dir.join("provenance.json")).unwrap();
    let p = pipeline();
    let experiments: Vec<(String, Experiment)> = list
        .experiments()
        .into_iter()
        .map(|e| {
            let exp =
                Experiment::load(Path::new(&e), &[], &p).unwrap_or_else(|err| panic!("{e}: {err}"));
            (e, exp)
        })
        .collect();
    let graphs: BTreeMap<String, (&Graph, &Provenance)> = experiments
        .iter()
        .map(|(k, e)| (k.clone(), (&e.graph, &e.resolved.provenance)))
        .collect();
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    for f in &list.figure {
        assert!(
            dir.join(&f.file).exists(),
            "docs/figures/{} is listed but missing",
            f.file
        );
        assert!(
            readme.contains(&format!("docs/figures/{}", f.file)),
            "docs/figures/{} is listed but the README does not show it",
            f.file
        );
    }
    let problems = check(&list, &record, &graphs, &readme);
    assert!(problems.is_empty(), "\n{}", problems.join("\n"));
}

#[test]
fn a_changed_input_makes_a_recorded_figure_stale_naming_the_key() {
    std::env::set_current_dir(root()).unwrap();
    let p = pipeline();
    let smoke = root().join("experiments/smoke.toml");
    let before = Experiment::load(&smoke, &["train.epochs=2".to_string()], &p).unwrap();
    let now = Experiment::load(&smoke, &[], &p).unwrap();
    let exp = "experiments/smoke.toml".to_string();
    let list: FigureList = toml::from_str(
        "[[figure]]\nfile = \"f.png\"\nexperiment = \"experiments/smoke.toml\"\noutput = \"figures/f.png\"\n",
    )
    .unwrap();
    let record = ShippedProvenance {
        figures: [(
            "f.png".to_string(),
            before.graph.get("plot").unwrap().key.clone(),
        )]
        .into(),
        experiments: [(
            exp.clone(),
            before
                .graph
                .nodes()
                .iter()
                .map(|n| (n.id().to_string(), n.preimage.clone()))
                .collect(),
        )]
        .into(),
        revision: String::new(),
    };
    let graphs: BTreeMap<String, (&Graph, &Provenance)> =
        [(exp.clone(), (&now.graph, &now.resolved.provenance))].into();
    let problems = check(&list, &record, &graphs, "");
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert!(
        problems[0].contains("f.png is stale") && problems[0].contains("train.epochs"),
        "{problems:?}"
    );
    // Unchanged inputs: nothing to report.
    let same: BTreeMap<String, (&Graph, &Provenance)> =
        [(exp, (&before.graph, &before.resolved.provenance))].into();
    assert!(check(&list, &record, &same, "").is_empty());
    // A stale mark needs the README to say so.
    let marked: FigureList = toml::from_str(
        "[[figure]]\nfile = \"f.png\"\nexperiment = \"experiments/smoke.toml\"\noutput = \"f\"\nstale = \"old\"\n",
    )
    .unwrap();
    assert_eq!(
        check(&marked, &record, &graphs, "![x](docs/figures/f.png)").len(),
        1
    );
    assert!(check(
        &marked,
        &record,
        &graphs,
        "![x](docs/figures/f.png)\n\n**Stale:** old"
    )
    .is_empty());
}
