//! The paper's LPPF case (section 2.4: g = 0.05, μ = 1, α from eq. 14, 1 % damping) and
//! the frequency range of its isola, shared by the isola and loci tests.

#![allow(dead_code)]

use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::FrfOptions;
use nppf_engine::hb::HbOptions;
use nppf_ppf::model::Normalised;

/// The LPPF at `delta`, α from eq. (14) written out.
pub fn lppf(delta: f64) -> Normalised {
    let g: f64 = 0.05;
    Normalised {
        omega_1: 1.0,
        mu: 1.0,
        g,
        delta,
        beta: 0.0,
        alpha: (3.0 * g / (4.0 * (2.0 - g))).sqrt(),
        zeta: 0.01,
    }
}

/// H = 5, Ω from 0.6 to 2.4, with stability.
pub fn options() -> FrfOptions {
    FrfOptions {
        hb: HbOptions::default(),
        continuation: ContinuationOptions {
            omega_start: 0.6,
            omega_end: 2.4,
            ..Default::default()
        },
        skip_stability: false,
    }
}
