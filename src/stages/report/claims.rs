//! The paper's out-of-distribution claims, checked against this run's numbers:
//! (1) Con. keeps the largest survival region out of distribution;
//! (2) Vel.+Gait+Con. is the worst out of distribution (both on cartesian grids, Fig. 6);
//! (3) Con. tracks the commanded lateral velocity best and (4) Vel.+Gait worst (on polar grids,
//! Fig. 5: the smallest / largest mean |v̄_y − v_y,cmd| of [`super::lateral`]).
//!
//! The survival region of a policy on a grid is the share of its out-of-distribution cells
//! (gait × vx × vy) in which at least half of the episodes (over seeds and repeats) survived
//! T_max; it is what the T_surv rows of Fig. 6 show. Only learned policies are ranked (the
//! expert is the reference). Every verdict compares 95 % intervals (bootstrap over training
//! seeds, then episodes): claims 1–2 on the OOD episode survival rate, claims 3–4 on the mean
//! lateral error; overlapping intervals are "tied", whatever the point values say. The
//! survival region by cells is reported beside claims 1–2.

use std::collections::{BTreeMap, BTreeSet};

use crate::goal::GoalBlock;

use super::lateral::{lateral_stats, LateralStats};
use super::policies::{PolicyCatalog, CONTACT, EXPERT};
use super::summary::SummaryRow;
use crate::stages::table::Episode;

/// A cell counts as survived when at least this share of its episodes survived.
pub const CELL_SURVIVAL_THRESHOLD: f64 = 0.5;

/// Outcome of checking one claim on one grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The numbers agree with the claim.
    Supported,
    /// The numbers contradict the claim.
    NotSupported,
    /// The policy shares the extreme value with another policy.
    Tied,
    /// The run lacks what the claim needs (the policy, OOD episodes, a second policy).
    NotTestable,
}

impl Verdict {
    /// Text for the report.
    pub fn text(self) -> &'static str {
        match self {
            Verdict::Supported => "supported",
            Verdict::NotSupported => "not supported",
            Verdict::Tied => "tied",
            Verdict::NotTestable => "not testable",
        }
    }
}

/// Out-of-distribution numbers of one policy on one grid.
#[derive(Debug, Clone, PartialEq)]
pub struct OodStats {
    /// Policy name.
    pub policy: String,
    /// Display label.
    pub label: String,
    /// OOD cells whose episodes mostly survived.
    pub cells_survived: usize,
    /// OOD cells evaluated.
    pub cells: usize,
    /// `cells_survived / cells`.
    pub region: f64,
    /// OOD episodes.
    pub episodes: u32,
    /// Share of OOD episodes that survived.
    pub survival_rate: f64,
    /// 95 % interval of `survival_rate`.
    pub survival_interval: (f64, f64),
    /// Mean OOD scaled error ε.
    pub error_mean: f64,
}

/// One claim checked on one grid.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimCheck {
    /// 1 to 4.
    pub number: u32,
    /// The paper's statement.
    pub statement: &'static str,
    /// Grid the numbers come from.
    pub grid: String,
    /// Outcome.
    pub verdict: Verdict,
    /// The numbers behind the verdict, in words.
    pub explanation: String,
}

/// The claims section: per cartesian grid with OOD episodes the OOD table and claims 1–2, per
/// polar grid the lateral-tracking table and claims 3–4.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ClaimsReport {
    /// Grid name -> OOD numbers of every learned policy, best region first.
    pub ood: BTreeMap<String, Vec<OodStats>>,
    /// Polar grid name -> tracking numbers, expert first, then smallest lateral error first.
    pub lateral: BTreeMap<String, Vec<LateralStats>>,
    /// The checks, grid by grid.
    pub checks: Vec<ClaimCheck>,
}

const CLAIM_1: &str = "Con. keeps the largest survival region out of distribution.";
const CLAIM_2: &str = "Vel.+Gait+Con. is the worst out of distribution.";
const CLAIM_3: &str = "Con. tracks the commanded lateral velocity most closely.";
const CLAIM_4: &str = "Vel.+Gait cannot track the lateral velocities it never saw (the worst).";

/// Per grid and learned policy: OOD region and episode survival.
pub fn ood_stats(
    episodes: &[Episode],
    by_policy: &[SummaryRow],
    catalog: &PolicyCatalog,
) -> BTreeMap<String, Vec<OodStats>> {
    // (grid, policy) -> cell -> (survived, total)
    type Cells = BTreeMap<(String, i64, i64), (usize, usize)>;
    let mut cells: BTreeMap<(String, String), Cells> = BTreeMap::new();
    for e in episodes
        .iter()
        .filter(|e| !e.in_distribution && e.policy != EXPERT)
    {
        // Micro-m/s keys: grid values are multiples of at least 1e-6 m/s.
        let key = (
            e.gait.clone(),
            (e.vx * 1e6).round() as i64,
            (e.vy * 1e6).round() as i64,
        );
        let c = cells
            .entry((e.grid.clone(), e.policy.clone()))
            .or_default()
            .entry(key)
            .or_default();
        c.0 += usize::from(e.survived());
        c.1 += 1;
    }
    let mut out: BTreeMap<String, Vec<OodStats>> = BTreeMap::new();
    for ((grid, policy), cells) in cells {
        let survived = cells
            .values()
            .filter(|(s, n)| *s as f64 >= CELL_SURVIVAL_THRESHOLD * *n as f64)
            .count();
        let row = by_policy
            .iter()
            .find(|r| r.grid == grid && r.policy == policy && !r.in_distribution);
        out.entry(grid).or_default().push(OodStats {
            label: catalog.style(&policy).label,
            cells_survived: survived,
            cells: cells.len(),
            region: survived as f64 / cells.len() as f64,
            episodes: row.map_or(0, |r| r.n_episodes),
            survival_rate: row.map_or(f64::NAN, |r| r.survival_rate),
            survival_interval: row.map_or((f64::NAN, f64::NAN), |r| (r.survival_lo, r.survival_hi)),
            error_mean: row.map_or(f64::NAN, |r| r.error_mean),
            policy,
        });
    }
    for v in out.values_mut() {
        v.sort_by(|a, b| {
            b.region
                .total_cmp(&a.region)
                .then(b.survival_rate.total_cmp(&a.survival_rate))
                .then(a.policy.cmp(&b.policy))
        });
    }
    out
}

/// Checks claims 1–2 on every cartesian grid with OOD episodes of learned policies and claims
/// 3–4 on every grid named in `polar_grids`.
pub fn check_claims(
    episodes: &[Episode],
    by_policy: &[SummaryRow],
    catalog: &PolicyCatalog,
    polar_grids: &BTreeSet<String>,
) -> ClaimsReport {
    let cartesian: Vec<Episode> = episodes
        .iter()
        .filter(|e| !polar_grids.contains(&e.grid))
        .cloned()
        .collect();
    let ood = ood_stats(&cartesian, by_policy, catalog);
    let con = catalog.find_by_blocks(&[CONTACT], "con");
    let vgc = catalog.find_by_blocks(
        &[GoalBlock::Velocity, GoalBlock::Gait, CONTACT],
        "vel_gait_con",
    );
    let mut checks = Vec::new();
    for (grid, stats) in &ood {
        checks.push(check_extreme(
            1,
            CLAIM_1,
            grid,
            stats,
            con.map(|s| s.name.as_str()),
            "[contact]",
            Extreme::Largest,
        ));
        checks.push(check_extreme(
            2,
            CLAIM_2,
            grid,
            stats,
            vgc.map(|s| s.name.as_str()),
            "[velocity, gait, contact]",
            Extreme::Smallest,
        ));
    }
    let lateral = lateral_stats(episodes, polar_grids, catalog);
    let vg = catalog.find_by_blocks(&[GoalBlock::Velocity, GoalBlock::Gait], "vel_gait");
    for (grid, stats) in &lateral {
        let learned: Vec<&LateralStats> = stats.iter().filter(|s| s.policy != EXPERT).collect();
        checks.push(check_lateral(
            3,
            CLAIM_3,
            grid,
            &learned,
            con.map(|s| s.name.as_str()),
            "[contact]",
            Extreme::Smallest,
        ));
        checks.push(check_lateral(
            4,
            CLAIM_4,
            grid,
            &learned,
            vg.map(|s| s.name.as_str()),
            "[velocity, gait, phase]",
            Extreme::Largest,
        ));
    }
    ClaimsReport {
        ood,
        lateral,
        checks,
    }
}

/// Claims 3–4: `target`'s mean lateral error is the `extreme` one among the learned policies.
fn check_lateral(
    number: u32,
    statement: &'static str,
    grid: &str,
    stats: &[&LateralStats],
    target: Option<&str>,
    blocks: &str,
    extreme: Extreme,
) -> ClaimCheck {
    let check = |verdict, explanation| ClaimCheck {
        number,
        statement,
        grid: grid.to_string(),
        verdict,
        explanation,
    };
    let ranked = match rank(
        stats,
        |s| &s.policy,
        |s| s.lateral_error,
        |s| s.lateral_interval,
        target,
        blocks,
        extreme,
    ) {
        Ok(r) => r,
        Err(gap) => {
            return check(
                Verdict::NotTestable,
                gap.explain("was not evaluated on this grid", "evaluated on this grid"),
            )
        }
    };
    let (me, rival) = (*ranked.me, *ranked.rival);
    let word = extreme.word();
    let describe = |s: &LateralStats| {
        format!(
            "{} {:.3} m/s [{:.3}, {:.3}] (‖v̄ − v_cmd‖ {:.3} m/s, survival {})",
            s.label,
            s.lateral_error,
            s.lateral_interval.0,
            s.lateral_interval.1,
            s.velocity_error,
            pct(s.survival_rate)
        )
    };
    let head = match ranked.verdict {
        Verdict::Supported => format!("{} has the {word} mean lateral error", me.label),
        Verdict::Tied => format!(
            "{} and {} are tied for the {word} mean lateral error (95 % intervals overlap)",
            me.label, rival.label
        ),
        _ => format!(
            "{} does not have the {word} mean lateral error ({} does)",
            me.label, rival.label
        ),
    };
    check(
        ranked.verdict,
        format!(
            "{head}: {} over {} directions; closest: {}.",
            describe(me),
            me.directions,
            describe(rival)
        ),
    )
}

#[derive(Clone, Copy, PartialEq)]
enum Extreme {
    Largest,
    Smallest,
}

impl Extreme {
    /// Whether `a` is further towards this extreme than `b`.
    fn beats(self, a: f64, b: f64) -> bool {
        match self {
            Extreme::Largest => a > b,
            Extreme::Smallest => a < b,
        }
    }

    fn word(self) -> &'static str {
        match self {
            Extreme::Largest => "largest",
            Extreme::Smallest => "smallest",
        }
    }
}

/// A claim's subject, its closest rival and the verdict on one metric.
struct Ranked<'a, S> {
    me: &'a S,
    rival: &'a S,
    verdict: Verdict,
}

/// Why a claim could not be ranked.
enum RankGap {
    /// No policy has the claim's goal blocks (the explanation).
    NoTarget(String),
    /// The policy has no rows here.
    Missing(String),
    /// No other policy to compare with.
    Alone(String),
}

impl RankGap {
    /// The not-testable explanation; `missing` and `alone` end its sentences for the claim's
    /// kind of rows.
    fn explain(self, missing: &str, alone: &str) -> String {
        match self {
            RankGap::NoTarget(why) => why,
            RankGap::Missing(target) => format!("policy `{target}` {missing}."),
            RankGap::Alone(target) => format!("`{target}` is the only learned policy {alone}."),
        }
    }
}

/// Ranks `target` against the other policies on `metric`: the rival is the best other policy
/// for [`Extreme::Largest`], the worst for [`Extreme::Smallest`], so "supported" means no other
/// policy goes further. The verdict is "tied" when the two 95 % intervals overlap, so only a
/// difference the data resolves counts; a non-finite metric is not testable.
fn rank<'a, S>(
    stats: &'a [S],
    policy: impl Fn(&S) -> &str,
    metric: impl Fn(&S) -> f64,
    interval: impl Fn(&S) -> (f64, f64),
    target: Option<&str>,
    blocks: &str,
    extreme: Extreme,
) -> Result<Ranked<'a, S>, RankGap> {
    let target = target.ok_or_else(|| {
        RankGap::NoTarget(format!(
            "no policy in `[goals]` has exactly the goal blocks {blocks}."
        ))
    })?;
    let me = stats
        .iter()
        .find(|s| policy(s) == target)
        .ok_or_else(|| RankGap::Missing(target.to_string()))?;
    let rival = stats
        .iter()
        .filter(|s| policy(s) != target)
        .reduce(|a, b| {
            if extreme.beats(metric(b), metric(a)) {
                b
            } else {
                a
            }
        })
        .ok_or_else(|| RankGap::Alone(target.to_string()))?;
    let (m, r) = (metric(me), metric(rival));
    let verdict = if !(m.is_finite() && r.is_finite()) {
        Verdict::NotTestable
    } else if (m - r).abs() < 1e-12 || overlap(interval(me), interval(rival)) {
        // Overlapping 95 % intervals: the data cannot order the two.
        Verdict::Tied
    } else if extreme.beats(m, r) {
        Verdict::Supported
    } else {
        Verdict::NotSupported
    };
    Ok(Ranked { me, rival, verdict })
}

fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:.1} %", 100.0 * x)
    } else {
        "n/a".to_string()
    }
}

fn describe(s: &OodStats) -> String {
    format!(
        "{} {}/{} cells ({}), episode survival {} [{}, {}]",
        s.label,
        s.cells_survived,
        s.cells,
        pct(s.region),
        pct(s.survival_rate),
        pct(s.survival_interval.0),
        pct(s.survival_interval.1)
    )
}

fn overlap(a: (f64, f64), b: (f64, f64)) -> bool {
    a.0 <= b.1 && b.0 <= a.1
}

fn check_extreme(
    number: u32,
    statement: &'static str,
    grid: &str,
    stats: &[OodStats],
    target: Option<&str>,
    blocks: &str,
    extreme: Extreme,
) -> ClaimCheck {
    let check = |verdict, explanation| ClaimCheck {
        number,
        statement,
        grid: grid.to_string(),
        verdict,
        explanation,
    };
    let ranked = match rank(
        stats,
        |s| &s.policy,
        |s| s.survival_rate,
        |s| s.survival_interval,
        target,
        blocks,
        extreme,
    ) {
        Ok(r) => r,
        Err(gap) => {
            return check(
                Verdict::NotTestable,
                gap.explain(
                    "has no out-of-distribution episodes on this grid",
                    "with out-of-distribution episodes",
                ),
            )
        }
    };
    let (me, rival, verdict) = (ranked.me, ranked.rival, ranked.verdict);
    let word = extreme.word();
    let rate_word = match extreme {
        Extreme::Largest => "highest",
        Extreme::Smallest => "lowest",
    };
    let head = match verdict {
        Verdict::Supported => format!(
            "{} has the {rate_word} OOD episode survival, with a 95 % interval clear of {}'s",
            me.label, rival.label
        ),
        Verdict::Tied => format!(
            "{} and {} are tied for the {rate_word} OOD episode survival (95 % intervals overlap)",
            me.label, rival.label
        ),
        _ => format!(
            "{} does not have the {rate_word} OOD episode survival ({} does, intervals apart)",
            me.label, rival.label
        ),
    };
    let by_cells = stats
        .iter()
        .filter(|o| o.policy != me.policy)
        .all(|o| !extreme.beats(o.region, me.region));
    let cells = if by_cells {
        format!("by cells it has the {word} survival region")
    } else {
        format!("by cells it does not have the {word} survival region")
    };
    check(
        verdict,
        format!(
            "{head}: {}; closest: {}. {} (among {} learned policies).",
            describe(me),
            describe(rival),
            capitalise(&cells),
            stats.len()
        ),
    )
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}
