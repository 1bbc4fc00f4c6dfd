//! Continuation in any units, from hard starts, and honest reports of incomplete branches.

use nalgebra::DMatrix;
use nppf_engine::continuation::{trace_branch, ContinuationOptions, Termination};
use nppf_engine::frf::{frequency_response, peaks, FrfOptions};
use nppf_engine::hb::{max_abs, HarmonicBalance, HbOptions};
use nppf_engine::system::{MechanicalSystem, NonlinearElement};

fn sdof(m: f64, c: f64, k: f64, k3: f64, f: f64) -> MechanicalSystem {
    MechanicalSystem::new(
        DMatrix::from_element(1, 1, m),
        DMatrix::from_element(1, 1, c),
        DMatrix::from_element(1, 1, k),
        vec![f],
        if k3 == 0.0 {
            vec![]
        } else {
            vec![NonlinearElement::cubic(0, None, k3)]
        },
    )
    .unwrap()
}

fn options(lo: f64, hi: f64) -> FrfOptions {
    FrfOptions {
        hb: HbOptions {
            harmonics: 3,
            time_samples: None,
        },
        continuation: ContinuationOptions {
            omega_start: lo,
            omega_end: hi,
            ..Default::default()
        },
        skip_stability: false,
        ..Default::default()
    }
}

/// Peak (Ω, amplitude) of max |q| along the branch.
fn peak(sys: &MechanicalSystem, opts: &FrfOptions) -> (f64, f64, usize) {
    let r = frequency_response(sys, opts, |_| {}).unwrap();
    assert_eq!(r.branch.termination, Termination::Completed);
    let pk = peaks(sys, opts, &r, |x| max_abs(x, 1, 3, 0)).unwrap();
    let best = pk.iter().fold((0.0, 0.0), |a, p| {
        if p.amplitude > a.1 {
            (p.omega, p.amplitude)
        } else {
            a
        }
    });
    (best.0, best.1, r.bifurcations.len())
}

#[test]
fn si_units_give_the_normalised_answer() {
    // m q'' + c q' + k q + k3 q³ = F cos ωt in SI units (response ~1e-6 m, k = 1e7 N/m)
    // is X'' + 2ζ X' + X + γ X³ = cos Ωτ with x = (F/k) X, τ = ω_n t, ζ = c / (2 sqrt(k m)),
    // γ = k3 (F/k)² / k: the same curve, 8 orders of magnitude apart.
    let (m, c, k, k3, f): (f64, f64, f64, f64, f64) = (1.0, 20.0, 1e7, 1e18, 0.1);
    let wn = (k / m).sqrt();
    let x_ref = f / k;
    let (zeta, gamma) = (c / (2.0 * (k * m).sqrt()), k3 * x_ref * x_ref / k);
    let (w_si, a_si, b_si) = peak(&sdof(m, c, k, k3, f), &options(0.5 * wn, 1.6 * wn));
    let (w_n, a_n, b_n) = peak(&sdof(1.0, 2.0 * zeta, 1.0, gamma, 1.0), &options(0.5, 1.6));
    assert!(
        (a_si / x_ref - a_n).abs() < 1e-6 * a_n,
        "{} vs {a_n}",
        a_si / x_ref
    );
    assert!((w_si / wn - w_n).abs() < 1e-6, "{} vs {w_n}", w_si / wn);
    assert_eq!(b_si, b_n);
    // And a tiny linear response (1e-8) is continued like a unit one.
    let (_, tiny, _) = peak(&sdof(1.0, 0.1, 1.0, 0.0, 1e-8), &options(0.5, 1.5));
    assert!((tiny - 1e-8 / (0.1 * (1.0f64 - 0.0025).sqrt())).abs() < 1e-6 * tiny);
}

#[test]
fn a_strongly_nonlinear_start_converges() {
    // γ = 5 with F = 1: at Ω = 0.6 the linear response (1.56) is far from the nonlinear one.
    let sys = sdof(1.0, 0.1, 1.0, 5.0, 1.0);
    let r = frequency_response(&sys, &options(0.6, 3.0), |_| {}).unwrap();
    assert_eq!(r.branch.termination, Termination::Completed);
}

#[test]
fn a_branch_that_turns_back_is_reported_incomplete() {
    // A hardening Duffing (folds at Ω = 1.26 and 1.55) traced downwards from Ω = 1.4 starts
    // on the lower branch, reaches the lower fold, turns back along the middle branch and
    // leaves through its start: Ω < 1.26 is never reached.
    let sys = sdof(1.0, 0.1, 1.0, 0.5, 0.3);
    let r = frequency_response(&sys, &options(1.4, 0.5), |_| {}).unwrap();
    assert!(
        matches!(r.branch.termination, Termination::LeftRange { .. }),
        "{:?}",
        r.branch.termination
    );
    assert!(!r.branch.termination.is_complete());
    // A point budget that is too small stops with what was computed.
    let mut hb = HarmonicBalance::new(
        &sys,
        HbOptions {
            harmonics: 3,
            time_samples: None,
        },
    )
    .unwrap();
    let opts = ContinuationOptions {
        omega_start: 0.5,
        omega_end: 2.5,
        max_points: 5,
        ..Default::default()
    };
    let b = trace_branch(&mut hb, opts, |_| {}).unwrap();
    assert!(matches!(b.termination, Termination::MaxPoints { .. }));
    assert_eq!(b.points.len(), 5);
    // Invalid ranges are refused before any work.
    let bad = ContinuationOptions {
        omega_start: f64::NAN,
        ..Default::default()
    };
    assert!(trace_branch(&mut hb, bad, |_| {}).is_err());
}
