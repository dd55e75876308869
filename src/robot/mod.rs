//! Robot descriptions and rigid-body kinematics and dynamics (our own model, in f64).
