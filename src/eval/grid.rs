//! Expanding an `[[eval]]` grid into episodes: gaits × vx × vy × repeats, each with its own
//! deterministic gait-switch schedule and pushes.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::schema::{EvalGrid, Pushes};
use crate::sim::{random_pushes, Push};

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
    /// Repeat index within the cell.
    pub episode: u32,
    /// Episode length T_max, s.
    pub seconds: f64,
    /// Gait switches (time, gait), in time order.
    pub switches: Vec<(f64, String)>,
    /// Pushes on the base.
    pub pushes: Vec<Push>,
}

/// Every episode of `grid`, in a fixed order. `base_link` receives the pushes.
pub fn expand_grid(grid: &EvalGrid, base_link: &str) -> Vec<EpisodeSpec> {
    let mut out = Vec::new();
    let seed = grid.switching.as_ref().map(|s| s.seed).unwrap_or(0);
    for gait in &grid.gaits {
        for &vx in &grid.vx.values() {
            for &vy in &grid.vy.values() {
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
                        vx: round(vx),
                        vy: round(vy),
                        episode,
                        seconds: grid.duration_s,
                        switches,
                        pushes,
                    });
                }
            }
        }
    }
    out
}

/// Grid values come from repeated additions; snap them to 1e-9 so cells compare equal.
fn round(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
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

/// The grid's random pushes on `link` (see [`random_pushes`]).
pub fn push_schedule(
    p: &Pushes,
    link: &str,
    t0: f64,
    t_end: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<Push> {
    random_pushes(link, p.probability, p.force_n, p.duration_s, t0, t_end, rng)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::schema::{Sweep, Switching};

    fn grid() -> EvalGrid {
        EvalGrid {
            name: "g".into(),
            gaits: vec!["trot".into(), "jump".into()],
            vx: Sweep::Range {
                from: -0.4,
                to: 1.2,
                step: 0.1,
            },
            vy: Sweep::Range {
                from: -0.6,
                to: 0.6,
                step: 0.1,
            },
            duration_s: 10.0,
            switching: Some(Switching {
                times_per_episode: 3,
                seed: 4,
            }),
            pushes: None,
            episodes_per_cell: 1,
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
}
