//! Deflated Newton and the general search for detached branches: every solution of a
//! Duffing oscillator inside its hysteresis, checked against the closed-form
//! frequency-response curve; the part of its curve that a range cuts off the main branch,
//! found whole; the LPPF isola of the paper's test system found without the PPF crate's
//! polynomial, its extent checked against the one-term balance written out here; and bad
//! input refused.

mod support;

use nalgebra::DMatrix;
use nppf_engine::continuation::Corrector;
use nppf_engine::continuation::{ContinuationOptions, Termination};
use nppf_engine::deflation::{
    detached, isolas, solutions, DeflatedNewton, DeflationOptions, IsolaSearchOptions,
};
use nppf_engine::frf::{frequency_response, FrequencyResponse, FrfOptions};
use nppf_engine::hb::{cos_slot, max_abs, sin_slot, HarmonicBalance, HbOptions};
use nppf_engine::isola::{crossings, DetachedKind};
use nppf_engine::system::{MechanicalSystem, NonlinearElement};
use nppf_engine::EngineError;

use support::duffing;

/// The amplitudes `a > 0` on the one-term frequency-response curve
/// `[(1 − Ω² + ¾ δ a²)² + (2ζΩ)²] a² = F²`, by a sign scan in `z = a²` on a fine grid and
/// bisection (independent of the harmonic balance).
fn closed_form_amplitudes(zeta: f64, delta: f64, force: f64, omega: f64) -> Vec<f64> {
    let f = |z: f64| {
        let d = 1.0 - omega * omega + 0.75 * delta * z;
        (d * d + (2.0 * zeta * omega).powi(2)) * z - force * force
    };
    // |a| ≤ F / (2ζΩ), so z is bracketed.
    let z_max = (force / (2.0 * zeta * omega)).powi(2) * 1.01;
    let n = 200_000;
    let mut roots = Vec::new();
    for i in 0..n {
        let (mut lo, mut hi) = (
            z_max * i as f64 / n as f64,
            z_max * (i + 1) as f64 / n as f64,
        );
        if f(lo) * f(hi) > 0.0 {
            continue;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(lo) * f(mid) <= 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        roots.push((0.5 * (lo + hi)).sqrt());
    }
    roots
}

#[test]
fn deflation_finds_the_three_duffing_solutions_of_the_closed_form() {
    let (zeta, delta, force, omega) = (0.02, 0.1, 0.1, 1.1);
    let expected = closed_form_amplitudes(zeta, delta, force, omega);
    assert_eq!(expected.len(), 3, "Ω = {omega} is inside the hysteresis");
    let sys = duffing(zeta, delta, force);
    let mut hb = HarmonicBalance::new(
        &sys,
        HbOptions {
            harmonics: 1,
            time_samples: None,
        },
    )
    .unwrap();
    let found = solutions(&mut hb, omega, &[], &DeflationOptions::default()).unwrap();
    let mut amplitudes: Vec<f64> = found
        .iter()
        .map(|x| x[cos_slot(1)].hypot(x[sin_slot(1)]))
        .collect();
    amplitudes.sort_by(f64::total_cmp);
    assert_eq!(amplitudes.len(), 3, "{amplitudes:?}");
    for (a, e) in amplitudes.iter().zip(&expected) {
        assert!((a - e).abs() < 1e-8 * e, "HB {a} vs closed form {e}");
    }
    // Each is a root of the residual, with no mean term (the cubic is odd).
    let mut r = vec![0.0; hb.len()];
    for x in &found {
        hb.residual(x, omega, &mut r);
        assert!(r.iter().all(|v| v.abs() < 1e-10 * force), "{r:?}");
        assert!(x[0].abs() < 1e-10);
    }
    // The known ones are deflated: given two, only the third is returned.
    let third = solutions(&mut hb, omega, &found[..2], &DeflationOptions::default()).unwrap();
    assert_eq!(third.len(), 1);
    let d = third[0]
        .iter()
        .zip(&found[2])
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(d < 1e-8, "{d}");
    // Outside the hysteresis there is one solution.
    let above = 1.6;
    assert_eq!(closed_form_amplitudes(zeta, delta, force, above).len(), 1);
    let one = solutions(&mut hb, above, &[], &DeflationOptions::default()).unwrap();
    assert_eq!(one.len(), 1);
}

#[test]
fn a_range_that_cuts_the_duffing_curve_leaves_a_detached_branch_found_whole() {
    // Ω from 0.6 to 1.12: the main branch climbs the upper branch to the range's end (its
    // fold is near 1.16); the middle and lower branches, joined at the lower fold near
    // 1.07, leave the range at 1.12 at both ends and are reached from no start on it.
    let (zeta, delta, force) = (0.02, 0.1, 0.1);
    let sys = duffing(zeta, delta, force);
    let hb1 = HbOptions {
        harmonics: 1,
        time_samples: None,
    };
    let opts = FrfOptions {
        hb: hb1,
        continuation: ContinuationOptions {
            omega_start: 0.6,
            omega_end: 1.12,
            ..Default::default()
        },
        skip_stability: false,
        ..Default::default()
    };
    let main = frequency_response(&sys, &opts, |_| {}).unwrap();
    let search = IsolaSearchOptions {
        probes: 20,
        ..Default::default()
    };
    assert!(isolas(&sys, &opts, &main, &search).unwrap().is_empty());
    let found = detached(&sys, &opts, &main, &search).unwrap();
    assert_eq!(found.len(), 1);
    let d = &found[0];
    assert_eq!(d.kind, DetachedKind::Open);
    assert!(d.is_complete());
    let pts = d.response.points();
    assert_eq!(pts[0].omega, 1.12);
    assert_eq!(pts[pts.len() - 1].omega, 1.12);
    // Its lowest frequency is the closed form's lower fold: where three amplitudes begin
    // (bisection on their number).
    let (mut lo, mut hi) = (1.0, 1.1);
    assert_eq!(closed_form_amplitudes(zeta, delta, force, hi).len(), 3);
    assert_eq!(closed_form_amplitudes(zeta, delta, force, lo).len(), 1);
    while hi - lo > 1e-7 {
        let mid = 0.5 * (lo + hi);
        if closed_form_amplitudes(zeta, delta, force, mid).len() == 3 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let fold = d
        .response
        .bifurcations
        .iter()
        .find(|b| b.kind.name() == "fold")
        .expect("the lower fold")
        .omega;
    assert!((fold - hi).abs() < 1e-5, "fold {fold} vs closed form {hi}");
    // At Ω = 1.1 it holds the two smaller amplitudes of the closed form, the main branch
    // the largest.
    let expected = closed_form_amplitudes(zeta, delta, force, 1.1);
    let mut hb = HarmonicBalance::new(&sys, hb1).unwrap();
    let mut corrector = Corrector::new(&mut hb, opts.continuation).unwrap();
    let amplitude = |x: &Vec<f64>| x[cos_slot(1)].hypot(x[sin_slot(1)]);
    let mut on_detached = Vec::new();
    crossings(&mut corrector, pts, 1.1, &mut on_detached);
    let mut a: Vec<f64> = on_detached.iter().map(amplitude).collect();
    a.sort_by(f64::total_cmp);
    assert_eq!(a.len(), 2, "{a:?}");
    for (a, e) in a.iter().zip(&expected[..2]) {
        assert!((a - e).abs() < 1e-6 * e, "HB {a} vs closed form {e}");
    }
    let mut on_main = Vec::new();
    crossings(&mut corrector, main.points(), 1.1, &mut on_main);
    assert_eq!(on_main.len(), 1);
    assert!((amplitude(&on_main[0]) - expected[2]).abs() < 1e-6 * expected[2]);
    // Stable on its lower part, unstable on its middle one.
    let stable = |i: usize| d.response.stable(i) == Some(true);
    assert!((0..pts.len()).any(stable) && !(0..pts.len()).all(stable));
}

/// The one-term balance of [`lppf`] at Ω: the amplitudes `a` of `y1 = a cos(Ωt − φ)`, from
/// `|L(Ω) + ¾ δ a²|² a² = 1`, `L = 1 − Ω² + 2ζiΩ − g / (1 − Ω² + 2αiΩ)` (the controller's
/// equation solved for its response to `y1`), by a sign scan in `a²` and bisection.
fn lppf_one_term(delta: f64, omega: f64) -> Vec<f64> {
    let g: f64 = 0.05;
    let alpha = (3.0 * g / (4.0 * (2.0 - g))).sqrt();
    let (cr, ci) = (1.0 - omega * omega, 2.0 * alpha * omega);
    let m = cr * cr + ci * ci;
    // −g / (cr + i ci) = −g (cr − i ci) / m.
    let (lr, li) = (1.0 - omega * omega - g * cr / m, 0.02 * omega + g * ci / m);
    let f = |z: f64| ((lr + 0.75 * delta * z).powi(2) + li * li) * z - 1.0;
    let z_max = (1.0 / li.abs()).powi(2) * 1.01;
    let n = 20_000;
    let mut roots = Vec::new();
    for i in 0..n {
        let (mut lo, mut hi) = (
            z_max * i as f64 / n as f64,
            z_max * (i + 1) as f64 / n as f64,
        );
        if f(lo) * f(hi) > 0.0 {
            continue;
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if f(lo) * f(mid) <= 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        roots.push((0.5 * (lo + hi)).sqrt());
    }
    roots
}

/// The LPPF-controlled Duffing oscillator: `support::nppf` with β = 0 (no cubic on the
/// controller), g = 0.05, μ = 1, α from eq. (14), ζ = 1 %.
fn lppf(delta: f64) -> MechanicalSystem {
    let g: f64 = 0.05;
    let alpha = (3.0 * g / (4.0 * (2.0 - g))).sqrt();
    MechanicalSystem::new(
        DMatrix::identity(2, 2),
        DMatrix::from_row_slice(2, 2, &[0.02, 0.0, 0.0, 2.0 * alpha]),
        DMatrix::from_row_slice(2, 2, &[1.0, -g, -1.0, 1.0]),
        vec![1.0, 0.0],
        vec![NonlinearElement::cubic(0, None, delta)],
    )
    .unwrap()
}

fn omega_extent(r: &FrequencyResponse) -> (f64, f64) {
    r.points()
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), q| {
            (a.min(q.omega), b.max(q.omega))
        })
}

fn options() -> FrfOptions {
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

#[test]
fn the_general_search_finds_the_lppf_isola() {
    // At δ = 0.003 the LPPF has one isola, far above the main branch.
    let sys = lppf(0.003);
    let opts = options();
    let main = frequency_response(&sys, &opts, |_| {}).unwrap();
    let search = IsolaSearchOptions::default();
    let found = isolas(&sys, &opts, &main, &search).unwrap();
    assert_eq!(found.len(), 1);
    let iso = &found[0];
    assert_eq!(iso.branch.termination, Termination::Closed);
    assert_eq!(iso.floquet.len(), iso.points().len());
    let (lo, hi) = omega_extent(iso);
    // Its extent against the one-term balance's: the frequencies at which that balance
    // has a solution above 10 (the main branch stays below 9), on a grid of 0.001; the
    // higher harmonics of H = 5 move the folds by about 0.01.
    let above: Vec<f64> = (0..=900)
        .map(|i| 1.1 + 0.001 * i as f64)
        .filter(|&w| lppf_one_term(0.003, w).iter().any(|&a| a > 10.0))
        .collect();
    let (lo1, hi1) = (above[0], above[above.len() - 1]);
    assert!((lo - lo1).abs() < 0.02, "from Ω = {lo}, one-term {lo1}");
    assert!((hi - hi1).abs() < 0.02, "to Ω = {hi}, one-term {hi1}");
    // Not connected to the main branch: above it all along.
    let y1 = |x: &[f64]| max_abs(x, 2, 5, 0);
    let main_max = main
        .points()
        .iter()
        .filter(|q| q.omega >= lo && q.omega <= hi)
        .map(|q| y1(&q.x))
        .fold(0.0, f64::max);
    let iso_min = iso
        .points()
        .iter()
        .map(|q| y1(&q.x))
        .fold(f64::INFINITY, f64::min);
    assert!(
        iso_min > 1.3 * main_max,
        "isola {iso_min} vs main {main_max}"
    );
    // Analysed like the main branch: a closed curve in Ω has an even number (≥ 2) of folds.
    let folds = iso
        .bifurcations
        .iter()
        .filter(|b| b.kind.name() == "fold")
        .count();
    assert!(folds >= 2 && folds % 2 == 0, "{folds} folds");
    assert!((0..iso.points().len()).any(|i| iso.stable(i) == Some(true)));
}

#[test]
fn the_nppf_test_system_has_its_isola_at_delta_0_005_not_at_0_0025() {
    // With β from eq. (37) the NPPF's isola appears later than the LPPF's (its fold locus,
    // `nppf loci`, has the birth at δ = 0.002913): none at δ = 0.0025, one at δ = 0.005,
    // detached from the main branch (above it all along).
    let opts = options();
    let search = IsolaSearchOptions {
        probes: 20,
        ..Default::default()
    };
    let sys = support::nppf(0.0025);
    let main = frequency_response(&sys, &opts, |_| {}).unwrap();
    assert!(isolas(&sys, &opts, &main, &search).unwrap().is_empty());
    let sys = support::nppf(0.005);
    let main = frequency_response(&sys, &opts, |_| {}).unwrap();
    let found = isolas(&sys, &opts, &main, &search).unwrap();
    assert_eq!(found.len(), 1);
    let (lo, hi) = omega_extent(&found[0]);
    let y1 = |x: &[f64]| max_abs(x, 2, 5, 0);
    let main_max = main
        .points()
        .iter()
        .filter(|q| q.omega >= lo && q.omega <= hi)
        .map(|q| y1(&q.x))
        .fold(0.0, f64::max);
    let iso_min = found[0]
        .points()
        .iter()
        .map(|q| y1(&q.x))
        .fold(f64::INFINITY, f64::min);
    assert!(
        iso_min > main_max,
        "isola {iso_min} vs main {main_max} over {lo} to {hi}"
    );
}

#[test]
fn bad_input_is_refused() {
    let sys = duffing(0.02, 0.1, 0.1);
    let hb1 = HbOptions {
        harmonics: 1,
        time_samples: None,
    };
    let mut hb = HarmonicBalance::new(&sys, hb1).unwrap();
    let invalid = |r: Result<Vec<Vec<f64>>, EngineError>| {
        assert!(
            matches!(r, Err(EngineError::InvalidInput(_))),
            "{r:?} should be invalid input"
        )
    };
    let d = DeflationOptions::default();
    for omega in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        invalid(solutions(&mut hb, omega, &[], &d));
    }
    invalid(solutions(&mut hb, 1.1, &[vec![0.0; 2]], &d));
    invalid(solutions(&mut hb, 1.1, &[vec![f64::NAN; 3]], &d));
    for bad in [
        DeflationOptions {
            amplitude_range: [2.0, 1.0],
            ..d
        },
        DeflationOptions {
            amplitude_range: [0.0, 1.0],
            ..d
        },
        DeflationOptions {
            amplitude_range: [1.0, f64::INFINITY],
            ..d
        },
        DeflationOptions { phases: 0, ..d },
        DeflationOptions { amplitudes: 0, ..d },
        DeflationOptions { power: 0.0, ..d },
        DeflationOptions { shift: -1.0, ..d },
        DeflationOptions {
            tolerance: 0.0,
            ..d
        },
        DeflationOptions {
            max_iterations: 0,
            ..d
        },
    ] {
        invalid(solutions(&mut hb, 1.1, &[], &bad));
    }
    // No forcing: the starts (multiples of the linear response) would all be zero.
    let free = duffing(0.02, 0.1, 0.0);
    let mut hb0 = HarmonicBalance::new(&free, hb1).unwrap();
    invalid(solutions(&mut hb0, 1.1, &[], &d));
    // A workspace used with another layout.
    let mut newton = DeflatedNewton::new(&hb, d).unwrap();
    let mut hb3 = HarmonicBalance::new(&sys, HbOptions::default()).unwrap();
    invalid(newton.search(&mut hb3, 1.1, &[]));

    // The isola search: no probes, or a main branch from other options.
    let opts = FrfOptions {
        hb: hb1,
        continuation: ContinuationOptions {
            omega_start: 0.8,
            omega_end: 1.4,
            ..Default::default()
        },
        skip_stability: true,
        ..Default::default()
    };
    let main = frequency_response(&sys, &opts, |_| {}).unwrap();
    let no_probes = IsolaSearchOptions {
        probes: 0,
        ..Default::default()
    };
    assert!(matches!(
        isolas(&sys, &opts, &main, &no_probes),
        Err(EngineError::InvalidInput(_))
    ));
    let other = FrfOptions {
        hb: HbOptions::default(),
        ..opts
    };
    assert!(matches!(
        isolas(&sys, &other, &main, &IsolaSearchOptions::default()),
        Err(EngineError::InvalidInput(_))
    ));
    let bad_deflation = IsolaSearchOptions {
        deflation: DeflationOptions { phases: 0, ..d },
        ..Default::default()
    };
    assert!(matches!(
        isolas(&sys, &opts, &main, &bad_deflation),
        Err(EngineError::InvalidInput(_))
    ));
}
