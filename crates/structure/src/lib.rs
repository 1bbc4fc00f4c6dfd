//! A PPF or NPPF controller designed for one mode of a multi-mode structure and checked on
//! the whole structure (issue 14): the paper tunes on one mode identified as a
//! single-DOF oscillator (section 3); this crate builds that oscillator from a
//! finite-element model, tunes the controller on it (eq. 4-37, `nppf-ppf`) and couples it
//! to every mode that matters, so the targeted peak, the other modes (spillover) and the
//! closed-loop stability margin are computed rather than assumed.
//!
//! | module | what |
//! |---|---|
//! | [`beam`] | Euler-Bernoulli cantilever, Hermite cubic elements, consistent mass, tip mass |
//! | [`modes`] | natural frequencies, mass-normalised shapes, modal mass and stiffness at a point |
//! | [`structure`] | the structure with its actuator, sensor, cubic stiffness, gain and levels |
//! | [`file`](mod@file) | the structure file (TOML), every key checked |
//! | [`testbed`] | the paper's test bed as a beam, fitted to Table 1 |
//! | [`closed_loop`] | the modal model with static correction, the controller coupled to it, as an engine system; closed-loop eigenvalues |
//! | [`design`] | tuning on mode R and the check on the whole structure |

pub mod beam;
pub mod closed_loop;
pub mod design;
pub mod error;
pub mod file;
pub mod modes;
pub mod structure;
pub mod testbed;

pub use error::StructureError;
