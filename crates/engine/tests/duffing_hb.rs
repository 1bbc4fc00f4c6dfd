//! The harmonic-balance engine on the Duffing oscillator `q'' + 2ζ q' + q + γ q³ = F cos Ωt`
//! against the closed form of its one-term balance.

mod support;

use nppf_engine::bifurcation::BifurcationKind;
use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::{frequency_response, FrfOptions};
use nppf_engine::hb::{amplitude_h1, max_abs, HbOptions};
use nppf_engine::system::MechanicalSystem;

const ZETA: f64 = 0.05;
const GAMMA: f64 = 0.5;
const FORCE: f64 = 0.3;

fn duffing() -> MechanicalSystem {
    support::duffing(ZETA, GAMMA, FORCE)
}

fn options(harmonics: usize) -> FrfOptions {
    FrfOptions {
        hb: HbOptions {
            harmonics,
            time_samples: None,
        },
        continuation: ContinuationOptions {
            omega_start: 0.5,
            omega_end: 2.5,
            ..Default::default()
        },
        skip_stability: false,
        ..Default::default()
    }
}

/// One-term balance: G(u, w) = u [(1 − w + c u)² + 4 ζ² w] − F², u = A², w = Ω², c = 3γ/4.
fn closed_form(u: f64, w: f64) -> f64 {
    let c = 0.75 * GAMMA;
    u * ((1.0 - w + c * u).powi(2) + 4.0 * ZETA * ZETA * w) - FORCE * FORCE
}

/// ∂G/∂u, which vanishes at the folds (turning points in Ω).
fn closed_form_du(u: f64, w: f64) -> f64 {
    let c = 0.75 * GAMMA;
    let d = 1.0 - w + c * u;
    d * d + 4.0 * ZETA * ZETA * w + 2.0 * c * u * d
}

#[test]
fn one_harmonic_matches_the_closed_form_through_both_folds() {
    let sys = duffing();
    let frf = frequency_response(&sys, &options(1), |_| {}).unwrap();
    assert!(
        frf.branch.termination.is_complete(),
        "{:?}",
        frf.branch.termination
    );
    let pts = frf.points();
    assert!(pts.len() > 20);
    for p in pts {
        let a = amplitude_h1(&p.x, 1, 0);
        let g = closed_form(a * a, p.omega * p.omega);
        assert!(
            g.abs() < 1e-9 * FORCE * FORCE,
            "Omega {} A {a}: G = {g}",
            p.omega
        );
    }
    // The branch goes up in Ω, back down between the folds, and up again.
    let folds: Vec<_> = frf
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::Fold)
        .collect();
    assert_eq!(folds.len(), 2, "{:?}", frf.bifurcations);
    for f in &folds {
        let a = amplitude_h1(&f.x, 1, 0);
        let (u, w) = (a * a, f.omega * f.omega);
        assert!(closed_form(u, w).abs() < 1e-9);
        assert!(
            closed_form_du(u, w).abs() < 1e-6,
            "fold at {}: dG/du = {}",
            f.omega,
            closed_form_du(u, w)
        );
    }
    let (hi, lo) = (
        folds[0].omega.max(folds[1].omega),
        folds[0].omega.min(folds[1].omega),
    );
    // Between the folds along the path, the middle branch is unstable; outside, stable.
    let first_fold = folds[0].after_point;
    let second_fold = folds[1].after_point;
    for (i, _) in pts.iter().enumerate() {
        let stable = frf.stable(i).unwrap();
        if i > first_fold + 1 && i < second_fold {
            assert!(!stable, "point {i} at {} should be unstable", pts[i].omega);
        } else if i + 1 < first_fold || i > second_fold + 1 {
            assert!(stable, "point {i} at {} should be stable", pts[i].omega);
        }
    }
    assert!(hi > lo && lo > 1.0);
}

#[test]
fn more_harmonics_change_little_and_the_peak_is_sampled_exactly() {
    let sys = duffing();
    let h1 = frequency_response(&sys, &options(1), |_| {}).unwrap();
    let h5 = frequency_response(&sys, &options(5), |_| {}).unwrap();
    let peak = |frf: &nppf_engine::frf::FrequencyResponse, h: usize| {
        frf.points()
            .iter()
            .map(|p| max_abs(&p.x, 1, h, 0))
            .fold(0.0, f64::max)
    };
    let (p1, p5) = (peak(&h1, 1), peak(&h5, 5));
    // Weak nonlinearity: higher harmonics shift the peak by well under 5 %, but not by zero.
    assert!(
        (p5 - p1).abs() / p1 < 0.05 && (p5 - p1).abs() > 1e-6,
        "{p1} vs {p5}"
    );
    for p in h5.points() {
        assert!(max_abs(&p.x, 1, 5, 0) >= amplitude_h1(&p.x, 1, 0) * 0.99);
    }
}

#[test]
fn refined_peak_is_the_closed_form_maximum() {
    // The maximum of A on G(u, w) = 0 has ∂G/∂w = 0: 1 − w + c u = 2ζ², hence
    // u (4ζ⁴ + 4ζ² w) = F² with w = 1 + c u − 2ζ²; solved here by fixed-point iteration.
    let c = 0.75 * GAMMA;
    let z2 = ZETA * ZETA;
    let mut u = 1.0;
    for _ in 0..200 {
        let w = 1.0 + c * u - 2.0 * z2;
        u = FORCE * FORCE / (4.0 * z2 * z2 + 4.0 * z2 * w);
    }
    let (a_max, omega_max) = (u.sqrt(), (1.0 + c * u - 2.0 * z2).sqrt());
    let sys = duffing();
    let opts = options(1);
    let frf = frequency_response(&sys, &opts, |_| {}).unwrap();
    let pk = nppf_engine::frf::peaks(&sys, &opts, &frf, |x| amplitude_h1(x, 1, 0)).unwrap();
    assert_eq!(pk.len(), 1, "{pk:?}");
    assert!(
        (pk[0].amplitude - a_max).abs() < 1e-8 * a_max,
        "{} vs {a_max}",
        pk[0].amplitude
    );
    assert!(
        (pk[0].omega - omega_max).abs() < 1e-5,
        "{} vs {omega_max}",
        pk[0].omega
    );
}
