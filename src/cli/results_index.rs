//! `results/index.md`: one page linking every experiment view's report, its verdicts on the
//! paper's claims and its figures. Rewritten from the views after every `run`, so that a run of
//! several experiments (the whole paper) ends with one place to start reading. Each entry says
//! whether its view is what today's code and config compute (`view_freshness`).

use std::fs;
use std::path::{Path, PathBuf};

use crate::engine::{EngineError, Pipeline, Store};

use super::view_freshness::freshness;

/// File name of the index inside the results folder.
pub const INDEX_FILE: &str = "index.md";

/// One view with a report, as the index lists it.
#[derive(Debug, Clone, PartialEq)]
struct Entry {
    name: String,
    description: String,
    /// The view's freshness line (`view_freshness::Freshness::line`).
    freshness: String,
    verdicts: Vec<String>,
    figures: Vec<String>,
}

/// Rewrites `<root>/index.md` from the views under `root`, each re-planned through `pipeline`
/// to tell whether it is current, and returns its path.
pub fn write_index(root: &Path, pipeline: &Pipeline) -> Result<PathBuf, EngineError> {
    let store = Store::new(root);
    let mut entries = Vec::new();
    let dirs = fs::read_dir(root).map_err(EngineError::io("reading the results folder", root))?;
    for d in dirs.flatten() {
        let name = d.file_name().to_string_lossy().into_owned();
        // `cache` and the engine's half-written views are not experiments.
        if name == "cache" || name.starts_with('.') {
            continue;
        }
        let report = d.path().join("report.md");
        let Ok(text) = fs::read_to_string(&report) else {
            continue;
        };
        let mut e = entry(&name, &text);
        e.freshness = freshness(&d.path(), &store, pipeline).line();
        entries.push(e);
    }
    entries.sort_by(|a, b| a.name.cmp(&b.name));
    let path = root.join(INDEX_FILE);
    let tmp = root.join(format!(".{INDEX_FILE}~{}", std::process::id()));
    fs::write(&tmp, render(&entries)).map_err(EngineError::io("writing the index", &tmp))?;
    fs::rename(&tmp, &path).map_err(EngineError::io("writing the index", &path))?;
    Ok(path)
}

/// What the index shows of one report (the layout of docs/report.md).
fn entry(name: &str, report: &str) -> Entry {
    let description = report
        .lines()
        .map(str::trim)
        .skip_while(|l| !l.starts_with("# "))
        .skip(1)
        .find(|l| !l.is_empty())
        .filter(|l| !l.starts_with('#'))
        .unwrap_or_default()
        .to_string();
    let verdicts = report
        .lines()
        .filter_map(|l| l.strip_prefix("- **Claim "))
        .map(|l| {
            // "1** — <claim>. **tied** on grid `g`: <why>" → "Claim 1 — <claim>. **tied** on grid `g`"
            let head = l.split_once(": ").map_or(l, |(h, _)| h);
            format!("Claim {}", head.replacen("**", "", 1))
        })
        .collect();
    let figures = report
        .lines()
        .filter_map(|l| l.trim().strip_prefix("!["))
        .filter_map(|l| l.split_once("](").map(|(_, rest)| rest))
        .filter_map(|rest| rest.strip_suffix(')'))
        .map(str::to_string)
        .collect();
    Entry {
        name: name.to_string(),
        description,
        freshness: String::new(),
        verdicts,
        figures,
    }
}

fn render(entries: &[Entry]) -> String {
    let mut md = String::from(
        "# gaitlab results\n\nEvery experiment view in this folder that has a report, with its \
         verdicts on the paper's claims and its figures. Rewritten after each `gaitlab run` from \
         the views, which come from the cache; each says whether today's code and config still \
         compute it (a view stays as it is until its experiment runs again).\n",
    );
    if entries.is_empty() {
        md.push_str("\nNo experiment has a report here yet.\n");
    }
    for e in entries {
        md.push_str(&format!("\n## [{0}]({0}/report.md)\n\n", e.name));
        if !e.description.is_empty() {
            md.push_str(&format!("{}\n\n", e.description));
        }
        if !e.freshness.is_empty() {
            md.push_str(&format!("{}\n\n", e.freshness));
        }
        for v in &e.verdicts {
            md.push_str(&format!("- {v}\n"));
        }
        if !e.verdicts.is_empty() {
            md.push('\n');
        }
        if !e.figures.is_empty() {
            let links: Vec<String> = e
                .figures
                .iter()
                .map(|f| {
                    let file = f.rsplit('/').next().unwrap_or(f);
                    format!("[{file}]({}/{f})", e.name)
                })
                .collect();
            md.push_str(&format!("Figures: {}\n", links.join(" · ")));
        }
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    const REPORT: &str = "# Experiment `demo`\n\nGo2 demo\n\n## Configuration\n\n\
        ![Grid g: heatmaps (Fig. 6)](figures/heatmap_g_trot.png)\n\n\
        - **Claim 1** — Con. keeps the largest survival region out of distribution. **tied** on \
        grid `g`: Con. and Con.+Gait are tied.\n";

    #[test]
    fn an_entry_has_the_description_verdicts_and_figures_of_its_report() {
        let e = entry("demo", REPORT);
        assert_eq!(e.description, "Go2 demo");
        assert_eq!(
            e.verdicts,
            ["Claim 1 — Con. keeps the largest survival region out of distribution. **tied** on grid `g`"]
        );
        assert_eq!(e.figures, ["figures/heatmap_g_trot.png"]);
        let md = render(&[e]);
        assert!(md.contains("## [demo](demo/report.md)"), "{md}");
        assert!(
            md.contains("[heatmap_g_trot.png](demo/figures/heatmap_g_trot.png)"),
            "{md}"
        );
    }

    #[test]
    fn a_report_without_a_description_gets_none() {
        let e = entry("x", "# Experiment `x`\n\n## Configuration\n");
        assert_eq!(e.description, "");
        assert!(e.verdicts.is_empty() && e.figures.is_empty());
    }
}
