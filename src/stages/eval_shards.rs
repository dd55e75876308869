//! Sharded evaluation (`[[eval]] shards = N`): a grid's episodes split into N contiguous
//! blocks, each run by its own eval instance (`<id>/shard<i>`, stage `eval_shard`), and one
//! merge under the unsharded id (stage `eval`) that concatenates them in order and writes what
//! an unsharded eval writes. Every episode's draws derive from its index in the grid, never
//! from the instance that runs it, so the merged outputs are byte-identical to the unsharded
//! ones; consumers (plot, report) see only the merge.

use std::ops::Range;
use std::path::Path;

use serde::Serialize;

use crate::config::schema::EvalGrid;
use crate::engine::stage::{params_json, Stage, StageContext, StageError, Summary};
use crate::stages::code_not_run::no_expert_no_physics;

use super::eval::EvalParams;
use super::eval_outputs::write_eval_outputs;
use super::table::{load_episodes, Episode};

/// Stage name of one shard: not `eval`, so that only the merge counts as an eval downstream.
pub const SHARD_STAGE: &str = "eval_shard";

/// Which block of a grid's episodes an instance runs: shard `index` of `of`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Shard {
    /// 0-based shard index.
    pub index: u32,
    /// Number of shards.
    pub of: u32,
}

impl Shard {
    /// The `of` shards of a grid, in order.
    pub fn all(of: u32) -> Vec<Shard> {
        (0..of).map(|index| Shard { index, of }).collect()
    }

    /// The episode indices of this shard among `n`: contiguous, in order, sizes differing by at
    /// most one, together exactly `0..n`.
    pub fn range(&self, n: usize) -> Range<usize> {
        let (i, k) = (self.index as usize, self.of.max(1) as usize);
        (i * n / k)..((i + 1) * n / k)
    }

    /// The instance id of this shard of the eval `id`.
    pub fn id(&self, id: &str) -> String {
        format!("{id}/shard{}", self.index)
    }
}

/// The merge's key params: the unsharded eval's (they name the controller, so that `why`
/// reads the same keys as for an unsharded eval) and the shard count.
#[derive(Debug, Clone, Serialize)]
pub struct MergeParams {
    #[serde(flatten)]
    eval: EvalParams,
    merged_shards: usize,
}

/// The merge of one controller's shards on one grid.
pub struct EvalMerge {
    params: MergeParams,
    grid: String,
    episodes: usize,
    shards: u32,
}

impl EvalMerge {
    /// The merge of `shards` of `grid`, for the eval whose unsharded params are `eval`.
    pub fn new(eval: EvalParams, grid: &EvalGrid, shards: &[Shard]) -> Self {
        Self {
            params: MergeParams {
                eval,
                merged_shards: shards.len(),
            },
            grid: grid.name.clone(),
            episodes: grid.episode_count(),
            shards: shards.len() as u32,
        }
    }
}

impl Stage for EvalMerge {
    fn name(&self) -> &str {
        "eval"
    }

    fn version(&self) -> u32 {
        1
    }

    fn params(&self) -> serde_json::Value {
        params_json(&self.params)
    }

    fn modules(&self) -> Vec<String> {
        // The engine derives every file this one reaches (engine::source_graph).
        vec![file!().to_string()]
    }

    fn modules_not_run(&self) -> Vec<String> {
        // Merging reads tables; it never steps a robot or asks an expert.
        no_expert_no_physics()
    }

    fn run(&self, ctx: &StageContext<'_>, out: &Path) -> Result<Summary, StageError> {
        let dirs: Vec<_> = ctx
            .upstream_of(SHARD_STAGE)
            .map(|u| u.dir.clone())
            .collect();
        if dirs.len() != self.shards as usize {
            return Err(format!(
                "merge of grid `{}` expects {} shards upstream, found {}",
                self.grid,
                self.shards,
                dirs.len()
            )
            .into());
        }
        let mut episodes: Vec<Episode> = Vec::with_capacity(self.episodes);
        for dir in &dirs {
            episodes.extend(load_episodes(dir)?);
        }
        if episodes.len() != self.episodes {
            return Err(format!(
                "shards of grid `{}` hold {} episodes, the grid has {}",
                self.grid,
                episodes.len(),
                self.episodes
            )
            .into());
        }
        let first = episodes
            .first()
            .ok_or_else(|| format!("grid `{}` has no episodes", self.grid))?;
        let (policy, seed) = (first.policy.clone(), first.seed);
        if let Some(e) = episodes
            .iter()
            .find(|e| e.grid != self.grid || e.policy != policy || e.seed != seed)
        {
            return Err(format!(
                "shards of grid `{}` disagree: {}/{}/seed{} next to {}/{policy}/seed{seed}",
                self.grid, e.grid, e.policy, e.seed, self.grid
            )
            .into());
        }
        write_eval_outputs(out, &self.grid, &policy, seed, &episodes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_cover_every_episode_once_in_order() {
        for n in [1usize, 2, 7, 221, 300] {
            for of in 1..=7u32.min(n as u32) {
                let ranges: Vec<Range<usize>> = Shard::all(of).iter().map(|s| s.range(n)).collect();
                assert_eq!(ranges[0].start, 0);
                assert_eq!(ranges.last().map(|r| r.end), Some(n));
                for w in ranges.windows(2) {
                    assert_eq!(w[0].end, w[1].start, "n {n}, {of} shards");
                }
                let sizes: Vec<usize> = ranges.iter().map(|r| r.len()).collect();
                let (lo, hi) = (sizes.iter().min(), sizes.iter().max());
                assert!(
                    hi.zip(lo).is_some_and(|(h, l)| h - l <= 1 && *l >= 1),
                    "{sizes:?}"
                );
            }
        }
    }
}
