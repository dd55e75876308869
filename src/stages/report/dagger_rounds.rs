//! DAgger in the report: the rest of the report reads each policy's last round (what
//! `[dagger]` produces), and the learning curve gives survival and ε per round against the
//! expert labels that round's policy was trained on, with the BC baseline on as many labels
//! (`[dagger] bc_baseline`) as one more point.

use std::collections::BTreeMap;

use super::bootstrap::mean_intervals;
use super::training::TrainingRun;
use crate::stages::table::Episode;

/// (survived, ε) per episode, by training seed.
type BySeed = BTreeMap<u64, Vec<[f64; 2]>>;

/// One point of the learning curve: a policy's round on one grid, over every seed.
#[derive(Debug, Clone, PartialEq)]
pub struct RoundRow {
    /// Eval grid.
    pub grid: String,
    /// Goal name.
    pub policy: String,
    /// Round (0: behaviour cloning; for the baseline, the round whose labels it matches).
    pub round: u32,
    /// The BC baseline on as many labels as round `round` (`[dagger] bc_baseline`).
    pub bc_baseline: bool,
    /// Expert-labelled rows the round's policy was trained on, mean over seeds (NaN when the
    /// training runs are not upstream).
    pub labels: f64,
    /// Episodes.
    pub n_episodes: usize,
    /// Share that lasted T_max with its 95 % interval.
    pub survival: (f64, f64, f64),
    /// Mean ε with its 95 % interval.
    pub error: (f64, f64, f64),
}

/// The episodes of each policy's last round (the expert and policies without rounds as
/// they are); the DAgger baseline's are only the learning curve's.
pub fn latest_round(episodes: &[Episode]) -> Vec<Episode> {
    let mut last: BTreeMap<&str, u32> = BTreeMap::new();
    let episodes: Vec<&Episode> = episodes.iter().filter(|e| !e.bc_baseline).collect();
    for e in &episodes {
        let r = last.entry(e.policy.as_str()).or_insert(0);
        *r = (*r).max(e.round);
    }
    episodes
        .into_iter()
        .filter(|e| last.get(e.policy.as_str()) == Some(&e.round))
        .cloned()
        .collect()
}

/// Each policy's training runs of its last round (not the baseline's).
pub fn latest_runs(runs: &[TrainingRun]) -> Vec<TrainingRun> {
    let mut last: BTreeMap<&str, u32> = BTreeMap::new();
    let runs: Vec<&TrainingRun> = runs.iter().filter(|r| !r.bc_baseline).collect();
    for r in &runs {
        let x = last.entry(r.policy.as_str()).or_insert(0);
        *x = (*x).max(r.round);
    }
    runs.into_iter()
        .filter(|r| last.get(r.policy.as_str()) == Some(&r.round))
        .cloned()
        .collect()
}

/// The learning curve, sorted by grid, policy and round (the baseline after the round it
/// matches); empty when no episode comes from a round after behaviour cloning.
pub fn round_rows(episodes: &[Episode], runs: &[TrainingRun]) -> Vec<RoundRow> {
    let with_rounds: Vec<&str> = episodes
        .iter()
        .filter(|e| e.round > 0)
        .map(|e| e.policy.as_str())
        .collect();
    if with_rounds.is_empty() {
        return Vec::new();
    }
    let mut groups: BTreeMap<(String, String, u32, bool), BySeed> = BTreeMap::new();
    for e in episodes
        .iter()
        .filter(|e| with_rounds.contains(&e.policy.as_str()))
    {
        let survived = if e.survived() { 1.0 } else { 0.0 };
        groups
            .entry((e.grid.clone(), e.policy.clone(), e.round, e.bc_baseline))
            .or_default()
            .entry(e.seed)
            .or_default()
            .push([survived, e.scaled_error]);
    }
    groups
        .into_iter()
        .map(|((grid, policy, round, bc_baseline), by_seed)| {
            let clusters: Vec<Vec<[f64; 2]>> = by_seed.values().cloned().collect();
            let name = match bc_baseline {
                false => format!("dagger\u{1f}{grid}\u{1f}{policy}\u{1f}{round}"),
                true => format!("dagger\u{1f}{grid}\u{1f}{policy}\u{1f}{round}\u{1f}bc"),
            };
            let [s_ci, e_ci] = mean_intervals(&clusters, &name);
            let all: Vec<[f64; 2]> = clusters.iter().flatten().copied().collect();
            let mean = |i: usize| {
                let v: Vec<f64> = all.iter().map(|x| x[i]).filter(|x| x.is_finite()).collect();
                v.iter().sum::<f64>() / v.len().max(1) as f64
            };
            let rows: Vec<f64> = runs
                .iter()
                .filter(|r| {
                    r.policy == policy
                        && r.round == round
                        && r.bc_baseline == bc_baseline
                        && by_seed.contains_key(&r.seed)
                })
                .map(|r| r.rows as f64)
                .collect();
            let labels = if rows.is_empty() {
                f64::NAN
            } else {
                rows.iter().sum::<f64>() / rows.len() as f64
            };
            RoundRow {
                n_episodes: all.len(),
                survival: (mean(0), s_ci.0, s_ci.1),
                error: (mean(1), e_ci.0, e_ci.1),
                labels,
                grid,
                policy,
                round,
                bc_baseline,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ep(policy: &str, round: u32, seed: u64, t_surv: f64) -> Episode {
        Episode {
            grid: "g".into(),
            policy: policy.into(),
            seed,
            round,
            gait: "walk".into(),
            vx: 0.0,
            vy: 0.0,
            episode: 0,
            in_distribution: true,
            switching: false,
            t_surv,
            t_max: 10.0,
            termination: String::new(),
            v_policy_x: 0.0,
            v_policy_y: 0.0,
            v_expert_x: 0.0,
            v_expert_y: 0.0,
            scaled_error: 0.1 * round as f64,
            cmd_speed: 0.0,
            cmd_direction_deg: 0.0,
            switches: String::new(),
            pushes: String::new(),
            bc_baseline: false,
        }
    }

    #[test]
    fn the_report_reads_each_policys_last_round() {
        let eps = vec![
            ep("expert", 0, 0, 10.0),
            ep("con", 0, 0, 2.0),
            ep("con", 1, 0, 5.0),
            ep("con", 2, 0, 10.0),
            ep("vel_gait", 0, 0, 3.0),
        ];
        let latest = latest_round(&eps);
        let kept: Vec<(&str, u32)> = latest
            .iter()
            .map(|e| (e.policy.as_str(), e.round))
            .collect();
        assert_eq!(kept, vec![("expert", 0), ("con", 2), ("vel_gait", 0)]);
    }

    #[test]
    fn the_curve_has_one_point_per_round_with_its_labels() {
        let eps = vec![
            ep("con", 0, 0, 2.0),
            ep("con", 0, 1, 10.0),
            ep("con", 1, 0, 10.0),
            ep("con", 1, 1, 10.0),
            ep("vel_gait", 0, 0, 3.0),
        ];
        let run = |round: u32, seed: u64, rows: u64| TrainingRun {
            policy: "con".into(),
            seed,
            round,
            rows,
            epochs: Vec::new(),
            kept_val_loss: None,
            bc_baseline: false,
        };
        let runs = vec![
            run(0, 0, 100),
            run(0, 1, 100),
            run(1, 0, 150),
            run(1, 1, 170),
        ];
        let rows = round_rows(&eps, &runs);
        assert_eq!(rows.len(), 2, "vel_gait has no rounds: {rows:?}");
        assert_eq!((rows[0].round, rows[0].labels), (0, 100.0));
        assert_eq!((rows[1].round, rows[1].labels), (1, 160.0));
        assert!((rows[0].survival.0 - 0.5).abs() < 1e-12);
        assert!((rows[1].survival.0 - 1.0).abs() < 1e-12);
        assert!((rows[1].error.0 - 0.1).abs() < 1e-12);
        assert!(round_rows(&eps[..2], &runs).is_empty());
    }

    #[test]
    fn the_baseline_is_one_more_point_and_nothing_else_reads_it() {
        let baseline = |seed: u64, t_surv: f64| Episode {
            bc_baseline: true,
            ..ep("con", 1, seed, t_surv)
        };
        let eps = vec![
            ep("con", 0, 0, 2.0),
            ep("con", 1, 0, 10.0),
            baseline(0, 10.0),
            baseline(1, 3.0),
        ];
        let run = |round: u32, seed: u64, rows: u64, bc_baseline: bool| TrainingRun {
            policy: "con".into(),
            seed,
            round,
            rows,
            epochs: Vec::new(),
            kept_val_loss: None,
            bc_baseline,
        };
        let runs = vec![
            run(0, 0, 100, false),
            run(1, 0, 150, false),
            run(1, 0, 150, true),
            run(1, 1, 170, true),
        ];
        let rows = round_rows(&eps, &runs);
        let points: Vec<(u32, bool, f64)> = rows
            .iter()
            .map(|r| (r.round, r.bc_baseline, r.labels))
            .collect();
        assert_eq!(
            points,
            vec![(0, false, 100.0), (1, false, 150.0), (1, true, 160.0)]
        );
        assert!((rows[2].survival.0 - 0.5).abs() < 1e-12);
        let latest = latest_round(&eps);
        assert_eq!(latest.len(), 1);
        assert!(!latest[0].bc_baseline && latest[0].round == 1);
        let kept = latest_runs(&runs);
        assert_eq!(kept.len(), 1);
        assert!(!kept[0].bc_baseline);
    }
}
