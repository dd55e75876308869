//! MLP policies: normalisation, behaviour-cloning training, checkpoints, closed-loop inference.
