//! Malformed configurations: each error names the file (or --set argument) and the line, shows
//! the offending source line, and nothing panics.

use std::path::{Path, PathBuf};

use gaitlab::config::{load, ConfigError};
use gaitlab::policy::KeepWeights;

struct Case {
    dir: tempfile::TempDir,
}

impl Case {
    fn new() -> Self {
        Self {
            dir: tempfile::tempdir().unwrap(),
        }
    }
    fn file(&self, name: &str, text: &str) -> PathBuf {
        let p = self.dir.path().join(name);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).unwrap();
        }
        std::fs::write(&p, text).unwrap();
        p
    }
    fn error(&self, path: &Path, sets: &[&str]) -> (ConfigError, String) {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let result = std::panic::catch_unwind(|| load(path, &sets));
        let result = result.unwrap_or_else(|_| panic!("loading {} panicked", path.display()));
        let err = result
            .err()
            .unwrap_or_else(|| panic!("{} resolved but should not", path.display()));
        let text = err.to_string();
        (err, text)
    }
}

/// Asserts the message points at `file:line:` and shows `source` as the offending line.
fn assert_points_at(text: &str, file: &str, line: usize, source: &str) {
    let want = format!("{file}:{line}:");
    assert!(text.contains(&want), "expected `{want}` in:\n{text}");
    assert!(
        text.contains(&format!(" {line} | {source}")),
        "expected source line `{source}` in:\n{text}"
    );
}

const HEAD: &str = "[experiment]\nname = \"e\"\n";

#[test]
fn syntax_error() {
    let c = Case::new();
    let f = c.file(
        "a.toml",
        "[experiment]\nname = \"e\"\n[network\nhidden = [1]\n",
    );
    let (_, t) = c.error(&f, &[]);
    assert!(t.contains("TOML syntax error"), "{t}");
    assert_points_at(&t, "a.toml", 3, "[network");
}

#[test]
fn duplicate_key_is_a_syntax_error_with_its_line() {
    let c = Case::new();
    let f = c.file("a.toml", &format!("{HEAD}[train]\nlr = 0.1\nlr = 0.2\n"));
    let (_, t) = c.error(&f, &[]);
    assert!(t.contains("a.toml:5:"), "{t}");
}

#[test]
fn unknown_section_suggests_closest() {
    let c = Case::new();
    let f = c.file("a.toml", &format!("{HEAD}[netwrk]\nhidden = [1]\n"));
    let (_, t) = c.error(&f, &[]);
    assert!(t.contains("unknown key `netwrk`"), "{t}");
    assert!(t.contains("did you mean `network`?"), "{t}");
    assert_points_at(&t, "a.toml", 3, "[netwrk]");
}

#[test]
fn unknown_nested_key_suggests_closest() {
    let c = Case::new();
    let f = c.file("a.toml", &format!("{HEAD}\n[network]\nhiden = [1, 2]\n"));
    let (e, t) = c.error(&f, &[]);
    assert!(t.contains("unknown key `network.hiden`"), "{t}");
    assert!(t.contains("did you mean `hidden`?"), "{t}");
    assert_eq!(e.diagnostics[0].key.as_deref(), Some("network.hiden"));
    assert_points_at(&t, "a.toml", 5, "hiden = [1, 2]");
    assert!(t.contains("^^^^^"), "underlines the key:\n{t}");
}

#[test]
fn wrong_type_says_expected_and_found() {
    let c = Case::new();
    let f = c.file("a.toml", &format!("{HEAD}[train]\nlr = \"fast\"\n"));
    let (_, t) = c.error(&f, &[]);
    assert!(t.contains("wrong type for `train.lr`"), "{t}");
    assert!(
        t.contains("expected f64") && t.contains("found string"),
        "{t}"
    );
    assert_points_at(&t, "a.toml", 4, "lr = \"fast\"");
}

#[test]
fn wrong_array_length() {
    let c = Case::new();
    let f = c.file("a.toml", &format!("{HEAD}[rollout]\nvx = [0.1]\n"));
    let (_, t) = c.error(&f, &[]);
    assert!(t.contains("`rollout.vx`"), "{t}");
    assert_points_at(&t, "a.toml", 4, "vx = [0.1]");
}

#[test]
fn missing_required_key() {
    let c = Case::new();
    let f = c.file("a.toml", "[experiment]\nseeds = [1]\n");
    let (_, t) = c.error(&f, &[]);
    assert!(t.contains("missing key `experiment.name`"), "{t}");
    assert_points_at(&t, "a.toml", 1, "[experiment]");
}

#[test]
fn missing_extends_target_points_at_the_entry() {
    let c = Case::new();
    let f = c.file(
        "sub/a.toml",
        &format!("extends = [\n  \"nope.toml\",\n]\n{HEAD}"),
    );
    let (_, t) = c.error(&f, &[]);
    assert!(t.contains("`extends` target `nope.toml` not found"), "{t}");
    assert!(
        t.contains("sub/nope.toml"),
        "resolved relative to the declaring file: {t}"
    );
    assert_points_at(&t, "a.toml", 2, "  \"nope.toml\",");
}

#[test]
fn extends_cycle_reports_the_chain() {
    let c = Case::new();
    c.file("b.toml", "extends = [\"a.toml\"]\n");
    let f = c.file("a.toml", &format!("extends = [\"b.toml\"]\n{HEAD}"));
    let (_, t) = c.error(&f, &[]);
    assert!(t.contains("`extends` cycle"), "{t}");
    assert!(
        t.contains("a.toml -> ") && t.contains("b.toml -> ") && t.matches("a.toml").count() >= 3,
        "{t}"
    );
    assert_points_at(&t, "b.toml", 1, "extends = [\"a.toml\"]");
}

#[test]
fn extends_of_wrong_type() {
    let c = Case::new();
    let f = c.file("a.toml", &format!("extends = [1]\n{HEAD}"));
    let (_, t) = c.error(&f, &[]);
    assert!(t.contains("wrong type in `extends`"), "{t}");
    assert_points_at(&t, "a.toml", 1, "extends = [1]");
}

#[test]
fn error_in_parent_names_the_parent_file() {
    let c = Case::new();
    c.file(
        "base.toml",
        "[experiment]\nname = \"e\"\n\n[train]\nepochs = -3\n",
    );
    let f = c.file(
        "child.toml",
        "extends = [\"base.toml\"]\n[network]\nhidden = [8]\n",
    );
    let (_, t) = c.error(&f, &[]);
    assert!(t.contains("`train.epochs`"), "{t}");
    assert_points_at(&t, "base.toml", 5, "epochs = -3");
}

#[test]
fn bad_set_syntax() {
    let c = Case::new();
    let f = c.file("a.toml", HEAD);
    let (_, t) = c.error(&f, &["network.hidden=[512,"]);
    assert!(t.contains("bad --set `network.hidden=[512,`"), "{t}");
    assert!(t.contains("--> --set network.hidden=[512,"), "{t}");
    let (_, t) = c.error(&f, &["network.hidden"]);
    assert!(t.contains("expected KEY=VALUE"), "{t}");
}

#[test]
fn set_of_unknown_key_names_the_argument() {
    let c = Case::new();
    let f = c.file("a.toml", HEAD);
    let (_, t) = c.error(&f, &["network.hiden=[1]"]);
    assert!(t.contains("unknown key `network.hiden`"), "{t}");
    assert!(t.contains("did you mean `hidden`?"), "{t}");
    assert!(t.contains("--> --set network.hiden=[1]"), "{t}");
}

#[test]
fn set_of_wrong_type_names_the_argument() {
    let c = Case::new();
    let f = c.file("a.toml", HEAD);
    let (_, t) = c.error(&f, &["train.epochs=many"]);
    assert!(t.contains("wrong type for `train.epochs`"), "{t}");
    assert!(t.contains("--set train.epochs=many"), "{t}");
}

#[test]
fn out_of_range_probability_and_fraction() {
    let c = Case::new();
    let f = c.file(
        "a.toml",
        &format!("{HEAD}[train]\nval_fraction = 1.5\n[rollout.pushes]\nprobability = 2.0\n"),
    );
    let (e, t) = c.error(&f, &[]);
    assert_eq!(e.diagnostics.len(), 2, "both problems reported:\n{t}");
    assert!(
        t.contains("invalid value for `train.val_fraction`") && t.contains("found 1.5"),
        "{t}"
    );
    assert_points_at(&t, "a.toml", 4, "val_fraction = 1.5");
    assert_points_at(&t, "a.toml", 6, "probability = 2.0");
}

#[test]
fn inverted_range() {
    let c = Case::new();
    let f = c.file(
        "a.toml",
        &format!("{HEAD}[rollout]\nduration = [3.0, 1.0]\n"),
    );
    let (_, t) = c.error(&f, &[]);
    assert!(
        t.contains("`rollout.duration`") && t.contains("lo <= hi"),
        "{t}"
    );
    assert_points_at(&t, "a.toml", 4, "duration = [3.0, 1.0]");
}

#[test]
fn eval_step_must_be_positive() {
    let c = Case::new();
    let f = c.file("a.toml", &format!("{HEAD}\n[[eval]]\nname = \"g\"\n\n[[eval]]\nname = \"h\"\nvx = {{ from = 0.0, to = 1.0, step = 0.0 }}\n"));
    let (e, t) = c.error(&f, &[]);
    assert_eq!(
        e.diagnostics[0].key.as_deref(),
        Some("eval.1.vx.step"),
        "{t}"
    );
    assert_points_at(&t, "a.toml", 9, "vx = { from = 0.0, to = 1.0, step = 0.0 }");
}

#[test]
fn unknown_key_inside_an_eval_grid() {
    let c = Case::new();
    let f = c.file(
        "a.toml",
        &format!("{HEAD}[[eval]]\nname = \"g\"\nduraton_s = 3\n"),
    );
    let (_, t) = c.error(&f, &[]);
    assert!(
        t.contains("unknown key `eval.0.duraton_s`") && t.contains("did you mean `duration_s`?"),
        "{t}"
    );
    assert_points_at(&t, "a.toml", 5, "duraton_s = 3");
}

#[test]
fn duplicate_eval_names() {
    let c = Case::new();
    let f = c.file(
        "a.toml",
        &format!("{HEAD}[[eval]]\nname = \"g\"\n[[eval]]\nname = \"g\"\n"),
    );
    let (_, t) = c.error(&f, &[]);
    assert!(t.contains("`eval.1.name`") && t.contains("unique"), "{t}");
    assert_points_at(&t, "a.toml", 6, "name = \"g\"");
}

#[test]
fn unknown_goal_preset_suggests() {
    let c = Case::new();
    let f = c.file("a.toml", &format!("{HEAD}[goals]\nmine = \"vel_giat\"\n"));
    let (_, t) = c.error(&f, &[]);
    assert!(
        t.contains("`goals.mine`") && t.contains("did you mean `vel_gait`?"),
        "{t}"
    );
    assert_points_at(&t, "a.toml", 4, "mine = \"vel_giat\"");
}

#[test]
fn unknown_goal_block_suggests() {
    let c = Case::new();
    let f = c.file(
        "a.toml",
        &format!("{HEAD}[goals.mine]\nblocks = [\"contact\", \"velocty\"]\n"),
    );
    let (_, t) = c.error(&f, &[]);
    assert!(t.contains("did you mean `velocity`?"), "{t}");
    assert!(t.contains("a.toml:4:"), "{t}");
}

#[test]
fn unknown_enum_value_suggests() {
    let c = Case::new();
    let f = c.file(
        "a.toml",
        &format!("{HEAD}[expert]\nkind = \"quadruped_mcp\"\n"),
    );
    let (_, t) = c.error(&f, &[]);
    assert!(
        t.contains("invalid value for `expert.kind`")
            && t.contains("did you mean `quadruped_mpc`?"),
        "{t}"
    );
    assert_points_at(&t, "a.toml", 4, "kind = \"quadruped_mcp\"");
}

#[test]
fn missing_experiment_file() {
    let c = Case::new();
    let (_, t) = c.error(&c.dir.path().join("nope.toml"), &[]);
    assert!(t.contains("nope.toml") && t.contains("not found"), "{t}");
}

#[test]
fn goal_names_must_be_identifiers() {
    let c = Case::new();
    let f = c.file("a.toml", &format!("{HEAD}[goals]\n\"a.b\" = \"con\"\n"));
    let (_, t) = c.error(&f, &[]);
    // A dotted name cannot be followed key by key; the error points at its table.
    assert!(t.contains("goal name") && t.contains("a.toml:3:"), "{t}");
}

#[test]
fn non_ascii_source_and_bad_utf8_do_not_panic() {
    let c = Case::new();
    let f = c.file(
        "a.toml",
        "[experiment]\nname = \"é\"\ndescription = \"très\" ü\n",
    );
    let (_, t) = c.error(&f, &[]);
    assert!(t.contains("a.toml:3:"), "{t}");
    let p = c.dir.path().join("b.toml");
    std::fs::write(&p, [0x5b, 0xff, 0xfe, 0x5d]).unwrap();
    let (_, t) = c.error(&p, &[]);
    assert!(t.contains("b.toml"), "{t}");
}

#[test]
fn grid_too_large_is_rejected_before_expansion() {
    let c = Case::new();
    let f = c.file(
        "a.toml",
        &format!("{HEAD}[[eval]]\nname = \"g\"\nvy = {{ from = 0.0, to = 1e9, step = 1e-9 }}\n"),
    );
    let (e, t) = c.error(&f, &[]);
    assert_eq!(
        e.diagnostics[0].key.as_deref(),
        Some("eval.0.vy.step"),
        "{t}"
    );
    assert!(t.contains("a.toml:5:"), "{t}");
}

#[test]
fn a_polar_grid_rejects_vx_and_vy_beside_speed_and_direction() {
    let c = Case::new();
    let f = c.file(
        "a.toml",
        &format!(
            "{HEAD}\n[[eval]]\nname = \"polar\"\nspeed = 0.5\ndirection_deg = {{ from = 0, to = 350, step = 10 }}\nvy = [0.0, 0.1]\n"
        ),
    );
    let (e, t) = c.error(&f, &[]);
    assert_eq!(e.diagnostics.len(), 1, "{t}");
    assert_eq!(e.diagnostics[0].key.as_deref(), Some("eval.0.vy"), "{t}");
    assert!(
        t.contains("`vx`/`vy` or `speed`/`direction_deg`") && t.contains("not both"),
        "{t}"
    );
    assert_points_at(&t, "a.toml", 8, "vy = [0.0, 0.1]");
}

#[test]
fn a_direction_axis_needs_a_speed_and_a_speed_needs_directions() {
    let c = Case::new();
    let f = c.file(
        "a.toml",
        &format!("{HEAD}\n[[eval]]\nname = \"p\"\ndirection_deg = [0, 90]\n\n[[eval]]\nname = \"q\"\nspeed = [0.5]\n"),
    );
    let (e, t) = c.error(&f, &[]);
    let keys: Vec<_> = e.diagnostics.iter().map(|d| d.key.clone()).collect();
    assert_eq!(
        keys,
        vec![
            Some("eval.0.direction_deg".to_string()),
            Some("eval.1.speed".to_string())
        ],
        "{t}"
    );
    assert!(t.contains("`direction_deg` without `speed`"), "{t}");
    assert!(t.contains("`speed` without `direction_deg`"), "{t}");
    assert_points_at(&t, "a.toml", 6, "direction_deg = [0, 90]");
    assert_points_at(&t, "a.toml", 10, "speed = [0.5]");
}

#[test]
fn polar_axes_are_checked_like_sweeps_and_speeds_are_not_negative() {
    let c = Case::new();
    let f = c.file(
        "a.toml",
        &format!("{HEAD}\n[[eval]]\nname = \"p\"\nspeed = -0.5\ndirection_deg = {{ from = 0, to = 350, step = 0 }}\n"),
    );
    let (e, t) = c.error(&f, &[]);
    let keys: Vec<_> = e.diagnostics.iter().filter_map(|d| d.key.clone()).collect();
    assert!(
        keys.contains(&"eval.0.direction_deg.step".to_string()),
        "{t}"
    );
    assert!(keys.contains(&"eval.0.speed".to_string()), "{t}");
    assert_points_at(&t, "a.toml", 6, "speed = -0.5");
}

#[test]
fn a_polar_grid_resolves_without_cartesian_axes_and_cartesian_grids_keep_theirs() {
    let c = Case::new();
    let f = c.file(
        "a.toml",
        &format!("{HEAD}\n[[eval]]\nname = \"p\"\nspeed = 0.5\ndirection_deg = {{ from = 0, to = 350, step = 10 }}\n\n[[eval]]\nname = \"line\"\nvx = [0.0, 0.5]\n"),
    );
    let r = load(&f, &[]).unwrap_or_else(|e| panic!("{e}"));
    let polar = &r.value["eval"][0];
    assert!(
        polar.get("vx").is_none() && polar.get("vy").is_none(),
        "{polar}"
    );
    assert_eq!(polar["speed"], serde_json::json!([0.5]));
    // The omitted vy of a cartesian grid is its documented default, as before polar grids.
    let line = &r.value["eval"][1];
    assert_eq!(line["vy"], serde_json::json!([0.0]), "{line}");
    assert!(line.get("speed").is_none() && line.get("direction_deg").is_none());
    assert!(r.config.eval[0].is_polar() && !r.config.eval[1].is_polar());
}

#[test]
fn unknown_physics_backend_names_the_choices() {
    let c = Case::new();
    let f = c.file("a.toml", &format!("{HEAD}[sim]\nbackend = \"mujoco\"\n"));
    let (_, t) = c.error(&f, &[]);
    assert_points_at(&t, "a.toml", 4, "backend = \"mujoco\"");
    assert!(t.contains("rapier") && t.contains("native"), "{t}");
}

#[test]
fn keep_weights_takes_a_choice_or_an_ema_decay_and_names_bad_ones() {
    let c = Case::new();
    for (text, keep) in [
        ("\"last\"", KeepWeights::Last),
        ("\"best_validation\"", KeepWeights::BestValidation),
        ("{ ema = 0.999 }", KeepWeights::Ema(0.999)),
    ] {
        let f = c.file(
            "ok.toml",
            &format!("{HEAD}[train]\nkeep_weights = {text}\n"),
        );
        let r = load(&f, &[]).unwrap();
        assert_eq!(r.config.train.keep_weights, keep, "{text}");
    }
    // Bad values and near misses point at the line and name what is accepted.
    for (name, text, needles) in [
        (
            "a.toml",
            "{ ema = 1.5 }",
            &["invalid value for `train.keep_weights`", "found 1.5"][..],
        ),
        ("b.toml", "\"best\"", &["best_validation"]),
        ("f.toml", "\"ema\"", &["keep_weights = { ema = 0.999 }"]),
        (
            "g.toml",
            "{ ema = 0.9, decay = 0.1 }",
            &["unexpected key `decay`"],
        ),
        ("h.toml", "{ best = 0.9 }", &["unexpected key `best`"]),
        ("i.toml", "{}", &["an empty table"]),
    ] {
        let f = c.file(name, &format!("{HEAD}[train]\nkeep_weights = {text}\n"));
        let (_, t) = c.error(&f, &[]);
        assert!(t.contains("`train.keep_weights`"), "{text}:\n{t}");
        for needle in needles {
            assert!(t.contains(needle), "{text}: no `{needle}` in\n{t}");
        }
        assert_points_at(&t, name, 4, &format!("keep_weights = {text}"));
    }

    let f = c.file(
        "c.toml",
        &format!("{HEAD}[train]\nval_fraction = 0.0\nkeep_weights = \"best_validation\"\n"),
    );
    let (_, t) = c.error(&f, &[]);
    assert!(
        t.contains("val_fraction > 0") && t.contains("found val_fraction = 0"),
        "{t}"
    );
    assert_points_at(&t, "c.toml", 5, "keep_weights = \"best_validation\"");

    // `--set` replaces either form with the other.
    let ema = c.file(
        "d.toml",
        &format!("{HEAD}[train]\nkeep_weights = {{ ema = 0.99 }}\n"),
    );
    let best = c.file(
        "e.toml",
        &format!("{HEAD}[train]\nkeep_weights = \"best_validation\"\n"),
    );
    for (base, set, keep) in [
        (
            &ema,
            "train.keep_weights=best_validation",
            KeepWeights::BestValidation,
        ),
        (&ema, "train.keep_weights=last", KeepWeights::Last),
        (
            &best,
            "train.keep_weights={ema=0.999}",
            KeepWeights::Ema(0.999),
        ),
        (&ema, "train.keep_weights.ema=0.9", KeepWeights::Ema(0.9)),
    ] {
        let r = load(base, &[set.to_string()]).unwrap_or_else(|e| panic!("{set}: {e}"));
        assert_eq!(r.config.train.keep_weights, keep, "{set}");
    }
    let (_, t) = c.error(&best, &["train.keep_weights={ema=2.0}"]);
    assert!(
        t.contains("`train.keep_weights`") && t.contains("--set"),
        "{t}"
    );
}
