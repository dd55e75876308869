//! The pipeline's stages (collect, train, eval, plot): typed params and a run function each.

pub mod plot;
pub mod report;
