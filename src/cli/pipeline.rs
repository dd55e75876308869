//! The one place where the real stages are registered.
//!
//! To plug a stage in: implement `gaitlab::engine::Stage` for its typed params (in
//! `src/stages/`), then add a factory here, in dependency order. A factory receives the
//! resolved experiment and the instances made by earlier factories (to name its upstream):
//!
//! ```text
//! Pipeline::new()
//!     .stage("collect", crate::stages::collect::instances)
//!     .stage("train", crate::stages::train::instances)   // one per goal x seed, after "collect"
//!     .stage("eval", crate::stages::eval::instances)     // one per policy x grid
//!     .stage("plot", crate::stages::plot::instances)     // after every eval
//! ```
//!
//! Until a factory is registered, every command that needs the graph fails with
//! "no stages registered for this experiment kind".

use crate::engine::Pipeline;

/// The pipeline `gaitlab` and `cargo xtask` run.
pub fn pipeline() -> Pipeline {
    crate::stages::register(Pipeline::new())
}
