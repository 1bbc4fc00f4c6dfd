//! The Duffing oscillator with an LPPF or NPPF controller: the model of the paper
//! (eq. 1-6), its H-infinity tuning (eq. 7-37) and its use of the general engine.
//!
//! | module | what |
//! |---|---|
//! | [`model`] | dimensional plant, controller and excitation; normalisation (eq. 4); Table 1 |
//! | [`config`] | the TOML description of a design input |
//! | [`tuning`] | fixed-point LPPF tuning (eq. 7-20), exact minimax, NPPF beta (eq. 21-37) |
//! | [`performance`] | what a design achieves at every level: from rest and worst case (isolas) |
//! | [`system`] | the normalised system (eq. 5-6) for the engine's solvers |

pub mod config;
pub mod error;
pub mod isola;
pub mod loci;
pub mod model;
pub mod one_term;
pub mod performance;
pub mod system;
pub mod tuning;

pub use error::PpfError;
