//! The pipeline the CLI runs: the real stages as `stages::register` lists them (collect,
//! train, eval, plot, in dependency order). A new stage is added there, not here.

use crate::engine::Pipeline;

/// The pipeline `gaitlab` and `cargo xtask` run.
pub fn pipeline() -> Pipeline {
    crate::stages::register(Pipeline::new())
}
