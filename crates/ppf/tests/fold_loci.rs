//! The continued fold loci of the LPPF (g = 0.05, 1 % damping) against second methods:
//! folds located on frequency responses at δ off the seed grid, the sampled isola search
//! on either side of the merge, Newton and continuation at the isola's birth, and direct
//! time integration on an isola that the probe search misses.

use nppf_engine::bifurcation::BifurcationKind;
use nppf_engine::continuation::{trace_from, Corrector, Termination};
use nppf_engine::frf::{analyse, frequency_response, FrfOptions};
use nppf_engine::hb::{max_abs, HarmonicBalance};
use nppf_ppf::isola::isolas;
use nppf_ppf::loci::{loci, CriticalKind, Loci, Parameter};
use nppf_ppf::model::Normalised;
use nppf_ppf::system::{normalised_system, Control};
use nppf_ppf::tuning::forcing::{optimal_beta_search, Objective};

mod support;

use support::{assert_time_integration_stays, lppf, options};

fn lppf_loci() -> Loci {
    let deltas: Vec<f64> = (1..=20).map(|i| 0.0005 * i as f64).collect();
    loci(
        &lppf(0.0),
        Control::Lppf,
        &options(),
        Parameter::Delta,
        &deltas,
    )
    .unwrap()
}

fn y1(x: &[f64]) -> f64 {
    max_abs(x, 2, 5, 0)
}

fn largest(p: &Normalised) -> f64 {
    let sys = normalised_system(p, Control::Lppf).unwrap();
    let main = frequency_response(&sys, &options(), |_| {}).unwrap();
    main.points().iter().map(|q| y1(&q.x)).fold(0.0, f64::max)
}

#[test]
fn the_loci_are_the_folds_of_the_frequency_responses() {
    let l = lppf_loci();
    // Points of the loci past the merge (all on the main branch) are folds that the
    // frequency response at their δ locates by the sign change of dΩ/ds (a method that
    // knows nothing of the augmented system).
    let curve = &l.fold_locus;
    let late: Vec<_> = curve.iter().filter(|f| f.parameter > 0.0035).collect();
    assert!(late.len() > 50);
    for &i in &[late.len() / 5, late.len() / 2, 4 * late.len() / 5] {
        let f = *late[i];
        let sys = normalised_system(&lppf(f.parameter), Control::Lppf).unwrap();
        let r = frequency_response(&sys, &options(), |_| {}).unwrap();
        let nearest = r
            .bifurcations
            .iter()
            .filter(|b| b.kind == BifurcationKind::Fold)
            .map(|b| (b.omega - f.omega).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest < 1e-7,
            "locus point {f:?}: nearest fold {nearest:e} away"
        );
    }
    // And every fold of a response between the seed values of δ lies on a locus.
    for delta in [0.00285, 0.00375, 0.0071] {
        let sys = normalised_system(&lppf(delta), Control::Lppf).unwrap();
        let r = frequency_response(&sys, &options(), |_| {}).unwrap();
        for b in r
            .bifurcations
            .iter()
            .filter(|b| b.kind == BifurcationKind::Fold)
        {
            let hit = curve.windows(2).any(|w| {
                (w[0].parameter - delta) * (w[1].parameter - delta) <= 0.0
                    && w[0].curve == w[1].curve
                    && (w[0].omega - b.omega)
                        .abs()
                        .min((w[1].omega - b.omega).abs())
                        < 0.02
            });
            assert!(
                hit,
                "fold at delta = {delta}, Omega = {} off the loci",
                b.omega
            );
        }
    }
}

#[test]
fn the_merge_is_where_the_sampled_isola_search_loses_the_isola() {
    let l = lppf_loci();
    let merge = l.isola_merge.expect("the LPPF isola merges");
    // Section 2.4: between 0.003 and 0.005 (located more finely below, by a second method).
    assert!(merge > 0.003 && merge < 0.005, "{merge}");
    let kinds: Vec<CriticalKind> = l.critical.iter().map(|c| c.kind).collect();
    assert!(kinds.contains(&CriticalKind::IsolaBirth) && kinds.contains(&CriticalKind::Cusp));
    // Just below: the probe search finds an isola above the main branch; just above: none,
    // and the main branch reaches the isola's level itself.
    let below = lppf(merge - 5e-5);
    let sys = normalised_system(&below, Control::Lppf).unwrap();
    let main = frequency_response(&sys, &options(), |_| {}).unwrap();
    let found = isolas(&below, Control::Lppf, &options(), &main, 60).unwrap();
    assert_eq!(found.len(), 1);
    let isola_top = found[0]
        .points()
        .iter()
        .map(|q| y1(&q.x))
        .fold(0.0, f64::max);
    let main_below = main.points().iter().map(|q| y1(&q.x)).fold(0.0, f64::max);
    assert!(isola_top > 1.5 * main_below);
    let above = lppf(merge + 5e-5);
    let sys = normalised_system(&above, Control::Lppf).unwrap();
    let main = frequency_response(&sys, &options(), |_| {}).unwrap();
    assert!(isolas(&above, Control::Lppf, &options(), &main, 60)
        .unwrap()
        .is_empty());
    assert!(largest(&above) > 0.9 * isola_top);
}

/// Newton at the birth point's frequency from its coefficients, at `delta`.
fn solve_at_birth(delta: f64, omega: f64, x: &[f64]) -> Option<(Vec<f64>, f64)> {
    let sys = normalised_system(&lppf(delta), Control::Lppf).unwrap();
    let mut hb = HarmonicBalance::new(&sys, options().hb).unwrap();
    let mut corrector = Corrector::new(&mut hb, options().continuation).unwrap();
    let mut y = x.to_vec();
    corrector.solve_fixed_omega(&mut y, omega, 40).ok()?;
    let a = y1(&y);
    Some((y, a))
}

#[test]
fn the_isola_is_born_at_the_located_delta_and_time_integration_confirms_it() {
    let l = lppf_loci();
    let birth = l
        .critical
        .iter()
        .find(|c| c.kind == CriticalKind::IsolaBirth)
        .expect("a birth");
    let (db, wb, ab) = (
        birth.point.parameter,
        birth.point.omega,
        birth.point.amplitude,
    );
    assert_eq!(l.isola_birth, Some(db));
    assert!(db < l.isola_merge.unwrap());
    // Below the birth there is no solution near the birth point (Newton from it fails or
    // falls to the much smaller main branch); above it there is.
    if let Some((_, a)) = solve_at_birth(db * (1.0 - 2e-3), wb, &birth.x) {
        assert!(a < 0.5 * ab, "a solution of amplitude {a} below the birth");
    }
    let (_, a) = solve_at_birth(db * (1.0 + 2e-3), wb, &birth.x).expect("a solution above");
    assert!((a - ab).abs() < 0.02 * ab, "{a} vs {ab}");

    // Just after its birth the isola is too narrow for the probe search (60 frequencies) ...
    let delta = 0.00255;
    let p = lppf(delta);
    let sys = normalised_system(&p, Control::Lppf).unwrap();
    let main = frequency_response(&sys, &options(), |_| {}).unwrap();
    assert!(isolas(&p, Control::Lppf, &options(), &main, 60)
        .unwrap()
        .is_empty());
    // ... but starting at the birth point finds it: a closed branch.
    let (x, _) = solve_at_birth(delta, wb, &birth.x).expect("on the isola");
    let mut hb = HarmonicBalance::new(&sys, options().hb).unwrap();
    let mut corrector = Corrector::new(&mut hb, options().continuation).unwrap();
    let mut seed = vec![0.0; x.len() + 1];
    seed[x.len()] = 1.0;
    let t = corrector.tangent(&x, wb, &seed).unwrap();
    let branch = trace_from(&mut corrector, x, wb, t, &mut |_| {}).unwrap();
    assert_eq!(branch.termination, Termination::Closed);
    let iso = analyse(&mut hb, &options(), branch).unwrap();
    // Direct time integration started on a stable point of it stays there.
    assert_time_integration_stays(&sys, &iso);
}

#[test]
fn past_the_merge_the_optimal_beta_is_where_the_isola_dies_in_beta() {
    // Two independent routes: the extremum of β along the fold locus continued in (Ω, β),
    // and the 1-D search over β of the largest response with its isolas followed.
    let g: f64 = 0.05;
    let series = 2.0 * g - 9.0 / 16.0 * g * g;
    let p = Normalised {
        beta: series,
        ..lppf(0.007)
    };
    let grid: Vec<f64> = (0..12).map(|i| 0.01 + 0.18 * i as f64).collect();
    let l = loci(&p, Control::Nppf, &options(), Parameter::Beta, &grid).unwrap();
    let death = l
        .critical
        .iter()
        .find(|c| c.kind == CriticalKind::IsolaDeath)
        .expect("the isola dies as beta grows")
        .point
        .parameter;
    let fast = FrfOptions {
        skip_stability: true,
        ..options()
    };
    let o =
        optimal_beta_search(&p, &fast, 4.0 * series, &[series], Objective::Worst, |_| {}).unwrap();
    assert!(!o.at_bound);
    assert!(
        (o.beta - death).abs() < 2e-3 * death,
        "search {} vs locus {death}",
        o.beta
    );
    assert!(
        o.peak < 0.8 * o.at_rules[0],
        "{} vs eq. 37 {}",
        o.peak,
        o.at_rules[0]
    );
}
