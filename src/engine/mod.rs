//! Stage graph, content-addressed keys, cache store, locks and the run/plan/diff/why commands.
