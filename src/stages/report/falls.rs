//! How policies fail, per (grid, policy) over every seed: survival at upstream's 2 s horizon
//! beside the paper's full episode, and how many episodes ended by each termination reason
//! (pitch, roll, height, blow-up, ...). Survival alone cannot tell a policy that tips over in
//! its first step from one that drifts off after eight seconds.

use std::collections::BTreeMap;

use super::bootstrap::mean_intervals;
use crate::stages::table::{Episode, SURVIVAL_TOL};

/// The short horizon reported beside T_max: reactive_planners_ccbc evaluates 2 s episodes.
pub const SHORT_HORIZON_S: f64 = 2.0;

/// Falls of one policy on one grid.
#[derive(Debug, Clone, PartialEq)]
pub struct FallRow {
    /// Eval grid.
    pub grid: String,
    /// Policy (goal name or `"expert"`).
    pub policy: String,
    /// Episodes.
    pub n_episodes: usize,
    /// Share that lasted [`SHORT_HORIZON_S`] (or T_max if shorter), with its 95 % interval.
    pub short: (f64, f64, f64),
    /// Share that lasted T_max, with its 95 % interval.
    pub full: (f64, f64, f64),
    /// Episodes per termination reason (survivors left out), by reason name.
    pub reasons: BTreeMap<String, usize>,
}

/// One row per (grid, policy), sorted by grid then policy.
pub fn falls(episodes: &[Episode]) -> Vec<FallRow> {
    let mut groups: BTreeMap<(String, String), Vec<&Episode>> = BTreeMap::new();
    for e in episodes {
        groups
            .entry((e.grid.clone(), e.policy.clone()))
            .or_default()
            .push(e);
    }
    groups
        .into_iter()
        .map(|((grid, policy), eps)| {
            let mut by_seed: BTreeMap<u64, Vec<[f64; 2]>> = BTreeMap::new();
            let mut reasons = BTreeMap::new();
            for e in &eps {
                let short = e.t_surv >= SHORT_HORIZON_S.min(e.t_max) - SURVIVAL_TOL;
                let flag = |b: bool| if b { 1.0 } else { 0.0 };
                by_seed
                    .entry(e.seed)
                    .or_default()
                    .push([flag(short), flag(e.survived())]);
                if !e.survived() {
                    let reason = if e.termination.is_empty() {
                        "unknown"
                    } else {
                        e.termination.as_str()
                    };
                    *reasons.entry(reason.to_string()).or_insert(0) += 1;
                }
            }
            let clusters: Vec<Vec<[f64; 2]>> = by_seed.values().cloned().collect();
            let [short_ci, full_ci] = mean_intervals(&clusters, &format!("{grid}\u{1f}{policy}"));
            let n = eps.len();
            let share =
                |i: usize| clusters.iter().flatten().map(|x| x[i]).sum::<f64>() / n.max(1) as f64;
            FallRow {
                n_episodes: n,
                short: (share(0), short_ci.0, short_ci.1),
                full: (share(1), full_ci.0, full_ci.1),
                reasons,
                grid,
                policy,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn episode(policy: &str, seed: u64, t_surv: f64, termination: &str) -> Episode {
        Episode {
            grid: "walk".into(),
            policy: policy.into(),
            seed,
            round: 0,
            gait: "walk".into(),
            vx: 0.5,
            vy: 0.0,
            episode: 0,
            in_distribution: true,
            switching: false,
            t_surv,
            t_max: 10.0,
            termination: termination.into(),
            v_policy_x: 0.5,
            v_policy_y: 0.0,
            v_expert_x: 0.5,
            v_expert_y: 0.0,
            scaled_error: 0.0,
            cmd_speed: 0.5,
            cmd_direction_deg: 0.0,
            switches: String::new(),
            pushes: String::new(),
            bc_baseline: false,
        }
    }

    #[test]
    fn counts_each_reason_and_both_horizons() {
        let eps = vec![
            episode("con", 0, 10.0, ""),
            episode("con", 0, 1.5, "pitch"),
            episode("con", 1, 6.0, "roll"),
            episode("con", 1, 7.0, "roll"),
            episode("expert", 0, 10.0, ""),
        ];
        let rows = falls(&eps);
        assert_eq!(rows.len(), 2);
        let con = &rows[0];
        assert_eq!((con.policy.as_str(), con.n_episodes), ("con", 4));
        assert_eq!(con.short.0, 0.75, "three of four lasted 2 s");
        assert_eq!(con.full.0, 0.25);
        assert!(con.full.1 <= 0.25 && con.full.2 >= 0.25);
        assert_eq!(con.reasons.get("roll"), Some(&2));
        assert_eq!(con.reasons.get("pitch"), Some(&1));
        assert_eq!(rows[1].reasons.len(), 0);
        assert_eq!(rows[1].full.0, 1.0);
    }
}
