//! Plots (to be filled).
