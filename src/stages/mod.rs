//! The pipeline's stages (collect, train, eval, plot): typed params and a run function each.
