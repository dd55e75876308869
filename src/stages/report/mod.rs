//! The report behind the plot stage: tables, figures and `report.md` from the eval and train
//! stages' outputs. [`render_report`] is the whole stage as a plain function (the `Stage` impl
//! in `stages/plot.rs` only gathers the upstream folders), so it can be tested without an engine.
//!
//! | file | what | docs |
//! |---|---|---|
//! | `episodes_all.{parquet,csv}` | every episode of every eval upstream | docs/report.md |
//! | `summary.{parquet,csv}` | per grid × policy × gait × in/out of distribution | [`summary`] |
//! | `summary_by_policy.{parquet,csv}` | the same pooled over starting gaits | [`summary`] |
//! | `figures/*.{png,svg}` | Fig. 5 polar, Fig. 6 heatmaps, Fig. 7 bars, sweeps, training curves | [`figures`] |
//! | `report.md` | configuration, tables, figures, comparison with the paper | [`markdown`] |

pub mod bootstrap;
pub mod claims;
pub mod dagger_rounds;
pub mod episodes;
pub mod error;
pub mod falls;
pub mod figures;
pub mod lateral;
pub mod markdown;
pub mod params;
pub mod policies;
pub mod summary;
pub mod training;

use std::path::{Path, PathBuf};

use crate::engine::Summary;
use crate::stages::table::Episode;

pub use claims::{check_claims, ClaimCheck, ClaimsReport, OodStats, Verdict};
pub use episodes::load_all_episodes;
pub use error::ReportError;
pub use figures::{FigureFile, FigureKind, Figures};
pub use params::ReportParams;
pub use policies::{PolicyCatalog, PolicyStyle, EXPERT};
pub use summary::{summarize, SummaryRow, ALL_GAITS};
pub use training::{load_training_runs, TrainingRun, CURVE_FILE};

/// File name of the report.
pub const REPORT_FILE: &str = "report.md";

/// What the report is made from: the stage params and the upstream output folders.
#[derive(Debug, Clone)]
pub struct ReportInputs {
    /// The plot stage's params.
    pub params: ReportParams,
    /// Output folders of the eval stage instances (each holds `episodes.parquet`).
    pub eval_dirs: Vec<PathBuf>,
    /// Output folders of the train stage instances (`train.json`, `curve.parquet`).
    pub train_dirs: Vec<PathBuf>,
}

/// Everything [`render_report`] computed, for callers that want more than the files.
#[derive(Debug, Clone)]
pub struct RenderedReport {
    /// Metrics and published files for the engine.
    pub summary: Summary,
    /// The summary rows (per gait).
    pub rows: Vec<SummaryRow>,
    /// The summary rows pooled over gaits.
    pub by_policy: Vec<SummaryRow>,
    /// The figures drawn and the notes on skipped ones.
    pub figures: Figures,
    /// The claims section.
    pub claims: ClaimsReport,
}

/// Writes every table, figure and `report.md` into `out` and returns the stage summary.
pub fn render_report(inputs: &ReportInputs, out: &Path) -> Result<Summary, ReportError> {
    render_report_detailed(inputs, out).map(|r| r.summary)
}

/// [`render_report`], also returning the computed rows, figures and claims.
pub fn render_report_detailed(
    inputs: &ReportInputs,
    out: &Path,
) -> Result<RenderedReport, ReportError> {
    let params = &inputs.params;
    let all_episodes = load_all_episodes(&inputs.eval_dirs)?;
    let all_runs = load_training_runs(&inputs.train_dirs)?;
    let rounds = dagger_rounds::round_rows(&all_episodes, &all_runs);
    // With [dagger], every table, figure and claim is about each policy's last round.
    let episodes = dagger_rounds::latest_round(&all_episodes);
    let runs = dagger_rounds::latest_runs(&all_runs);
    let catalog = PolicyCatalog::new(&params.goals);
    std::fs::create_dir_all(out).map_err(|source| ReportError::Io {
        path: out.to_path_buf(),
        source,
    })?;

    episodes::write_episodes(&all_episodes, &out.join("episodes_all"))?;
    let rows = summarize(&episodes, false);
    let by_policy = summarize(&episodes, true);
    summary::write_summary(&rows, &out.join("summary"))?;
    summary::write_summary(&by_policy, &out.join("summary_by_policy"))?;

    let figures = figures::draw_figures(
        &figures::FigureInputs {
            params,
            catalog: &catalog,
            episodes: &episodes,
            by_policy: &by_policy,
            runs: &runs,
            rounds: &rounds,
        },
        out,
    )?;
    let claims = check_claims(&episodes, &by_policy, &catalog, &params.polar_grids());
    let md = markdown::render_markdown(&markdown::ReportContent {
        params,
        catalog: &catalog,
        summary: &rows,
        figures: &figures,
        claims: &claims,
        runs: &runs,
        falls: &falls::falls(&episodes),
        rounds: &rounds,
        n_episodes: episodes.len(),
    });
    let report = out.join(REPORT_FILE);
    std::fs::write(&report, md).map_err(|source| ReportError::Io {
        path: report,
        source,
    })?;

    let mut summary = Summary::default()
        .metric("episodes", all_episodes.len() as f64)
        .metric(
            "figures",
            figures.figures.iter().map(|f| f.files.len()).sum::<usize>() as f64,
        )
        .publish(REPORT_FILE, REPORT_FILE);
    for table in ["summary.csv", "summary_by_policy.csv", "episodes_all.csv"] {
        summary = summary.publish(table, table);
    }
    for f in &figures.figures {
        for file in &f.files {
            summary = summary.publish(file.clone(), file.clone());
        }
    }
    for (name, value) in pooled_metrics(&episodes) {
        summary = summary.metric(name, value);
    }
    for check in &claims.checks {
        let v = match check.verdict {
            Verdict::Supported => 1.0,
            Verdict::NotSupported => 0.0,
            _ => continue,
        };
        summary = summary.metric(format!("claim{}_{}", check.number, check.grid), v);
    }
    Ok(RenderedReport {
        summary,
        rows,
        by_policy,
        figures,
        claims,
    })
}

/// Per policy over every grid and gait: `survival_{id,ood}_<policy>` (share of episodes that
/// survived) and `error_{id,ood}_<policy>` (mean ε).
fn pooled_metrics(episodes: &[Episode]) -> Vec<(String, f64)> {
    let pooled: Vec<Episode> = episodes
        .iter()
        .map(|e| Episode {
            grid: String::new(),
            ..e.clone()
        })
        .collect();
    summarize(&pooled, true)
        .into_iter()
        .flat_map(|r| {
            let dist = if r.in_distribution { "id" } else { "ood" };
            [
                (format!("survival_{dist}_{}", r.policy), r.survival_rate),
                (format!("error_{dist}_{}", r.policy), r.error_mean),
            ]
        })
        .filter(|(_, v)| v.is_finite())
        .collect()
}
