//! The Duffing oscillator with an LPPF or NPPF controller: the model of the paper
//! (eq. 1-6), its H-infinity tuning (eq. 7-37) and its use of the general engine.

pub mod system;
