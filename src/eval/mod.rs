//! Evaluation grids, closed-loop episodes and metrics.
