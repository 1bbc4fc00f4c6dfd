//! The paper's LPPF case (section 2.4: g = 0.05, μ = 1, α from eq. 14, 1 % damping) and
//! the frequency range of its isola, and the time-integration check of an isola, shared by
//! the isola and loci tests.

#![allow(dead_code)]

use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::{FrequencyResponse, FrfOptions};
use nppf_engine::hb::{max_abs, sin_slot, time_value, HbOptions};
use nppf_engine::system::MechanicalSystem;
use nppf_engine::time::{steady_state, Classification, SteadyStateOptions};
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
        ..Default::default()
    }
}

/// Direct time integration started on a stable point of the isola `iso` (2 DOFs, H = 5):
/// asserts that it stays periodic at the harmonic balance's `max |y1|` (to 1e-3);
/// returns that point's `(Ω, max |y1|)` from the integration.
pub fn assert_time_integration_stays(
    sys: &MechanicalSystem,
    iso: &FrequencyResponse,
) -> (f64, f64) {
    let i = (0..iso.points().len())
        .find(|&i| iso.stable(i) == Some(true))
        .expect("a stable isola point");
    assert_time_integration_stays_at(sys, iso, i)
}

/// [`assert_time_integration_stays`] from the stable point of `branch` nearest `omega`.
pub fn assert_time_integration_stays_near(
    sys: &MechanicalSystem,
    branch: &FrequencyResponse,
    omega: f64,
) -> (f64, f64) {
    let i = (0..branch.points().len())
        .filter(|&i| branch.stable(i) == Some(true))
        .min_by(|&a, &b| {
            let d = |i: usize| (branch.points()[i].omega - omega).abs();
            d(a).total_cmp(&d(b))
        })
        .expect("a stable point");
    assert_time_integration_stays_at(sys, branch, i)
}

/// [`assert_time_integration_stays`] from point `i` of `branch`.
pub fn assert_time_integration_stays_at(
    sys: &MechanicalSystem,
    branch: &FrequencyResponse,
    i: usize,
) -> (f64, f64) {
    let q = &branch.points()[i];
    assert_eq!(branch.stable(i), Some(true), "point {i} is stable");
    let state: Vec<f64> = (0..2)
        .map(|d| time_value(&q.x, 2, 5, d, 0.0))
        .chain((0..2).map(|d| {
            (1..=5)
                .map(|k| k as f64 * q.omega * q.x[sin_slot(k) * 2 + d])
                .sum()
        }))
        .collect();
    let st = steady_state(sys, q.omega, &state, &SteadyStateOptions::default()).unwrap();
    assert_eq!(st.classification, Classification::Periodic, "point {i}");
    let hb = max_abs(&q.x, 2, 5, 0);
    assert!(
        (st.max_abs[0] - hb).abs() < 1e-3 * hb,
        "time {} vs HB {hb}",
        st.max_abs[0]
    );
    (q.omega, st.max_abs[0])
}
