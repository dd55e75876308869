//! Experiment configuration: schema, loading with extends and --set, error spans.
