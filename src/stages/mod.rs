//! The pipeline's stages (collect, train, dagger, eval, plot): typed params and a run function each,
//! registered in order by [`register`].

pub mod code_not_run;
pub mod collect;
pub mod dagger;
pub mod eval;
pub mod eval_outputs;
pub mod eval_shards;
pub mod named;
pub mod plot;
pub mod policy_io;
pub mod report;
pub mod robot_inputs;
pub mod rounds;
mod seeds;
pub mod sim_options;
pub mod table;
pub mod train;
pub mod train_record;

pub use seeds::item_seed;

use crate::config::Resolved;
use crate::engine::stage::{StageError, StageInstance};
use crate::engine::Pipeline;

/// Adds every stage of the behaviour-cloning pipeline to `pipeline`, in dependency order.
pub fn register(pipeline: Pipeline) -> Pipeline {
    pipeline
        .stage("collect", collect::instances)
        .stage("train", train::instances)
        .stage("dagger", dagger::instances)
        .stage("eval", eval::instances)
        .stage("plot", plot_instances)
}

/// One plot instance after every train and eval instance (none without eval grids).
fn plot_instances(
    resolved: &Resolved,
    made: &[StageInstance],
) -> Result<Vec<StageInstance>, StageError> {
    if resolved.config.eval.is_empty() {
        return Ok(Vec::new());
    }
    let mut inst = StageInstance::new("plot", plot::Plot::new(&resolved.config));
    for m in made
        .iter()
        .filter(|m| matches!(m.stage.name(), "train" | "eval"))
    {
        inst = inst.after(m.id.clone());
    }
    Ok(vec![inst])
}
