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

pub use bed::{Signals, TestBed, MAX_SAMPLES};
pub use config::{BedConfig, BetaRule, Branches, ControllerConfig, ControllerKind, Tuning};
pub use error::TestbedError;
pub use peaks::Peak;
