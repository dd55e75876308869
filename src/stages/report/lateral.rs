//! Lateral tracking on polar grids (the paper's Fig. 5): per controller and commanded direction
//! the mean achieved velocity, and per controller the tracking errors over all directions.
//!
//! The achieved velocity v̄ is the eval stage's mean base velocity over the survived part of
//! the episode (world frame; the experts hold the heading, so world x/y are the robot's
//! sagittal/lateral axes). Errors are per episode, then averaged over episodes, gaits and seeds:
//! lateral |v̄_y − v_y,cmd| and full ‖v̄ − v_cmd‖, both in m/s, next to the share of episodes
//! that survived T_max (an early fall leaves a short, noisy v̄).

use std::collections::{BTreeMap, BTreeSet};

use super::bootstrap::mean_intervals;
use super::policies::{PolicyCatalog, EXPERT};
use crate::stages::table::Episode;

/// Two commanded directions closer than this (degrees) are the same.
const DIRECTION_TOL: f64 = 1e-6;

/// One commanded velocity of a polar grid and what one controller achieved there.
#[derive(Debug, Clone, PartialEq)]
pub struct DirectionMean {
    /// Commanded direction, degrees counter-clockwise from +x.
    pub direction_deg: f64,
    /// Commanded speed, m/s.
    pub speed: f64,
    /// Commanded (vx, vy), m/s.
    pub command: [f64; 2],
    /// Mean achieved (v̄x, v̄y) over the episodes and seeds at this command, m/s.
    pub achieved: [f64; 2],
    /// Share of those episodes that survived T_max.
    pub survival_rate: f64,
    /// Episodes averaged.
    pub episodes: u32,
}

/// Per commanded (speed, direction), in direction order, the mean velocity `policy` achieved on
/// `grid` with starting gait `gait`.
pub fn direction_means(
    episodes: &[Episode],
    grid: &str,
    gait: &str,
    policy: &str,
) -> Vec<DirectionMean> {
    let mut out: Vec<DirectionMean> = Vec::new();
    let mut sums: Vec<([f64; 2], u32, u32)> = Vec::new();
    for e in episodes
        .iter()
        .filter(|e| e.grid == grid && e.gait == gait && e.policy == policy)
    {
        let i = match out.iter().position(|d| {
            (d.direction_deg - e.cmd_direction_deg).abs() < DIRECTION_TOL
                && (d.speed - e.cmd_speed).abs() < DIRECTION_TOL
        }) {
            Some(i) => i,
            None => {
                out.push(DirectionMean {
                    direction_deg: e.cmd_direction_deg,
                    speed: e.cmd_speed,
                    command: [e.vx, e.vy],
                    achieved: [0.0; 2],
                    survival_rate: 0.0,
                    episodes: 0,
                });
                sums.push(([0.0; 2], 0, 0));
                out.len() - 1
            }
        };
        let s = &mut sums[i];
        s.0[0] += e.v_policy_x;
        s.0[1] += e.v_policy_y;
        s.1 += 1;
        s.2 += u32::from(e.survived());
    }
    for (d, (v, n, survived)) in out.iter_mut().zip(sums) {
        let n_f = f64::from(n.max(1));
        d.achieved = [v[0] / n_f, v[1] / n_f];
        d.survival_rate = f64::from(survived) / n_f;
        d.episodes = n;
    }
    out.sort_by(|a, b| {
        a.direction_deg
            .total_cmp(&b.direction_deg)
            .then(a.speed.total_cmp(&b.speed))
    });
    out
}

/// How closely one controller followed the commands of one polar grid.
#[derive(Debug, Clone, PartialEq)]
pub struct LateralStats {
    /// Policy name (`"expert"` for the reference).
    pub policy: String,
    /// Display label.
    pub label: String,
    /// Distinct commanded directions evaluated.
    pub directions: usize,
    /// Episodes over all directions, gaits and seeds.
    pub episodes: u32,
    /// Mean |v̄_y − v_y,cmd|, m/s.
    pub lateral_error: f64,
    /// 95 % interval of `lateral_error` (bootstrap over seeds, then episodes).
    pub lateral_interval: (f64, f64),
    /// Mean ‖v̄ − v_cmd‖, m/s.
    pub velocity_error: f64,
    /// Share of the episodes that survived T_max.
    pub survival_rate: f64,
}

/// Per polar grid, every controller's tracking numbers: the expert first, then the learned
/// policies from the smallest lateral error to the largest.
pub fn lateral_stats(
    episodes: &[Episode],
    polar_grids: &BTreeSet<String>,
    catalog: &PolicyCatalog,
) -> BTreeMap<String, Vec<LateralStats>> {
    // (grid, policy) -> (Σ lateral, Σ full, survived, n, directions)
    type Acc = (f64, f64, u32, u32, Vec<f64>, BTreeMap<u64, Vec<[f64; 1]>>);
    let mut acc: BTreeMap<(String, String), Acc> = BTreeMap::new();
    for e in episodes.iter().filter(|e| polar_grids.contains(&e.grid)) {
        let a = acc
            .entry((e.grid.clone(), e.policy.clone()))
            .or_insert_with(|| (0.0, 0.0, 0, 0, Vec::new(), BTreeMap::new()));
        let (dx, dy) = (e.v_policy_x - e.vx, e.v_policy_y - e.vy);
        a.0 += dy.abs();
        a.1 += dx.hypot(dy);
        a.5.entry(e.seed).or_default().push([dy.abs()]);
        a.2 += u32::from(e.survived());
        a.3 += 1;
        if !a
            .4
            .iter()
            .any(|d| (d - e.cmd_direction_deg).abs() < DIRECTION_TOL)
        {
            a.4.push(e.cmd_direction_deg);
        }
    }
    let mut out: BTreeMap<String, Vec<LateralStats>> = BTreeMap::new();
    for ((grid, policy), (lat, full, survived, n, dirs, by_seed)) in acc {
        let n_f = f64::from(n.max(1));
        let clusters: Vec<Vec<[f64; 1]>> = by_seed.into_values().collect();
        let [lateral_interval] =
            mean_intervals(&clusters, &format!("lateral\u{1f}{grid}\u{1f}{policy}"));
        out.entry(grid).or_default().push(LateralStats {
            label: catalog.style(&policy).label,
            directions: dirs.len(),
            episodes: n,
            lateral_error: lat / n_f,
            lateral_interval,
            velocity_error: full / n_f,
            survival_rate: f64::from(survived) / n_f,
            policy,
        });
    }
    for rows in out.values_mut() {
        rows.sort_by(|a, b| {
            (b.policy == EXPERT)
                .cmp(&(a.policy == EXPERT))
                .then(a.lateral_error.total_cmp(&b.lateral_error))
                .then(a.policy.cmp(&b.policy))
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ep(policy: &str, dir: f64, v: [f64; 2], t_surv: f64) -> Episode {
        let (vx, vy) = crate::eval::grid::cartesian_of(0.5, dir);
        Episode {
            grid: "polar".into(),
            policy: policy.into(),
            seed: 0,
            round: 0,
            gait: "walk".into(),
            vx,
            vy,
            episode: 0,
            in_distribution: vy == 0.0,
            switching: false,
            t_surv,
            t_max: 2.0,
            termination: String::new(),
            v_policy_x: v[0],
            v_policy_y: v[1],
            v_expert_x: vx,
            v_expert_y: vy,
            scaled_error: 0.0,
            cmd_speed: 0.5,
            cmd_direction_deg: dir,
            switches: String::new(),
            pushes: String::new(),
            bc_baseline: false,
        }
    }

    #[test]
    fn errors_are_per_episode_means_and_the_expert_leads() {
        let eps = vec![
            ep("expert", 90.0, [0.0, 0.5], 2.0),
            ep("vel_gait", 90.0, [0.1, 0.0], 2.0),
            ep("vel_gait", 0.0, [0.5, 0.0], 1.0),
            ep("con", 90.0, [0.0, 0.4], 2.0),
            ep("con", 0.0, [0.3, 0.0], 2.0),
        ];
        let grids = BTreeSet::from(["polar".to_string()]);
        let stats = lateral_stats(&eps, &grids, &PolicyCatalog::new(&BTreeMap::new()));
        let rows = &stats["polar"];
        let names: Vec<&str> = rows.iter().map(|r| r.policy.as_str()).collect();
        assert_eq!(names, ["expert", "con", "vel_gait"]);
        let vg = &rows[2];
        assert!((vg.lateral_error - 0.25).abs() < 1e-12, "{vg:?}");
        assert!((vg.velocity_error - 0.5 * (0.1f64.hypot(0.5))).abs() < 1e-12);
        assert_eq!((vg.survival_rate, vg.directions, vg.episodes), (0.5, 2, 2));
        let con = &rows[1];
        assert!((con.lateral_error - 0.05).abs() < 1e-12);
        assert!((con.velocity_error - 0.15).abs() < 1e-12);
        assert!(lateral_stats(
            &eps,
            &BTreeSet::new(),
            &PolicyCatalog::new(&BTreeMap::new())
        )
        .is_empty());
    }

    #[test]
    fn direction_means_average_seeds_in_direction_order() {
        let mut eps = vec![
            ep("con", 90.0, [0.0, 0.4], 2.0),
            ep("con", 0.0, [0.3, 0.0], 2.0),
            ep("con", 90.0, [0.2, 0.2], 1.0),
        ];
        eps[2].seed = 1;
        let means = direction_means(&eps, "polar", "walk", "con");
        assert_eq!(means.len(), 2);
        assert_eq!(means[0].direction_deg, 0.0);
        assert_eq!(means[1].command, [0.0, 0.5]);
        assert!((means[1].achieved[0] - 0.1).abs() < 1e-12);
        assert!((means[1].achieved[1] - 0.3).abs() < 1e-12);
        assert_eq!((means[1].episodes, means[1].survival_rate), (2, 0.5));
        assert!(direction_means(&eps, "polar", "run", "con").is_empty());
    }
}
