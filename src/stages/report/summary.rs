//! Summary statistics per (grid, policy, gait, in/out of distribution): survival rate, T_surv and
//! ε with 95 % intervals over episodes and seeds (see [`super::bootstrap`]).

use std::collections::BTreeMap;
use std::path::Path;

use super::bootstrap::{mean, mean_intervals, median};
use super::error::ReportError;
use crate::stages::table::{Episode, Table, Values};

/// The `gait` value of rows pooled over all gaits.
pub const ALL_GAITS: &str = "all";

/// One row of `summary.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    /// Eval grid.
    pub grid: String,
    /// Policy (goal name or `"expert"`).
    pub policy: String,
    /// Gait at the episode start, or [`ALL_GAITS`].
    pub gait: String,
    /// Command inside the training range.
    pub in_distribution: bool,
    /// Episodes in the group.
    pub n_episodes: u32,
    /// Distinct seeds in the group.
    pub n_seeds: u32,
    /// Share of episodes that lasted T_max, in [0, 1].
    pub survival_rate: f64,
    /// 95 % interval of the survival rate, low end.
    pub survival_lo: f64,
    /// 95 % interval of the survival rate, high end.
    pub survival_hi: f64,
    /// Mean T_surv, s.
    pub t_surv_mean: f64,
    /// Median T_surv, s.
    pub t_surv_median: f64,
    /// 95 % interval of the mean T_surv, low end.
    pub t_surv_lo: f64,
    /// 95 % interval of the mean T_surv, high end.
    pub t_surv_hi: f64,
    /// Mean T_max, s.
    pub t_max: f64,
    /// Mean scaled error ε (finite values only).
    pub error_mean: f64,
    /// Median ε.
    pub error_median: f64,
    /// 95 % interval of the mean ε, low end.
    pub error_lo: f64,
    /// 95 % interval of the mean ε, high end.
    pub error_hi: f64,
}

type GroupKey = (String, String, String, bool);

/// One row per (grid, policy, gait, in_distribution), sorted by that key. With `pool_gaits`
/// the gait is [`ALL_GAITS`] and each row covers every starting gait (Fig. 7, the claims).
pub fn summarize(episodes: &[Episode], pool_gaits: bool) -> Vec<SummaryRow> {
    let mut groups: BTreeMap<GroupKey, Vec<&Episode>> = BTreeMap::new();
    for e in episodes {
        let gait = if pool_gaits { ALL_GAITS } else { &e.gait };
        groups
            .entry((
                e.grid.clone(),
                e.policy.clone(),
                gait.to_string(),
                e.in_distribution,
            ))
            .or_default()
            .push(e);
    }
    groups
        .into_iter()
        .map(|(key, eps)| summary_row(key, &eps))
        .collect()
}

fn summary_row((grid, policy, gait, in_distribution): GroupKey, eps: &[&Episode]) -> SummaryRow {
    let mut by_seed: BTreeMap<u64, Vec<[f64; 3]>> = BTreeMap::new();
    for e in eps {
        let survived = if e.survived() { 1.0 } else { 0.0 };
        by_seed
            .entry(e.seed)
            .or_default()
            .push([survived, e.t_surv, e.scaled_error]);
    }
    let name = format!("{grid}\u{1f}{policy}\u{1f}{gait}\u{1f}{in_distribution}");
    let clusters: Vec<Vec<[f64; 3]>> = by_seed.values().cloned().collect();
    let [surv, tsurv, err] = mean_intervals(&clusters, &name);
    let n = eps.len();
    SummaryRow {
        n_episodes: n as u32,
        n_seeds: by_seed.len() as u32,
        survival_rate: eps.iter().filter(|e| e.survived()).count() as f64 / n as f64,
        survival_lo: surv.0,
        survival_hi: surv.1,
        t_surv_mean: mean(eps.iter().map(|e| e.t_surv)),
        t_surv_median: median(eps.iter().map(|e| e.t_surv)),
        t_surv_lo: tsurv.0,
        t_surv_hi: tsurv.1,
        t_max: mean(eps.iter().map(|e| e.t_max)),
        error_mean: mean(eps.iter().map(|e| e.scaled_error)),
        error_median: median(eps.iter().map(|e| e.scaled_error)),
        error_lo: err.0,
        error_hi: err.1,
        grid,
        policy,
        gait,
        in_distribution,
    }
}

/// The summary as a table (columns in [`SummaryRow`] field order).
pub fn summary_table(rows: &[SummaryRow]) -> Table {
    let s =
        |f: fn(&SummaryRow) -> &str| Values::Str(rows.iter().map(|r| f(r).to_string()).collect());
    let f = |f: fn(&SummaryRow) -> f64| Values::F64(rows.iter().map(f).collect());
    let u = |f: fn(&SummaryRow) -> u32| Values::U32(rows.iter().map(f).collect());
    Table::new()
        .column("grid", s(|r| &r.grid))
        .column("policy", s(|r| &r.policy))
        .column("gait", s(|r| &r.gait))
        .column(
            "in_distribution",
            Values::Bool(rows.iter().map(|r| r.in_distribution).collect()),
        )
        .column("n_episodes", u(|r| r.n_episodes))
        .column("n_seeds", u(|r| r.n_seeds))
        .column("survival_rate", f(|r| r.survival_rate))
        .column("survival_lo", f(|r| r.survival_lo))
        .column("survival_hi", f(|r| r.survival_hi))
        .column("t_surv_mean", f(|r| r.t_surv_mean))
        .column("t_surv_median", f(|r| r.t_surv_median))
        .column("t_surv_lo", f(|r| r.t_surv_lo))
        .column("t_surv_hi", f(|r| r.t_surv_hi))
        .column("t_max", f(|r| r.t_max))
        .column("error_mean", f(|r| r.error_mean))
        .column("error_median", f(|r| r.error_median))
        .column("error_lo", f(|r| r.error_lo))
        .column("error_hi", f(|r| r.error_hi))
}

/// Writes `stem.parquet` and `stem.csv`.
pub fn write_summary(rows: &[SummaryRow], stem: &Path) -> Result<(), ReportError> {
    Ok(summary_table(rows).write(stem)?)
}
