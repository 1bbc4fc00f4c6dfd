//! The virtual test bed of section 3: the experiment as a sampled-data simulation.
//!
//! The beam's first mode (Table 1) is driven by one voice-coil actuator whose command,
//! computed at the loop rate (10 kHz) from the sampled tip displacement and held between
//! samples, sums the four contributions of Figure 7: (i) the disturbance, (ii) the
//! artificial cubic spring `-k3 x^3`, (iii) the negative-damping loop `+g_neg x'` and
//! (iv) the control force `g1 h(x)` of the discrete compensator of `nppf-controller`.
//! The controller is tuned by the code of section 2 (`nppf-ppf`).
//!
//! | item | what |
//! |---|---|
//! | [`config`] | the bed: plant, switches, sensor, controller tuning ([`BedConfig`], [`Tuning`]) |
//! | [`TestBed`] | the loop itself ([`TestBed::simulate`] for any disturbance) |
//! | [`white_noise`] | section 3.1, Figures 8-9: band-limited noise, Welch H1 receptance |
//! | [`sweep`] | section 3.2, Figures 10-13(b): 4-15 Hz sweeps, envelope, jumps |
//! | [`sine`] | Figure 13(c): fixed-frequency excitation, dominant frequencies |
//!
//! # Modelling choices
//!
//! - **Plant**: `m1 x'' + c x' + k_t x = F` with the inherent damping
//!   `c = g_neg + 2 zeta sqrt(k_t m1)` (Table 1's `g_neg = 0.6` read as N s/m), so the
//!   negative-damping loop leaves the identified 1 %. It is linear, and every force
//!   through the actuator is held over a sample, so it is discretised *exactly* (zero-order
//!   hold, matrix exponential computed once): four multiply-adds per sample, exact to
//!   rounding; a test checks it against DOP853 across the whole nonlinear loop (1e-9).
//! - **Several modes** ([`PlantModel::Modes`]): a structure in mass-normalised modal
//!   coordinates, each mode its own exact ZOH block, the force entering mode r with the
//!   shape's value at the actuator, the sensor reading the sum plus a residual
//!   flexibility; with one mode it is the plant above (tested to 1e-12). The CLI builds
//!   it from `builtin:testbed-beam` (`nppf testbed ... --model beam`).
//! - **Loop timing**: at `t_n` the sensor reads `x(t_n)` (plus optional Gaussian noise,
//!   then an optional ADC), the command is computed and held on `[t_n, t_{n+1})`: no
//!   computation delay beyond the hold itself.
//! - **Negative damping**: `x'` is the backward difference of the measurement (optionally
//!   low-passed); its half-sample lag changes the damping by a factor `1 - 1.5e-5`.
//! - **Controller**: the discrete compensator of `nppf-controller` (prewarped Tustin,
//!   Figure 7's cubic loop solved per sample), tuned by `nppf-ppf`: `mu = 1` (eq. 11),
//!   `alpha_opt` (eq. 14), `beta` from eq. (37) as printed or from eq. (36)
//!   ([`BetaRule`]), `kappa` from eq. (4). For Table 1 that gives `alpha = 0.1382` and
//!   `kappa = 1.78e15` (printed: 0.1391 and 1.8283e15; NOTES.md).
//! - **Noise**: seeded xoshiro256++ with Box-Muller; runs are repeatable.
//!
//! # One call per test
//!
//! Build a bed ([`TestBed::table1`], or [`BedConfig::from_setup`] for a configuration
//! file's [`nppf_ppf::model::Setup`], then [`TestBed::new`]), and call one of
//! [`TestBed::white_noise`], [`TestBed::sweep`], [`TestBed::sine`] with its options
//! (each `Default` is the paper's test) and a progress callback `FnMut(f64)` (fraction
//! done). Each returns the recorded [`Signals`] (for CSV), the derived curve (H1
//! estimate, envelope) and a `summary` that derives `serde::Serialize` for the JSON
//! report. Runs allocate their output buffers once and nothing per sample.
//!
//! ```no_run
//! use nppf_testbed::{ControllerKind, TestBed, sweep::SweepOptions};
//! let bed = TestBed::table1(ControllerKind::Nppf).unwrap();
//! let result = bed.sweep(&SweepOptions { force: 16.5e-3, ..Default::default() }, |_| {}).unwrap();
//! println!("{:?}", result.summary);
//! ```

mod bed;
pub mod config;
pub mod error;
mod filter;
mod peaks;
mod plant;
mod rng;
pub mod sine;
pub mod sweep;
pub mod white_noise;

pub use bed::BedSummary;
pub use bed::{Signals, TestBed, MAX_SAMPLES, MIN_FORCE};
pub use config::{
    BedConfig, BetaRule, Branches, ControllerConfig, ControllerKind, ModalPlant, PlantMode,
    PlantModel, Tuning,
};
pub use error::TestbedError;
pub use peaks::{fine_grid, local_maxima, Peak};
