//! The virtual test bed of section 3 (to be filled).
