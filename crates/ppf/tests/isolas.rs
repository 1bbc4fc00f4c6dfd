//! Isolas and other detached branches of the LPPF-controlled Duffing oscillator (g = 0.05,
//! 1 % damping): found from the one-term polynomial, continued, and checked by direct time
//! integration and by a second computation on a wider range.

use nppf_engine::bifurcation::BifurcationKind;
use nppf_engine::continuation::Corrector;
use nppf_engine::continuation::{ContinuationOptions, Termination};
use nppf_engine::frf::{frequency_response, FrfOptions};
use nppf_engine::hb::{max_abs, HarmonicBalance};
use nppf_engine::isola::{on_branch, DetachedKind};
use nppf_engine::time::{steady_state, SteadyStateOptions};
use nppf_ppf::isola::{detached, isolas};
use nppf_ppf::loci::Parameter;
use nppf_ppf::model::Normalised;
use nppf_ppf::system::{normalised_system, Control};

mod support;

use support::{assert_time_integration_stays, assert_time_integration_stays_near, lppf, options};

#[test]
fn the_lppf_at_delta_0_003_has_an_isola_that_time_integration_confirms() {
    let p = lppf(0.003);
    let sys = normalised_system(&p, Control::Lppf).unwrap();
    let main = frequency_response(&sys, &options(), |_| {}).unwrap();
    let found = isolas(&p, Control::Lppf, &options(), &main, 40).unwrap();
    assert_eq!(found.len(), 1);
    let iso = &found[0];
    assert_eq!(iso.branch.termination, Termination::Closed);
    // The main branch never comes near it: the isola's amplitudes are well above the main
    // branch's over the isola's frequencies.
    let y1 = |x: &[f64]| max_abs(x, 2, 5, 0);
    let (lo, hi) = iso
        .points()
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), q| {
            (a.min(q.omega), b.max(q.omega))
        });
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
        iso_min > 1.5 * main_max,
        "isola {iso_min} vs main {main_max}"
    );
    // A closed curve in Ω has an even number of folds, at least two.
    let folds = iso
        .bifurcations
        .iter()
        .filter(|b| b.kind.name() == "fold")
        .count();
    assert!(folds >= 2 && folds % 2 == 0);
    // Direct time integration started on a stable isola point stays there.
    let (omega, on_isola) = assert_time_integration_stays(&sys, iso);
    // From rest at the same frequency the response is the small one of the main branch:
    // only a start on the isola finds it.
    let rest = steady_state(&sys, omega, &[0.0; 4], &SteadyStateOptions::default()).unwrap();
    assert!(rest.max_abs[0] < 0.7 * on_isola);
}

#[test]
fn after_the_merge_there_is_no_isola() {
    // At δ = 0.004 the isola has merged with the main branch (the paper: between 0.003 and
    // 0.005), which now reaches the isola's amplitudes itself.
    let p = lppf(0.004);
    let sys = normalised_system(&p, Control::Lppf).unwrap();
    let main = frequency_response(&sys, &options(), |_| {}).unwrap();
    assert!(isolas(&p, Control::Lppf, &options(), &main, 40)
        .unwrap()
        .is_empty());
    let main_max = main
        .points()
        .iter()
        .map(|q| max_abs(&q.x, 2, 5, 0))
        .fold(0.0, f64::max);
    assert!(main_max > 15.0, "{main_max}");
}

#[test]
fn the_nppf_delays_the_isola_merge() {
    // Section 2.4: the LPPF's isola merges with the main curve between δ = 0.003 and 0.005;
    // the NPPF delays the merge.
    let deltas: Vec<f64> = (1..=20).map(|i| 0.0005 * i as f64).collect();
    let opts = FrfOptions {
        skip_stability: false,
        ..options()
    };
    let l =
        nppf_ppf::loci::loci(&lppf(0.0), Control::Lppf, &opts, Parameter::Delta, &deltas).unwrap();
    let merge_l = l.isola_merge.expect("the LPPF isola merges");
    assert!(merge_l > 0.003 && merge_l < 0.005, "{merge_l}");
    let birth = l.isola_birth.unwrap();
    assert!(birth < merge_l);
    let g: f64 = 0.05;
    let nppf = Normalised {
        beta: 2.0 * g - 9.0 / 16.0 * g * g,
        ..lppf(0.0)
    };
    let n = nppf_ppf::loci::loci(&nppf, Control::Nppf, &opts, Parameter::Delta, &deltas).unwrap();
    let merge_n = n
        .isola_merge
        .expect("the NPPF isola merges within δ <= 0.01");
    assert!(
        merge_n > merge_l + 0.001,
        "NPPF {merge_n} vs LPPF {merge_l}"
    );
    // The fold locus holds the isola's folds: points above the main branch's resonance.
    assert!(l
        .fold_locus
        .iter()
        .any(|f| f.parameter <= 0.003 && f.amplitude > 20.0));
}

#[test]
fn a_downward_range_finds_the_isola_once() {
    // A probe in the gap between a closed branch's last and first points must see the
    // branch (its closing segment) and not trace it again.
    let p = lppf(0.003);
    let sys = normalised_system(&p, Control::Lppf).unwrap();
    let down = FrfOptions {
        continuation: ContinuationOptions {
            omega_start: 2.4,
            omega_end: 0.6,
            ..Default::default()
        },
        ..options()
    };
    let main = frequency_response(&sys, &down, |_| {}).unwrap();
    let found = isolas(&p, Control::Lppf, &down, &main, 60).unwrap();
    assert_eq!(found.len(), 1);
}

#[test]
fn a_branch_that_leaves_the_range_is_found_whole_and_agrees_with_a_wider_range() {
    // The LPPF at δ = 0.008 on Ω = 0.6 to 1.5: the main branch climbs its upper branch to
    // the range's end; the lower branch, stable from its fold at Ω ≈ 1.184 to the range's
    // end, and the unstable branch above it are reached from no start on the main branch.
    let p = lppf(0.008);
    let sys = normalised_system(&p, Control::Lppf).unwrap();
    let short = FrfOptions {
        continuation: ContinuationOptions {
            omega_start: 0.6,
            omega_end: 1.5,
            ..Default::default()
        },
        ..options()
    };
    let main = frequency_response(&sys, &short, |_| {}).unwrap();
    assert!(isolas(&p, Control::Lppf, &short, &main, 60)
        .unwrap()
        .is_empty());
    let found = detached(&p, Control::Lppf, &short, &main, 60).unwrap();
    assert_eq!(found.len(), 1);
    let d = &found[0];
    assert_eq!(d.kind, DetachedKind::Open);
    assert!(
        d.is_complete(),
        "{:?}, {:?}",
        d.start,
        d.response.branch.termination
    );
    let pts = d.response.points();
    // Traced both ways from the candidate and joined: its two ends are at the range's end.
    assert!((pts[0].omega - 1.5).abs() < 1e-12 && (pts[pts.len() - 1].omega - 1.5).abs() < 1e-12);
    assert_eq!(d.response.floquet.len(), pts.len());
    let folds: Vec<f64> = d
        .response
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::Fold)
        .map(|b| b.omega)
        .collect();
    assert_eq!(folds.len(), 1, "{folds:?}");
    let fold = folds[0];
    assert!((fold - 1.184).abs() < 1e-3, "{fold}");
    // Stable from the fold to the range's end on its lower side.
    let stable: Vec<f64> = (0..pts.len())
        .filter(|&i| d.response.stable(i) == Some(true))
        .map(|i| pts[i].omega)
        .collect();
    let (lo, hi) = stable
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &w| (a.min(w), b.max(w)));
    assert!(lo - fold < 0.01 && hi == 1.5, "stable from {lo} to {hi}");

    // A second computation: on Ω = 0.6 to 2.4 the main branch turns at its upper fold
    // (beyond 1.5) and comes back along this branch, so every point of it is a solution on
    // that main branch, and the fold is the wide main branch's fold.
    let wide = frequency_response(&sys, &options(), |_| {}).unwrap();
    let wide_fold = wide
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::Fold)
        .map(|b| b.omega)
        .fold(f64::INFINITY, |m, w| {
            if (w - fold).abs() < (m - fold).abs() {
                w
            } else {
                m
            }
        });
    assert!((wide_fold - fold).abs() < 1e-6, "{wide_fold} vs {fold}");
    let mut hb = HarmonicBalance::new(&sys, options().hb).unwrap();
    let mut corrector = Corrector::new(&mut hb, options().continuation).unwrap();
    let away: Vec<_> = pts.iter().filter(|q| q.omega > fold + 0.005).collect();
    assert!(away.len() > 20);
    for q in away {
        assert!(
            on_branch(&mut corrector, wide.points(), &q.x, q.omega, 1e-6),
            "Omega = {}, max |y1| = {} not on the wide main branch",
            q.omega,
            max_abs(&q.x, 2, 5, 0)
        );
    }
    // Direct time integration started on its stable lower part stays there.
    assert_time_integration_stays_near(&sys, &d.response, 1.3);
}
