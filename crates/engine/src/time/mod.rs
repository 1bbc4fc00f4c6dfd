//! Direct time integration (to be filled).
