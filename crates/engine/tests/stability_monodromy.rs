//! Floquet multipliers from the monodromy along the harmonic-balance orbit
//! (`stability::monodromy`) against three independent values: the closed form of a linear
//! oscillator, the time-domain monodromy of the integrated trajectory
//! (`time::monodromy`), and Hill's method at every point of two frequency responses; and
//! the default method's fallback to Hill's where a fold has no multiplier +1.

mod support;

use nalgebra::DMatrix;
use nppf_engine::bifurcation::BifurcationKind;
use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::{
    fold_has_multiplier_one, frequency_response, FrequencyResponse, FrfOptions,
};
use nppf_engine::hb::{time_value, HarmonicBalance, HbOptions};
use nppf_engine::stability::{hill, monodromy, StabilityMethod};
use nppf_engine::system::MechanicalSystem;
use nppf_engine::time::{self, Dop853Options};
use num_complex::Complex64;

fn options(harmonics: usize, range: (f64, f64)) -> FrfOptions {
    FrfOptions {
        hb: HbOptions {
            harmonics,
            time_samples: None,
        },
        continuation: ContinuationOptions {
            omega_start: range.0,
            omega_end: range.1,
            ..Default::default()
        },
        skip_stability: false,
        ..Default::default()
    }
}

/// The largest modulus of a set of multipliers.
fn largest(m: &[Complex64]) -> f64 {
    m.iter().map(|z| z.norm()).fold(0.0, f64::max)
}

/// `q'' + 2ζ q' + q = cos Ωt`: multipliers `e^{λT}`, `λ = −ζ ± i sqrt(1 − ζ²)`.
/// (to 1e-8: the integration runs at rtol 1e-9 over up to three periods of the mode).
#[test]
fn a_linear_oscillator_has_the_closed_form_multipliers() {
    let zeta = 0.05;
    let sys = MechanicalSystem::new(
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::from_element(1, 1, 2.0 * zeta),
        DMatrix::from_element(1, 1, 1.0),
        vec![1.0],
        vec![],
    )
    .unwrap();
    let hb = HarmonicBalance::new(&sys, HbOptions::default()).unwrap();
    for omega in [0.4, 1.0, 2.7] {
        let x = hb.linear_solution(omega).unwrap();
        let f = monodromy(&hb, &x, omega).unwrap();
        let mu = (Complex64::new(-zeta, (1.0 - zeta * zeta).sqrt()) * std::f64::consts::TAU
            / omega)
            .exp();
        assert!(f.stable);
        for m in &f.multipliers {
            assert!(
                (m - mu).norm() < 1e-8 || (m - mu.conj()).norm() < 1e-8,
                "{m} vs {mu}"
            );
        }
        for l in &f.exponents {
            assert!((l.re + zeta).abs() < 1e-9, "{l}");
            assert!(l.im.abs() <= 0.5 * omega + 1e-12);
        }
    }
}

/// On the Duffing oscillator's response (H = 15, so the balance's orbit is the periodic
/// solution to ~1e-10), the monodromy along the orbit equals that of the trajectory
/// integrated from the orbit's initial state, at points on all three parts of the branch.
#[test]
fn the_orbit_monodromy_equals_the_integrated_trajectory() {
    let sys = support::duffing(0.05, 0.5, 0.3);
    let opts = options(15, (0.5, 2.5));
    let frf = frequency_response(&sys, &opts, |_| {}).unwrap();
    let hb = HarmonicBalance::new(&sys, opts.hb).unwrap();
    let pts = frf.points();
    let (mut stable, mut unstable) = (0, 0);
    for p in pts.iter().step_by(pts.len() / 12) {
        let f = monodromy(&hb, &p.x, p.omega).unwrap();
        let h = 15;
        let q0 = time_value(&p.x, 1, h, 0, 0.0);
        // q'(0) = Ω Σ k b_k.
        let qd0 = p.omega * (1..=h).map(|k| k as f64 * p.x[2 * k]).sum::<f64>();
        let t = time::monodromy(
            &sys,
            p.omega,
            &[q0],
            &[qd0],
            &Dop853Options::default().with_tolerances(1e-12, 1e-12),
        )
        .unwrap();
        let expected: Vec<Complex64> = t.multipliers.iter().copied().collect();
        for m in &f.multipliers {
            let nearest = expected
                .iter()
                .map(|e| (m - e).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest < 1e-7 * (1.0 + m.norm()),
                "Ω = {}: {m} vs {expected:?}",
                p.omega
            );
        }
        if f.stable {
            stable += 1;
        } else {
            unstable += 1;
        }
    }
    assert!(
        stable > 0 && unstable > 0,
        "{stable} stable, {unstable} unstable"
    );
}

/// At every point of two responses (the Duffing oscillator through both folds, and the
/// NPPF-controlled one with its two peaks) the monodromy agrees with Hill's method: the
/// same stability, and the largest multiplier modulus within 1e-5 (Hill's truncation at
/// H = 9).
#[test]
fn the_orbit_monodromy_agrees_with_hill_at_every_point() {
    let cases = [
        (support::duffing(0.05, 0.5, 0.3), (0.5, 2.5)),
        (support::nppf(0.02), (0.6, 1.5)),
    ];
    for (sys, range) in cases {
        let opts = options(9, range);
        let frf = frequency_response(&sys, &opts, |_| {}).unwrap();
        let mut hb = HarmonicBalance::new(&sys, opts.hb).unwrap();
        let mut changes = 0;
        for (i, p) in frf.points().iter().enumerate() {
            let m = monodromy(&hb, &p.x, p.omega).unwrap();
            let h = hill(&mut hb, &p.x, p.omega).unwrap();
            let (lm, lh) = (largest(&m.multipliers), largest(&h.multipliers));
            assert!(
                (lm - lh).abs() < 1e-5 * lh.max(1.0),
                "Ω = {}: {lm} vs {lh}",
                p.omega
            );
            // Exactly at a bifurcation both are 1 to rounding; nowhere else may they differ.
            if (lh - 1.0).abs() > 1e-6 {
                assert_eq!(m.stable, h.stable, "Ω = {}: |μ| {lm} vs {lh}", p.omega);
            }
            if i > 0 && frf.stable(i) != frf.stable(i - 1) {
                changes += 1;
            }
        }
        assert!(changes >= 2, "{range:?}: {changes} stability changes");
    }
}

/// `Auto` keeps the monodromy where the balance resolves the orbit (the Duffing oscillator
/// at H = 15: both folds carry a multiplier within 1e-3 of +1) and falls back to Hill's
/// method where it does not (the same oscillator at H = 3: the monodromy along the
/// three-harmonic orbit has |μ − 1| = 5e-3 at the upper fold).
#[test]
fn auto_falls_back_to_hill_where_a_fold_has_no_multiplier_one() {
    let sys = support::duffing(0.05, 0.5, 0.3);
    for (h, used) in [(15, StabilityMethod::Monodromy), (3, StabilityMethod::Hill)] {
        let mut opts = options(h, (0.5, 2.5));
        let frf = frequency_response(&sys, &opts, |_| {}).unwrap();
        assert_eq!(frf.stability, used, "H = {h}");
        let folds = |r: &FrequencyResponse| {
            r.bifurcations
                .iter()
                .filter(|b| b.kind == BifurcationKind::Fold)
                .count()
        };
        assert_eq!(folds(&frf), 2, "H = {h}");
        assert!(frf.bifurcations.iter().all(fold_has_multiplier_one));
        opts.stability = StabilityMethod::Monodromy;
        let mono = frequency_response(&sys, &opts, |_| {}).unwrap();
        assert_eq!(folds(&mono), 2);
        let consistent = mono.bifurcations.iter().all(fold_has_multiplier_one);
        assert_eq!(consistent, h == 15, "H = {h}");
    }
}

/// `Auto` takes Hill's method where the monodromy would cost more: a stiff linear part
/// (damping 1e9 would cost the explicit integration billions of steps a period), or one
/// harmonic (Hill's matrix is then tiny); the paper-like oscillators take a few dozen.
#[test]
fn auto_takes_hill_where_the_monodromy_costs_more() {
    use nppf_engine::stability::monodromy::{cheaper_than_hill, steps_estimate, ACCURACY_STEPS};
    let soft = support::duffing(0.05, 0.5, 0.3);
    let stiff = MechanicalSystem::new(
        DMatrix::identity(1, 1),
        DMatrix::from_element(1, 1, 1e9),
        DMatrix::identity(1, 1),
        vec![0.1],
        vec![],
    )
    .unwrap();
    // The rate bound against the closed form, about 1e9 (λ² + cλ + 1 = 0); the soft
    // oscillator is limited by accuracy, not stability.
    let period = std::f64::consts::TAU / 0.6;
    let stiff_rate = steps_estimate(&stiff, 0.6) / period;
    assert!((stiff_rate / 1e9 - 1.0).abs() < 1e-6, "{stiff_rate}");
    assert_eq!(steps_estimate(&soft, 0.6), ACCURACY_STEPS);
    assert!(cheaper_than_hill(&soft, 5, 0.6));
    assert!(!cheaper_than_hill(&soft, 1, 0.6));
    assert!(!cheaper_than_hill(&stiff, 5, 0.6));
    let auto = StabilityMethod::Auto;
    assert_eq!(auto.resolve(&soft, 5, 0.6), StabilityMethod::Monodromy);
    assert_eq!(auto.resolve(&stiff, 5, 0.6), StabilityMethod::Hill);
    let frf = frequency_response(&stiff, &options(3, (0.6, 1.5)), |_| {}).unwrap();
    assert_eq!(frf.stability, StabilityMethod::Hill);
    assert!(frf.floquet.iter().all(|f| f.stable));
}
