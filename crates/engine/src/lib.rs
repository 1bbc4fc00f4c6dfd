//! General engine for periodic and transient responses of nonlinear mechanical systems
//! `M q'' + C q' + K q + f_nl(q, q') = f cos(Ω t)`.
//!
//! Nothing here knows about PPF controllers: the PPF model (`nppf-ppf`) is one user.
//!
//! | module | what |
//! |---|---|
//! | [`system`] | the N-DOF second-order system and its nonlinear elements, shared by every solver |
//! | [`elements`] | the nonlinear element laws: saturation, gap, friction, dampers, Jenkins (one file per family) |
//! | [`hb`] | multi-harmonic balance: Fourier layout, AFT, residual and analytic Jacobian |
//! | [`continuation`] | pseudo-arclength continuation in Ω (of any [`continuation::Balance`]) |
//! | [`condensed`] | condensed harmonic balance of a sparse system: the linear DOFs eliminated exactly per harmonic |
//! | [`sparse`] | sparse matrices and the sparse system with local nonlinearities |
//! | [`matrix_market`] | Matrix Market coordinate files |
//! | [`modal`] | lowest modes of large sparse structures (shift-invert Lanczos) |
//! | [`stability`] | Floquet exponents and multipliers (Hill's method; on a reduced model at large `N`) |
//! | [`frf`] | all of it in one call: a frequency response with stability and bifurcations |
//! | [`bifurcation`] | detection and location of folds, Neimark-Sacker, period-doubling and branch points |
//! | [`branching`] | branch switching: the branch crossing a continued one at a branch point |
//! | [`locus`] | fold and Neimark-Sacker points continued in two parameters (Ω and a parameter the system is affine in) |
//! | [`time`] | explicit adaptive time integration (DOP853) |
//! | [`signal`] | spectra, dominant frequencies, envelopes, FRF estimation from sampled signals |
//! | [`isola`] | closed branches detached from the main branch, from candidate solutions at probe frequencies |
//! | [`deflation`] | every solution at one frequency by deflated Newton; isolas of general systems |
//! | [`poly`] | real roots of real polynomials |
//! | [`linalg`] | small dense helpers for allocation-free hot loops |
//! | [`text`] | numbers in messages, to six significant digits |
//! | [`interrupt`] | stopping a long computation from outside (a token polled by every loop) |

pub mod bifurcation;
pub mod branching;
pub mod condensed;
pub mod continuation;
pub mod deflation;
pub mod elements;
pub mod error;
pub mod frf;
pub mod hb;
pub mod interrupt;
pub mod isola;
pub mod linalg;
pub mod locus;
pub mod matrix_market;
pub mod modal;
pub mod poly;
pub mod signal;
pub mod sparse;
pub mod stability;
pub mod system;
pub mod text;
pub mod time;

pub use error::EngineError;
/// The matrix types of the public API.
pub use nalgebra;
