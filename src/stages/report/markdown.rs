//! `report.md`: configuration summary, summary tables, figures and the comparison with the
//! paper's claims, all computed from this run's tables.

use std::fmt::Write;

use crate::config::schema::Sweep;
use crate::policy::KeepWeights;

use super::bootstrap::{LEVEL, RESAMPLES};
use super::claims::{ClaimCheck, ClaimsReport};
use super::dagger_rounds::RoundRow;
use super::falls::{FallRow, SHORT_HORIZON_S};
use super::figures::{FigureKind, Figures};
use super::params::ReportParams;
use super::policies::PolicyCatalog;
use super::summary::SummaryRow;
use super::training::TrainingRun;

/// Everything the report is written from.
pub struct ReportContent<'a> {
    /// Stage params (the configuration summary).
    pub params: &'a ReportParams,
    /// Labels.
    pub catalog: &'a PolicyCatalog,
    /// Summary per (grid, policy, gait, in/out).
    pub summary: &'a [SummaryRow],
    /// Drawn figures and notes.
    pub figures: &'a Figures,
    /// The claims section.
    pub claims: &'a ClaimsReport,
    /// Training runs.
    pub runs: &'a [TrainingRun],
    /// Survival at both horizons and termination reasons per (grid, policy).
    pub falls: &'a [FallRow],
    /// DAgger's learning curve (empty without rounds).
    pub rounds: &'a [RoundRow],
    /// Total episodes.
    pub n_episodes: usize,
}

fn enum_name<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// A number with `d` decimals, or "n/a" when not finite.
fn num(x: f64, d: usize) -> String {
    if x.is_finite() {
        format!("{x:.d$}")
    } else {
        "n/a".to_string()
    }
}

fn with_interval(x: f64, lo: f64, hi: f64, scale: f64, d: usize) -> String {
    if !x.is_finite() {
        return "n/a".to_string();
    }
    format!(
        "{} [{}, {}]",
        num(scale * x, d),
        num(scale * lo, d),
        num(scale * hi, d)
    )
}

fn sweep_text(s: &Sweep) -> String {
    match s {
        Sweep::Range { from, to, step } => format!("{from} … {to} step {step}"),
        Sweep::List(v) => {
            let parts: Vec<String> = v.iter().map(|x| x.to_string()).collect();
            format!("[{}]", parts.join(", "))
        }
    }
}

/// Escapes `|` so names cannot break a table row.
fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// The whole report as markdown.
pub fn render_markdown(c: &ReportContent<'_>) -> String {
    let mut md = String::new();
    let p = c.params;
    // Writing into a String cannot fail.
    let _ = writeln!(md, "# Experiment `{}`\n", p.experiment.name);
    if !p.experiment.description.is_empty() {
        let _ = writeln!(md, "{}\n", p.experiment.description);
    }
    configuration(&mut md, c);
    results(&mut md, c);
    falls(&mut md, c);
    dagger_rounds(&mut md, c);
    figures(&mut md, c);
    claims(&mut md, c);
    training(&mut md, c);
    notes(&mut md, c);
    md
}

fn configuration(md: &mut String, c: &ReportContent<'_>) {
    let p = c.params;
    let r = &p.rollout;
    let _ = writeln!(md, "## Configuration\n");
    let _ = writeln!(
        md,
        "- Robot: {} (`{}`)",
        p.robot.name,
        p.robot.resolved_dir()
    );
    let seeds: Vec<String> = p.experiment.seeds.iter().map(|s| s.to_string()).collect();
    let _ = writeln!(md, "- Training seeds: {}", seeds.join(", "));
    let gaits: Vec<String> = r.gaits.iter().map(|(g, w)| format!("{g} ({w})")).collect();
    let _ = writeln!(
        md,
        "- Rollouts: {} expert rollouts × {} segment(s) of {}–{} s; training range vx ∈ [{}, {}] \
         m/s, vy ∈ [{}, {}] m/s; gaits (weight): {}{}; {} perturbed state(s) per nominal state",
        r.n_rollouts,
        r.segments_per_rollout,
        r.duration[0],
        r.duration[1],
        r.vx[0],
        r.vx[1],
        r.vy[0],
        r.vy[1],
        gaits.join(", "),
        if r.hold_velocity > 0.0 {
            format!(
                "; a later segment keeps the previous (vx, vy) with probability {}",
                r.hold_velocity
            )
        } else {
            String::new()
        },
        r.perturbations_per_state
    );
    let hidden: Vec<String> = p.network.hidden.iter().map(|h| h.to_string()).collect();
    let _ = writeln!(
        md,
        "- Network: MLP, hidden [{}], {}, outputs {}",
        hidden.join(", "),
        enum_name(&p.network.activation),
        enum_name(&p.network.action)
    );
    let t = &p.train;
    let _ = writeln!(
        md,
        "- Training: {} epochs, {} loss, Adam lr {}, batch {}, weight decay {}, validation \
         fraction {}{}",
        t.epochs,
        enum_name(&t.loss),
        t.lr,
        t.batch_size,
        t.weight_decay,
        t.val_fraction,
        t.early_stopping_patience
            .map(|n| format!(", early stopping after {n} epochs"))
            .unwrap_or_default()
    );
    let _ = writeln!(md, "- Weights kept: {}", kept_weights(t.keep_weights));
    let _ = writeln!(md, "- Episodes evaluated: {}\n", c.n_episodes);
    let _ = writeln!(md, "### Policies\n");
    let _ = writeln!(md, "| policy | label | goal blocks | contact horizon K |");
    let _ = writeln!(md, "|---|---|---|---|");
    for (name, spec) in &p.goals {
        let blocks: Vec<&str> = spec.blocks.iter().map(|b| b.name()).collect();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} |",
            cell(name),
            cell(&c.catalog.style(name).label),
            blocks.join(" + "),
            spec.contact_horizon()
        );
    }
    let _ = writeln!(md, "| expert | Expert | (MPC reference) | |\n");
    if !p.eval.is_empty() {
        let _ = writeln!(md, "### Evaluation grids\n");
        let _ = writeln!(
            md,
            "| grid | gaits | vx [m/s] | vy [m/s] | T_max [s] | episodes per cell | gait switches |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|");
        let axis = |s: &Option<Sweep>| s.as_ref().map_or("[0]".to_string(), sweep_text);
        for (name, g) in &p.eval {
            // A polar grid's commands: speed in the vx column, direction in the vy column.
            let (first, second) = if g.is_polar() {
                (
                    format!("speed {}", axis(&g.speed)),
                    format!("direction {} °", axis(&g.direction_deg)),
                )
            } else {
                (axis(&g.vx), axis(&g.vy))
            };
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} |",
                cell(name),
                g.gaits.join(", "),
                first,
                second,
                g.duration_s,
                g.episodes_per_cell,
                g.switching.as_ref().map_or("none".to_string(), |s| format!(
                    "{} per episode",
                    s.times_per_episode
                ))
            );
        }
        let _ = writeln!(md);
    }
}

fn results(md: &mut String, c: &ReportContent<'_>) {
    let _ = writeln!(md, "## Results\n");
    let _ = writeln!(
        md,
        "Per grid, policy, starting gait and command set (in or out of the training range). \
         Survival: share of episodes that lasted T_max. Brackets: {:.0} % percentile bootstrap \
         interval of the mean over episodes and seeds ({RESAMPLES} resamples: seeds drawn with \
         replacement, then episodes within each seed; fixed seed). ε: scaled velocity error \
         ‖v̄_expert − v̄_policy‖ / max(T_surv/T_max, 0.1).\n",
        100.0 * LEVEL
    );
    let mut grids: Vec<&str> = c.summary.iter().map(|r| r.grid.as_str()).collect();
    grids.dedup();
    for grid in grids {
        let _ = writeln!(md, "### Grid `{grid}`\n");
        let _ = writeln!(
            md,
            "| policy | gait | commands | episodes | seeds | survival [%] | T_surv mean [s] | \
             T_surv median [s] | ε mean | ε median |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
        let mut rows: Vec<&SummaryRow> = c.summary.iter().filter(|r| r.grid == grid).collect();
        let gait_rank = |g: &str| {
            c.params
                .eval
                .get(grid)
                .and_then(|e| e.gaits.iter().position(|x| x == g))
                .unwrap_or(usize::MAX)
        };
        // In distribution first, gaits in the grid's order.
        rows.sort_by(|a, b| {
            gait_rank(&a.gait)
                .cmp(&gait_rank(&b.gait))
                .then_with(|| a.gait.cmp(&b.gait))
                .then(b.in_distribution.cmp(&a.in_distribution))
        });
        let order = c.catalog.ordered(rows.iter().map(|r| r.policy.as_str()));
        for policy in &order {
            for r in rows.iter().filter(|r| &r.policy == policy) {
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    cell(&c.catalog.style(&r.policy).label),
                    cell(&r.gait),
                    if r.in_distribution { "in" } else { "out" },
                    r.n_episodes,
                    r.n_seeds,
                    with_interval(r.survival_rate, r.survival_lo, r.survival_hi, 100.0, 1),
                    with_interval(r.t_surv_mean, r.t_surv_lo, r.t_surv_hi, 1.0, 2),
                    num(r.t_surv_median, 2),
                    with_interval(r.error_mean, r.error_lo, r.error_hi, 1.0, 3),
                    num(r.error_median, 3),
                );
            }
        }
        let _ = writeln!(md);
    }
}

fn falls(md: &mut String, c: &ReportContent<'_>) {
    if c.falls.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "## How episodes end
"
    );
    let mut reasons: Vec<&str> = c
        .falls
        .iter()
        .flat_map(|r| r.reasons.keys().map(String::as_str))
        .collect();
    reasons.sort_unstable();
    reasons.dedup();
    let _ = writeln!(
        md,
        "Per grid and policy over every command, gait and seed: survival at \
         {SHORT_HORIZON_S:.0} s (reactive_planners_ccbc's episode length) and at T_max \
         (brackets: {:.0} % intervals as above), and the episodes that ended by each \
         termination reason.\n",
        100.0 * LEVEL
    );
    let mut head = format!(
        "| grid | policy | episodes | survival {SHORT_HORIZON_S:.0} s [%] | survival T_max [%] |"
    );
    let mut rule = String::from("|---|---|---|---|---|");
    for r in &reasons {
        head.push_str(&format!(" {} |", cell(r)));
        rule.push_str("---|");
    }
    let _ = writeln!(md, "{head}\n{rule}");
    let mut grids: Vec<&str> = c.falls.iter().map(|r| r.grid.as_str()).collect();
    grids.dedup();
    for grid in grids {
        let rows: Vec<&FallRow> = c.falls.iter().filter(|r| r.grid == grid).collect();
        for policy in c.catalog.ordered(rows.iter().map(|r| r.policy.as_str())) {
            for r in rows.iter().filter(|r| r.policy == policy) {
                let (s, f) = (r.short, r.full);
                let mut line = format!(
                    "| {} | {} | {} | {} | {} |",
                    cell(grid),
                    cell(&c.catalog.style(&r.policy).label),
                    r.n_episodes,
                    with_interval(s.0, s.1, s.2, 100.0, 1),
                    with_interval(f.0, f.1, f.2, 100.0, 1),
                );
                for reason in &reasons {
                    line.push_str(&format!(" {} |", r.reasons.get(*reason).unwrap_or(&0)));
                }
                let _ = writeln!(md, "{line}");
            }
        }
    }
    let _ = writeln!(md);
}

fn dagger_rounds(md: &mut String, c: &ReportContent<'_>) {
    if c.rounds.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "## DAgger rounds\n\nRound 0 is the behaviour-cloning policy; round k was trained on \
         collect and the expert's labels of the states rounds 1..k's policies visited. The \
         tables above and the figures show each policy's last round. Expert labels: training \
         rows, mean over seeds; brackets: {:.0} % intervals over seeds and episodes. `BC k`: \
         the baseline of `[dagger] bc_baseline`, behaviour cloning from scratch on as many \
         expert labels as round k's policy, all from collect's distribution.\n",
        100.0 * LEVEL
    );
    let _ = writeln!(
        md,
        "| grid | policy | round | expert labels | episodes | survival T_max [%] | ε mean |\n\
         |---|---|---|---|---|---|---|"
    );
    for r in c.rounds {
        let labels = if r.labels.is_finite() {
            format!("{:.0}", r.labels)
        } else {
            "n/a".to_string()
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} |",
            cell(&r.grid),
            cell(&c.catalog.style(&r.policy).label),
            match r.bc_baseline {
                false => r.round.to_string(),
                true => format!("BC {}", r.round),
            },
            labels,
            r.n_episodes,
            with_interval(r.survival.0, r.survival.1, r.survival.2, 100.0, 1),
            with_interval(r.error.0, r.error.1, r.error.2, 1.0, 3),
        );
    }
    let _ = writeln!(md);
}

fn figures(md: &mut String, c: &ReportContent<'_>) {
    let _ = writeln!(md, "## Figures\n");
    if c.figures.figures.is_empty() {
        let _ = writeln!(md, "No figures were drawn (see Notes).\n");
        return;
    }
    for f in &c.figures.figures {
        let heading = match f.kind {
            FigureKind::Heatmap => format!("Grid `{}`: heatmaps (Fig. 6)", f.grid),
            FigureKind::Polar => format!("Grid `{}`: velocity per direction (Fig. 5)", f.grid),
            FigureKind::SwitchingBars => format!("Grid `{}`: gait switching (Fig. 7)", f.grid),
            FigureKind::Sweep => format!("Grid `{}`: sweep", f.grid),
            FigureKind::TrainingCurves => "Training curves".to_string(),
            FigureKind::LearningCurve => format!("Grid `{}`: DAgger learning curve", f.grid),
        };
        let _ = writeln!(md, "### {heading}\n");
        let raster = f.files.iter().find(|p| p.ends_with(".png"));
        let shown = raster.or(f.files.first());
        if let Some(path) = shown {
            let _ = writeln!(md, "![{}]({path})\n", heading.replace('`', ""));
        }
        let others: Vec<String> = f
            .files
            .iter()
            .filter(|p| Some(*p) != shown)
            .map(|p| format!("[{p}]({p})"))
            .collect();
        let _ = write!(md, "{}", f.caption);
        if !others.is_empty() {
            let _ = write!(md, " Also: {}.", others.join(", "));
        }
        let _ = writeln!(md, "\n");
    }
}

fn claims(md: &mut String, c: &ReportContent<'_>) {
    let _ = writeln!(md, "## Comparison with the paper\n");
    let _ = writeln!(
        md,
        "The paper claims (1) that the Con. policy keeps the largest survival region out of \
         distribution and (2) that Vel.+Gait+Con. is the worst out of distribution. Here the \
         survival region of a policy is the share of its out-of-distribution cells (gait × vx × \
         vy) in which at least {:.0} % of the episodes survived T_max; only learned policies are \
         ranked. Verdicts are computed from this run's tables.\n",
        100.0 * super::claims::CELL_SURVIVAL_THRESHOLD
    );
    if !c.claims.lateral.is_empty() {
        let _ = writeln!(
            md,
            "On polar grids (speed × direction, Fig. 5) the paper claims (3) that Con. tracks the \
             commanded lateral velocity most closely and (4) that Vel.+Gait cannot track lateral \
             velocities it never saw. Lateral error: mean over episodes of |v̄_y − v_y,cmd|, \
             velocity error: mean ‖v̄ − v_cmd‖ (m/s, v̄ = mean base velocity over the survived \
             time); claims 3–4 rank the learned policies by lateral error.\n"
        );
    }
    lateral(md, c);
    if c.claims.ood.is_empty() {
        if c.claims.lateral.is_empty() {
            let _ = writeln!(
                md,
                "No learned policy has out-of-distribution episodes in this run, so neither \
                 claim can be tested.\n"
            );
        }
        return;
    }
    for (grid, stats) in &c.claims.ood {
        let _ = writeln!(md, "### Grid `{grid}`, out of distribution\n");
        let _ = writeln!(
            md,
            "| policy | cells survived | survival region [%] | episodes | episode survival [%] | ε mean |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|");
        for s in stats {
            let _ = writeln!(
                md,
                "| {} | {}/{} | {} | {} | {} | {} |",
                cell(&s.label),
                s.cells_survived,
                s.cells,
                num(100.0 * s.region, 1),
                s.episodes,
                with_interval(
                    s.survival_rate,
                    s.survival_interval.0,
                    s.survival_interval.1,
                    100.0,
                    1
                ),
                num(s.error_mean, 3)
            );
        }
        let _ = writeln!(md);
        claim_bullets(md, c.claims.checks.iter().filter(|k| &k.grid == grid));
        let _ = writeln!(md);
    }
}

/// Per polar grid: the tracking table (expert first) and claims 3–4.
fn lateral(md: &mut String, c: &ReportContent<'_>) {
    for (grid, stats) in &c.claims.lateral {
        let _ = writeln!(md, "### Grid `{grid}`, lateral tracking\n");
        let _ = writeln!(
            md,
            "| policy | directions | episodes | lateral error \\|v̄_y − v_y,cmd\\| [m/s] | velocity \
             error ‖v̄ − v_cmd‖ [m/s] | survival [%] |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|");
        for s in stats {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} |",
                cell(&s.label),
                s.directions,
                s.episodes,
                num(s.lateral_error, 3),
                num(s.velocity_error, 3),
                num(100.0 * s.survival_rate, 1)
            );
        }
        let _ = writeln!(md);
        claim_bullets(
            md,
            c.claims
                .checks
                .iter()
                .filter(|k| &k.grid == grid && k.number >= 3),
        );
        let _ = writeln!(md);
    }
}

/// One bullet per claim check: number, statement, verdict, explanation.
fn claim_bullets<'a>(md: &mut String, checks: impl Iterator<Item = &'a ClaimCheck>) {
    for check in checks {
        let _ = writeln!(
            md,
            "- **Claim {}** — {} **{}** on grid `{}`: {}",
            check.number,
            check.statement,
            check.verdict.text(),
            check.grid,
            check.explanation
        );
    }
}

fn training(md: &mut String, c: &ReportContent<'_>) {
    if c.runs.is_empty() {
        return;
    }
    let _ = writeln!(md, "## Training\n");
    let _ = writeln!(
        md,
        "| policy | seed | epochs | final train loss | final val loss | best val loss | kept \
         weights' val loss |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    for run in c.runs {
        let last = run.last();
        let best = run
            .epochs
            .iter()
            .map(|e| e.val_loss)
            .filter(|v| v.is_finite())
            .fold(f64::INFINITY, f64::min);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} |",
            cell(&c.catalog.style(&run.policy).label),
            run.seed,
            run.epochs.len(),
            last.map_or("n/a".to_string(), |e| format!("{:.4e}", e.train_loss)),
            last.map_or("n/a".to_string(), |e| format!("{:.4e}", e.val_loss)),
            if best.is_finite() {
                format!("{best:.4e}")
            } else {
                "n/a".to_string()
            },
            run.kept_val_loss
                .map_or("n/a".to_string(), |v| format!("{v:.4e}")),
        );
    }
    let _ = writeln!(md);
}

fn notes(md: &mut String, c: &ReportContent<'_>) {
    let _ = writeln!(md, "## Notes\n");
    for n in &c.figures.notes {
        let _ = writeln!(md, "- {n}");
    }
    let _ = writeln!(
        md,
        "- Tables: `summary.csv` (per grid, policy, gait, in/out of distribution), \
         `summary_by_policy.csv` (pooled over starting gaits), `episodes_all.csv` (every \
         episode); parquet copies sit in the plot stage's cache folder."
    );
}

/// How the report names a `[train] keep_weights` choice.
fn kept_weights(keep: KeepWeights) -> String {
    match keep {
        KeepWeights::Last => "last epoch".into(),
        KeepWeights::BestValidation => "best validation epoch".into(),
        KeepWeights::Ema(d) => format!("exponential moving average over steps, decay {d}"),
    }
}
