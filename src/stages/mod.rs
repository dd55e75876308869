//! The pipeline's stages (collect, train, eval, plot): typed params and a run function each,
//! registered in order by [`register`].

pub mod collect;
pub mod eval;
pub mod policy_io;
mod seeds;
pub mod table;
pub mod train;

pub use seeds::item_seed;

use crate::engine::stage::StageError;
use crate::engine::Pipeline;

/// Adds every stage of the behaviour-cloning pipeline to `pipeline`, in dependency order.
pub fn register(pipeline: Pipeline) -> Pipeline {
    pipeline
        .stage("collect", collect::instances)
        .stage("train", train::instances)
        .stage("eval", eval::instances)
}
