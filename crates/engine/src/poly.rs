//! Real roots of real polynomials (to be filled).
