//! Expanding an `[[eval]]` grid into episodes: gaits × commands × repeats, each with its own
//! deterministic gait-switch schedule and pushes. Commands are vx × vy (cartesian grids) or
//! speed × direction (polar grids, v = s·(cos θ, sin θ)), in that nesting order.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::schema::{CommandAxes, EvalGrid, PushDirectionKind, PushPer, Pushes};
use crate::sim::{random_pushes, Push, PushDirection, PushDistribution, PushRate};

use super::command_polar::round_to_grid as round;
pub use super::command_polar::{cartesian_of, polar_of};

/// One evaluation episode of a grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSpec {
    /// Grid name.
    pub grid: String,
    /// Gait at the start.
    pub gait: String,
    /// Commanded forward velocity, m/s.
    pub vx: f64,
    /// Commanded lateral velocity, m/s.
    pub vy: f64,
    /// Commanded speed ‖(vx, vy)‖, m/s.
    pub speed: f64,
    /// Commanded direction, degrees counter-clockwise from +x: as configured on a polar grid,
    /// atan2(vy, vx) in [0, 360) on a cartesian one (0 for a zero command).
    pub direction_deg: f64,
    /// Repeat index within the cell.
    pub episode: u32,
    /// Episode length T_max, s.
    pub seconds: f64,
    /// Gait switches (time, gait), in time order.
    pub switches: Vec<(f64, String)>,
    /// Pushes on the base.
    pub pushes: Vec<Push>,
}

/// One commanded velocity of a grid: (vx, vy, speed, direction_deg).
type Command = (f64, f64, f64, f64);

/// The commands of `grid` in expansion order (outer axis first), rounded like the grid values.
pub fn grid_commands(grid: &EvalGrid) -> Vec<Command> {
    match grid.axes() {
        CommandAxes::Cartesian { vx, vy } => vx
            .iter()
            .flat_map(|&x| {
                vy.iter().map(move |&y| {
                    let (x, y) = (round(x), round(y));
                    let (speed, dir) = polar_of(x, y);
                    (x, y, speed, dir)
                })
            })
            .collect(),
        CommandAxes::Polar {
            speed,
            direction_deg,
        } => speed
            .iter()
            .flat_map(|&s| {
                direction_deg.iter().map(move |&d| {
                    let (vx, vy) = cartesian_of(s, d);
                    (vx, vy, round(s), round(d))
                })
            })
            .collect(),
    }
}

/// Every episode of `grid`, in a fixed order. `base_link` receives the pushes.
pub fn expand_grid(grid: &EvalGrid, base_link: &str) -> Vec<EpisodeSpec> {
    let mut out = Vec::new();
    let seed = grid.switching.as_ref().map(|s| s.seed).unwrap_or(0);
    let commands = grid_commands(grid);
    for gait in &grid.gaits {
        for &(vx, vy, speed, direction_deg) in &commands {
            for episode in 0..grid.episodes_per_cell {
                let index = out.len() as u64;
                let mut rng =
                    ChaCha8Rng::seed_from_u64(seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15));
                let switches = match &grid.switching {
                    Some(s) => switch_schedule(
                        &grid.gaits,
                        gait,
                        s.times_per_episode,
                        grid.duration_s,
                        &mut rng,
                    ),
                    None => Vec::new(),
                };
                let pushes = match &grid.pushes {
                    Some(p) => push_schedule(p, base_link, 0.0, grid.duration_s, &mut rng),
                    None => Vec::new(),
                };
                out.push(EpisodeSpec {
                    grid: grid.name.clone(),
                    gait: gait.clone(),
                    vx,
                    vy,
                    speed,
                    direction_deg,
                    episode,
                    seconds: grid.duration_s,
                    switches,
                    pushes,
                });
            }
        }
    }
    out
}

/// `n` switches at sorted uniform times in [1 s, T − 1 s], each to a gait other than the one
/// running (when the grid has more than one).
pub fn switch_schedule(
    gaits: &[String],
    start: &str,
    n: u32,
    seconds: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<(f64, String)> {
    let lo = 1.0f64.min(seconds / 2.0);
    let hi = (seconds - 1.0).max(lo);
    let mut times: Vec<f64> = (0..n).map(|_| lo + (hi - lo) * rng.gen::<f64>()).collect();
    times.sort_by(f64::total_cmp);
    let mut current = start.to_string();
    let mut out = Vec::new();
    for t in times {
        let others: Vec<&String> = gaits.iter().filter(|g| **g != current).collect();
        let next = if others.is_empty() {
            current.clone()
        } else {
            others[rng.gen_range(0..others.len())].clone()
        };
        out.push((t, next.clone()));
        current = next;
    }
    out
}

/// The push distribution a `[rollout.pushes]` or `[eval.pushes]` table declares.
pub fn push_distribution(p: &Pushes) -> PushDistribution {
    PushDistribution {
        rate: match p.per {
            PushPer::Second => PushRate::PerSecond(p.probability),
            PushPer::Rollout => PushRate::PerEpisode(p.probability),
        },
        force_n: p.force_n.range(),
        duration_s: p.duration_s.range(),
        direction: match p.direction {
            PushDirectionKind::Horizontal => PushDirection::Horizontal,
            PushDirectionKind::ThreeD => PushDirection::Spherical,
        },
    }
}

/// Random pushes on `link` between `t0` and `t_end` as `p` declares them (see
/// [`random_pushes`]).
pub fn push_schedule(
    p: &Pushes,
    link: &str,
    t0: f64,
    t_end: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<Push> {
    random_pushes(link, &push_distribution(p), t0, t_end, rng)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::schema::{Sweep, Switching};

    fn grid() -> EvalGrid {
        EvalGrid {
            name: "g".into(),
            gaits: vec!["trot".into(), "jump".into()],
            vx: Some(Sweep::Range {
                from: -0.4,
                to: 1.2,
                step: 0.1,
            }),
            vy: Some(Sweep::Range {
                from: -0.6,
                to: 0.6,
                step: 0.1,
            }),
            speed: None,
            direction_deg: None,
            duration_s: 10.0,
            switching: Some(Switching {
                times_per_episode: 3,
                seed: 4,
            }),
            pushes: None,
            episodes_per_cell: 1,
            shards: 1,
        }
    }

    #[test]
    fn the_paper_grid_has_221_cells_per_gait() {
        let eps = expand_grid(&grid(), "base");
        assert_eq!(eps.len(), 2 * 221);
        assert!(eps.iter().any(|e| e.vx == 1.2 && e.vy == -0.6));
        assert!(
            eps.iter().any(|e| e.vx == 0.0 && e.vy == 0.0),
            "0.0 is hit exactly after rounding"
        );
    }

    #[test]
    fn cartesian_episodes_keep_the_gait_vx_vy_order() {
        let eps = expand_grid(&grid(), "base");
        let mut expected = Vec::new();
        for gait in ["trot", "jump"] {
            for i in 0..=16 {
                for j in 0..=12 {
                    expected.push((
                        gait,
                        round(-0.4 + i as f64 * 0.1),
                        round(-0.6 + j as f64 * 0.1),
                    ));
                }
            }
        }
        let got: Vec<(&str, f64, f64)> =
            eps.iter().map(|e| (e.gait.as_str(), e.vx, e.vy)).collect();
        assert_eq!(got, expected);
        for e in &eps {
            let (s, d) = (e.speed, e.direction_deg);
            assert!((s - e.vx.hypot(e.vy)).abs() < 1e-9);
            assert!((0.0..360.0).contains(&d), "{d}");
            if s > 0.0 {
                let (x, y) = cartesian_of(s, d);
                assert!((x - e.vx).abs() < 1e-8 && (y - e.vy).abs() < 1e-8, "{e:?}");
            }
        }
        let back = eps.iter().find(|e| e.vx == -0.4 && e.vy == 0.0).unwrap();
        assert_eq!((back.speed, back.direction_deg), (0.4, 180.0));
        let right = eps.iter().find(|e| e.vx == 0.0 && e.vy == -0.6).unwrap();
        assert_eq!(right.direction_deg, 270.0);
    }

    fn polar_grid() -> EvalGrid {
        EvalGrid {
            vx: None,
            vy: None,
            speed: Some(Sweep::List(vec![0.5])),
            direction_deg: Some(Sweep::Range {
                from: 0.0,
                to: 350.0,
                step: 10.0,
            }),
            gaits: vec!["walk".into()],
            switching: None,
            ..grid()
        }
    }

    #[test]
    fn a_polar_grid_commands_every_10_degrees_at_half_a_metre_per_second() {
        let eps = expand_grid(&polar_grid(), "base");
        assert_eq!(eps.len(), 36);
        for (i, e) in eps.iter().enumerate() {
            let theta = (10.0 * i as f64).to_radians();
            assert_eq!(e.direction_deg, 10.0 * i as f64);
            assert_eq!(e.speed, 0.5);
            assert!((e.vx - 0.5 * theta.cos()).abs() < 1e-9, "{e:?}");
            assert!((e.vy - 0.5 * theta.sin()).abs() < 1e-9, "{e:?}");
            assert!(e.switches.is_empty());
        }
        // Cardinal directions are exact (and never -0, which would print as "-0").
        let at = |d: f64| eps.iter().find(|e| e.direction_deg == d).unwrap();
        for (d, vx, vy) in [
            (0.0, 0.5, 0.0),
            (90.0, 0.0, 0.5),
            (180.0, -0.5, 0.0),
            (270.0, 0.0, -0.5),
        ] {
            let e = at(d);
            assert_eq!((e.vx, e.vy), (vx, vy), "{d}°");
            assert!(e.vx.is_sign_positive() || e.vx != 0.0);
            assert!(e.vy.is_sign_positive() || e.vy != 0.0);
        }
        let e = at(30.0);
        assert_eq!((e.vx, e.vy), (round(0.5 * 3f64.sqrt() / 2.0), 0.25));
    }

    #[test]
    fn polar_grids_nest_speed_outside_direction_and_repeat_inside() {
        let g = EvalGrid {
            speed: Some(Sweep::List(vec![0.2, 0.4])),
            direction_deg: Some(Sweep::List(vec![0.0, 90.0])),
            episodes_per_cell: 2,
            ..polar_grid()
        };
        let got: Vec<(f64, f64, u32)> = expand_grid(&g, "base")
            .iter()
            .map(|e| (e.speed, e.direction_deg, e.episode))
            .collect();
        let mut want = Vec::new();
        for s in [0.2, 0.4] {
            for d in [0.0, 90.0] {
                for k in 0..2 {
                    want.push((s, d, k));
                }
            }
        }
        assert_eq!(got, want);
        assert_eq!(g.episode_count(), got.len());
        for grid in [grid(), polar_grid()] {
            assert_eq!(grid.episode_count(), expand_grid(&grid, "base").len());
        }
    }

    #[test]
    fn switch_schedules_are_deterministic_and_change_gait() {
        let a = expand_grid(&grid(), "base");
        let b = expand_grid(&grid(), "base");
        assert_eq!(a, b);
        for e in &a {
            assert_eq!(e.switches.len(), 3);
            let mut current = e.gait.clone();
            for (t, g) in &e.switches {
                assert!((1.0..=9.0).contains(t));
                assert_ne!(*g, current);
                current = g.clone();
            }
        }
    }

    #[test]
    fn push_tables_accept_scalars_as_before_and_ranges_as_upstream() {
        let old: Pushes =
            toml::from_str("probability = 0.05\nforce_n = 2.0\nduration_s = 0.125").unwrap();
        let d = push_distribution(&old);
        assert_eq!(d.rate, PushRate::PerSecond(0.05));
        assert_eq!((d.force_n, d.duration_s), ([2.0, 2.0], [0.125, 0.125]));
        assert_eq!(d.direction, PushDirection::Horizontal);
        let upstream: Pushes = toml::from_str(
            "probability = 0.5\nper = \"rollout\"\nforce_n = [0.0, 10.0]\n\
             duration_s = [0.0, 0.25]\ndirection = \"3d\"",
        )
        .unwrap();
        let d = push_distribution(&upstream);
        assert_eq!(d.rate, PushRate::PerEpisode(0.5));
        assert_eq!((d.force_n, d.duration_s), ([0.0, 10.0], [0.0, 0.25]));
        assert_eq!(d.direction, PushDirection::Spherical);
        assert!(toml::from_str::<Pushes>("direction = \"sideways\"").is_err());
        assert!(toml::from_str::<Pushes>("force_n = [1.0]").is_err());
    }
}
