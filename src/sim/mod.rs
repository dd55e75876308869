//! rapier3d simulation of a robot on flat ground: actuation, state readout, contacts, pushes, termination.
