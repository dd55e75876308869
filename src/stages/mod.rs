//! The pipeline's stages (collect, train, eval, plot): typed params and a run function each,
//! registered in order by [`register`].

pub mod collect;
mod seeds;

pub use seeds::item_seed;

use crate::engine::Pipeline;

/// Adds every stage of the behaviour-cloning pipeline to `pipeline`, in dependency order.
pub fn register(pipeline: Pipeline) -> Pipeline {
    pipeline.stage("collect", collect::instances)
}
