//! Figures drawn with plotters.
