//! Cache keys cover what the stages really read: every robot file the loader reads, every
//! source file the stage's code reaches, the dependency versions it links and the compiler.
//! Each test edits one input (a copy of it) and checks which keys move.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use gaitlab::cli::pipeline::pipeline;
use gaitlab::engine::code_inputs::CodeInputs;
use gaitlab::engine::graph::Graph;
use gaitlab::engine::plan::explain;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The crate's sources as the build embeds them: path relative to src/ -> text.
fn sources() -> BTreeMap<String, String> {
    fn walk(dir: &Path, base: &Path, out: &mut BTreeMap<String, String>) {
        for e in fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, base, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let rel = p.strip_prefix(base).unwrap();
                let rel: Vec<String> = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                out.insert(rel.join("/"), fs::read_to_string(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(&root().join("src"), &root().join("src"), &mut out);
    out
}

fn lock() -> String {
    fs::read_to_string(root().join("Cargo.lock")).unwrap()
}

const RUSTC: &str = "rustc 1.95.0 (test)";

/// `lock` with `krate`'s version replaced by 9.9.9; returns the old version and the new lock.
fn bump(lock: &str, krate: &str) -> (String, String) {
    let field = format!("name = \"{krate}\"\nversion = \"");
    let start = lock
        .find(&field)
        .unwrap_or_else(|| panic!("{krate} is not in Cargo.lock"));
    let vstart = start + field.len();
    let vend = vstart
        + lock[vstart..]
            .find('"')
            .expect("a version string ends with a quote");
    let new = format!("{}9.9.9{}", &lock[..vstart], &lock[vend..]);
    (lock[vstart..vend].to_string(), new)
}

fn graph(sets: &[String], code: &CodeInputs) -> Graph {
    graph_of("smoke.toml", sets, code)
}

/// The graph of `experiments/<file>` under `code`.
fn graph_of(file: &str, sets: &[String], code: &CodeInputs) -> Graph {
    let path = root().join("experiments").join(file);
    let resolved = gaitlab::config::load(&path, sets).unwrap();
    pipeline().build_with(&resolved, code).unwrap()
}

/// Ids of the nodes whose key differs between two graphs of the same experiment.
fn changed(a: &Graph, b: &Graph) -> Vec<String> {
    a.nodes()
        .iter()
        .filter(|n| b.get(n.id()).map(|m| &m.key) != Some(&n.key))
        .map(|n| n.id().to_string())
        .collect()
}

fn ids(g: &Graph, stage: &str) -> Vec<String> {
    g.nodes()
        .iter()
        .filter(|n| n.stage() == stage)
        .map(|n| n.id().to_string())
        .collect()
}

fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for e in fs::read_dir(from).unwrap().flatten() {
        fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

#[test]
fn editing_the_urdf_rekeys_every_stage_that_simulates_the_robot() {
    let tmp = tempfile::tempdir().unwrap();
    let robot = tmp.path().join("go2");
    copy_dir(&root().join("robots/go2"), &robot);
    let sets = vec![format!("robot.dir=\"{}\"", robot.display())];
    let code = CodeInputs::from_sources(&sources(), &lock(), RUSTC);
    let before = graph(&sets, &code);

    let urdf = robot.join("go2.urdf");
    let text = fs::read_to_string(&urdf).unwrap();
    fs::write(&urdf, format!("{text}\n<!-- edited -->\n")).unwrap();
    let after = graph(&sets, &code);
    let moved = changed(&before, &after);
    // Every node: collect and both kinds of eval read the robot; train and plot are downstream.
    let all: Vec<String> = before.nodes().iter().map(|n| n.id().to_string()).collect();
    assert_eq!(moved, all);
    assert!(moved.iter().any(|id| id.ends_with("/expert")), "{moved:?}");

    // A file the loader never reads is not an input.
    fs::write(robot.join("README.md"), "notes").unwrap();
    assert!(changed(&after, &graph(&sets, &code)).is_empty());
}

#[test]
fn a_source_edit_rekeys_exactly_the_stages_whose_code_reaches_it() {
    let src = sources();
    let base = CodeInputs::from_sources(&src, &lock(), RUSTC);
    let g0 = graph(&[], &base);

    // Comments and layout are not code: a doc edit and a re-wrap of a file every stage
    // reaches rekey nothing.
    let mut edited = src.clone();
    let shared = edited.get_mut("config/schema.rs").unwrap();
    *shared = shared
        .replacen("impl ", "/// A doc edit.\nimpl ", 1)
        .replace(";\n", ";  \n\n")
        .replace("(&self", "(\n        &self");
    let quiet = graph(&[], &CodeInputs::from_sources(&edited, &lock(), RUSTC));
    assert!(
        changed(&g0, &quiet).is_empty(),
        "{:?}",
        changed(&g0, &quiet)
    );

    // Loading and validating the experiment run before any stage, which keys on the values
    // they produce: an edit to that code rekeys nothing (a stage that reached it would).
    for file in ["config/loading.rs", "config/validate.rs", "config/spans.rs"] {
        let g = graph(&[], &self::edited(&src, file));
        assert!(
            changed(&g0, &g).is_empty(),
            "{file}: {:?}",
            changed(&g0, &g)
        );
    }

    // eval expands its grids with config/schema.rs (EvalGrid, Sweep::values).
    let mut edited = src.clone();
    let schema = edited.get_mut("config/schema.rs").unwrap();
    *schema = schema.replacen("impl ", "const EDITED: u8 = 1;\nimpl ", 1);
    let g1 = graph(&[], &CodeInputs::from_sources(&edited, &lock(), RUSTC));
    let moved = changed(&g0, &g1);
    for id in ids(&g0, "eval") {
        assert!(
            moved.contains(&id),
            "{id} not rekeyed by config/schema.rs: {moved:?}"
        );
    }

    // Figures are drawn only by plot: an edit under src/plot/ rekeys plot and nothing else.
    let mut edited = src.clone();
    let heatmap = edited.get_mut("plot/heatmap.rs").unwrap();
    heatmap.push_str("\nconst EDITED: u8 = 1;\n");
    let g2 = graph(&[], &CodeInputs::from_sources(&edited, &lock(), RUSTC));
    let moved = changed(&g0, &g2);
    let g = base.graph();
    let chains: Vec<String> = ["stages/collect/mod.rs", "stages/train.rs", "stages/eval.rs"]
        .iter()
        .filter_map(|f| g.path_between(f, "plot/heatmap.rs"))
        .map(|c| c.join(" -> "))
        .collect();
    assert_eq!(moved, ["plot"], "reached through: {chains:#?}");

    // The reason names the file.
    let node = g2.get("plot").unwrap();
    let reasons = explain(
        &g0.get("plot").unwrap().preimage,
        &node.preimage,
        &gaitlab::config::load(&root().join("experiments/smoke.toml"), &[])
            .unwrap()
            .provenance,
        &[],
    );
    assert!(
        reasons.contains(&"code of src/plot/heatmap.rs changed".to_string()),
        "{reasons:?}"
    );

    // The simulator and the expert are reached by collect and eval, whatever their files
    // import first: the ones smoke (Go2 on the native backend) runs, not the others.
    let collect = &g0.get("collect").unwrap().preimage.code;
    assert!(
        collect.contains_key("sim/native/mod.rs")
            && collect.contains_key("expert/quadruped/as_expert.rs"),
        "{collect:?}"
    );
    assert!(
        !collect.contains_key("sim/world.rs") && !collect.contains_key("expert/biped/mod.rs"),
        "{collect:?}"
    );
    assert!(
        !collect.keys().any(|f| f.starts_with("plot/")),
        "{collect:?}"
    );
}

#[test]
fn a_dependency_version_change_rekeys_the_stages_that_link_it() {
    let src = sources();
    let lock0 = lock();
    let (old, lock1) = bump(&lock0, "rapier3d");
    // smoke on rapier: the stages that simulate link it.
    let on_rapier = ["sim.backend=\"rapier\"".to_string()];
    let g0 = graph(&on_rapier, &CodeInputs::from_sources(&src, &lock0, RUSTC));
    let g1 = graph(&on_rapier, &CodeInputs::from_sources(&src, &lock1, RUSTC));
    let moved = changed(&g0, &g1);
    assert!(moved.contains(&"collect".to_string()), "{moved:?}");
    for id in ids(&g0, "eval") {
        assert!(moved.contains(&id), "{moved:?}");
    }
    let reasons = explain(
        &g0.get("collect").unwrap().preimage,
        &g1.get("collect").unwrap().preimage,
        &gaitlab::config::load(&root().join("experiments/smoke.toml"), &[])
            .unwrap()
            .provenance,
        &[],
    );
    assert!(
        reasons.contains(&format!("dependency rapier3d {old} -> 9.9.9")),
        "{reasons:?}"
    );
    // The plot stage never links the physics engine.
    let base = CodeInputs::from_sources(&src, &lock0, RUSTC);
    let chain = base.graph().path_between("stages/plot.rs", "sim/world.rs");
    assert!(
        !g0.get("plot")
            .unwrap()
            .preimage
            .dependencies
            .contains_key("rapier3d"),
        "plot reaches the simulator through {chain:?}"
    );

    // A new compiler rekeys everything and says so.
    let g2 = graph(
        &[],
        &CodeInputs::from_sources(&src, &lock0, "rustc 9.0.0 (test)"),
    );
    assert_eq!(changed(&g0, &g2).len(), g0.nodes().len());
}

#[test]
fn why_names_a_dependency_version_change_against_the_last_run() {
    let src = sources();
    let lock0 = lock();
    let (old, lock1) = bump(&lock0, "clarabel");
    let g0 = graph(&[], &CodeInputs::from_sources(&src, &lock0, RUSTC));
    let g1 = graph(&[], &CodeInputs::from_sources(&src, &lock1, RUSTC));
    // The last run recorded g0's keys, as the executor does after each stage.
    let tmp = tempfile::tempdir().unwrap();
    let store = gaitlab::engine::Store::new(tmp.path());
    let collect = g0.get("collect").unwrap();
    gaitlab::engine::index::write(
        &store,
        "smoke",
        &gaitlab::engine::index::IndexRecord {
            instance: "collect".to_string(),
            key: collect.key.clone(),
            preimage: collect.preimage.clone(),
        },
    )
    .unwrap();
    let provenance = gaitlab::config::load(&root().join("experiments/smoke.toml"), &[])
        .unwrap()
        .provenance;
    let report = gaitlab::engine::why::why(&g1, &store, "smoke", &provenance, "collect").unwrap();
    assert!(
        report.contains(&format!("dependency clarabel: {old} -> 9.9.9")),
        "{report}"
    );
    // Against its own record, nothing changed.
    let same = gaitlab::engine::why::why(&g0, &store, "smoke", &provenance, "collect").unwrap();
    assert!(same.contains("same key as the last run"), "{same}");
}

/// `src` with a constant appended to `file`: a code edit.
fn edited(src: &BTreeMap<String, String>, file: &str) -> CodeInputs {
    let mut src = src.clone();
    src.get_mut(file)
        .unwrap_or_else(|| panic!("no src/{file}"))
        .push_str("\nconst EDITED: u8 = 1;\n");
    CodeInputs::from_sources(&src, &lock(), RUSTC)
}

#[test]
fn an_edit_to_one_robots_expert_or_backend_leaves_the_other_robots_keys() {
    // smoke: Go2, quadruped MPC. smoke_biped: Bolt, DCM stepper. Both simulate on the native
    // backend by default; smoke_biped with `sim.backend="rapier"` is the rapier variant.
    let src = sources();
    let base = CodeInputs::from_sources(&src, &lock(), RUSTC);
    let on_rapier = vec!["sim.backend=\"rapier\"".to_string()];
    let variants: [(&str, &[String]); 3] = [
        ("smoke.toml", &[]),
        ("smoke_biped.toml", &[]),
        ("smoke_biped.toml", &on_rapier),
    ];
    let simulating = |g: &Graph| {
        let mut s = ids(g, "collect");
        s.extend(ids(g, "eval"));
        s
    };
    // Per edited file: which of the variants above it must rekey (all their simulating
    // stages) and which it must leave alone (every stage).
    for (file, moves) in [
        ("expert/biped/controller.rs", [false, true, true]),
        ("expert/quadruped/controller.rs", [true, false, false]),
        ("sim/rapier_backend.rs", [false, false, true]),
        ("sim/native/mod.rs", [true, true, false]),
    ] {
        let code = edited(&src, file);
        for ((experiment, sets), moves) in variants.iter().zip(moves) {
            let before = graph_of(experiment, sets, &base);
            let moved = changed(&before, &graph_of(experiment, sets, &code));
            if moves {
                for id in simulating(&before) {
                    assert!(
                        moved.contains(&id),
                        "{file}: {experiment} {sets:?} {id} kept its key"
                    );
                }
            } else {
                assert!(
                    moved.is_empty(),
                    "{file} rekeyed {experiment} {sets:?}: {moved:?}"
                );
            }
        }
    }
}

#[test]
fn the_binary_keys_on_the_sources_it_was_built_from() {
    // What the embedded inputs say equals what reading src/ says, so the tests above describe
    // the keys a real run computes.
    let from_disk = CodeInputs::from_sources(&sources(), &lock(), RUSTC);
    let embedded = CodeInputs::embedded();
    for entry in [
        "src/stages/eval.rs",
        "src/stages/collect/mod.rs",
        "src/stages/plot.rs",
    ] {
        let a = from_disk.stage_code(&[entry.to_string()], &[]).unwrap();
        let b = embedded.stage_code(&[entry.to_string()], &[]).unwrap();
        assert_eq!(a.files, b.files, "{entry}");
        assert_eq!(a.dependencies, b.dependencies, "{entry}");
    }
}
