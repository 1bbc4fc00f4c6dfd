//! The fold locus of the Duffing oscillator `q'' + 2ζ q' + q + s γ q³ = F cos Ωt`, continued
//! in `(Ω, s)`, against the closed form of its one-term balance: every point satisfies the
//! fold condition, and the smallest `s` on the locus is the cusp, where the bistable range
//! is born.

mod support;

use nalgebra::DMatrix;
use nppf_engine::bifurcation::BifurcationKind;
use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::{frequency_response, FrfOptions};
use nppf_engine::hb::HbOptions;
use nppf_engine::locus::{fold_locus, Family, LocusEnd, LocusOptions};
use nppf_engine::system::MechanicalSystem;

const ZETA: f64 = 0.05;
const GAMMA: f64 = 0.5;
const FORCE: f64 = 0.3;

fn duffing() -> MechanicalSystem {
    support::duffing(ZETA, GAMMA, FORCE)
}

fn frf_options(harmonics: usize) -> FrfOptions {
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

fn locus_options() -> LocusOptions {
    LocusOptions {
        omega: (0.5, 2.5),
        parameter: (0.02, 2.0),
        ..Default::default()
    }
}

/// `G(u, w) = u [(1 − w + k u)² + 4ζ² w] − F²` with `u = A²`, `w = Ω²`, `k = 3 s γ / 4`,
/// and `∂G/∂u`, which vanishes at a fold.
fn closed_form(u: f64, w: f64, s: f64) -> (f64, f64) {
    let k = 0.75 * s * GAMMA;
    let d = 1.0 - w + k * u;
    let c = 4.0 * ZETA * ZETA * w;
    (u * (d * d + c) - FORCE * FORCE, d * d + c + 2.0 * k * u * d)
}

/// The cusp (`G = G_u = G_uu = 0`): `Ω² − 2√3 ζ Ω − 1 = 0`, `u = 3F² / (16 ζ² Ω²)`,
/// `k u = 4 ζ Ω / √3`. Returns `(Ω, s, A)`.
fn cusp() -> (f64, f64, f64) {
    let r3 = 3f64.sqrt();
    let omega = r3 * ZETA + (3.0 * ZETA * ZETA + 1.0).sqrt();
    let u = 3.0 * FORCE * FORCE / (16.0 * ZETA * ZETA * omega * omega);
    let k = 4.0 * ZETA * omega / r3 / u;
    (omega, k / (0.75 * GAMMA), u.sqrt())
}

#[test]
fn one_harmonic_fold_locus_is_the_closed_form_fold_and_ends_at_the_cusp() {
    let sys = duffing();
    let options = frf_options(1);
    let frf = frequency_response(&sys, &options, |_| {}).unwrap();
    let folds: Vec<_> = frf
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::Fold)
        .collect();
    assert_eq!(folds.len(), 2, "the hardening Duffing has two folds");
    let mut family = Family::nonlinear_scale(&sys, options.hb).unwrap();
    let locus = fold_locus(
        &mut family,
        &folds[0].x,
        folds[0].omega,
        1.0,
        locus_options(),
    )
    .unwrap();
    assert_eq!(locus.ends, [LocusEnd::LeftRange; 2], "{:?}", locus.ends);
    assert!(locus.points.len() > 20);
    for p in &locus.points {
        let u = p.x[1] * p.x[1] + p.x[2] * p.x[2];
        let (g, gu) = closed_form(u, p.omega * p.omega, p.parameter);
        assert!(g.abs() < 1e-8, "G = {g:e} at {p:?}");
        // ∂G/∂u against its own size, (1 − w + k u)² + 4ζ²w.
        let k = 0.75 * p.parameter * GAMMA;
        let size = (1.0 - p.omega * p.omega + k * u).powi(2) + 4.0 * ZETA * ZETA * p.omega.powi(2);
        assert!(gu.abs() < 1e-7 * size.max(1e-3), "G_u = {gu:e} at {p:?}");
    }
    // The locus passes through both folds of the frequency response at s = 1.
    for f in &folds {
        let near = locus
            .points
            .windows(2)
            .filter(|w| (w[0].parameter - 1.0) * (w[1].parameter - 1.0) <= 0.0)
            .any(|w| (w[0].omega - f.omega).abs() < 0.05);
        assert!(near, "fold at Omega = {} not on the locus", f.omega);
    }
    let (omega_c, s_c, a_c) = cusp();
    assert_eq!(locus.extrema.len(), 1, "{:?}", locus.extrema);
    let e = &locus.extrema[0];
    assert!(e.located && !e.maximum && e.cusp, "{e:?}");
    let a = (e.point.x[1].powi(2) + e.point.x[2].powi(2)).sqrt();
    assert!(
        (e.point.parameter - s_c).abs() < 1e-7 * s_c,
        "s = {} vs {s_c}",
        e.point.parameter
    );
    assert!(
        (e.point.omega - omega_c).abs() < 1e-6,
        "Omega = {} vs {omega_c}",
        e.point.omega
    );
    assert!((a - a_c).abs() < 1e-5 * a_c, "A = {a} vs {a_c}");
}

#[test]
fn bad_starts_and_ranges_are_refused() {
    let sys = duffing();
    let mut family = Family::nonlinear_scale(&sys, frf_options(3).hb).unwrap();
    let len = family.len();
    let x = vec![0.1; len];
    let bad_range = LocusOptions {
        parameter: (1.5, 2.0),
        ..locus_options()
    };
    assert!(fold_locus(&mut family, &x, 1.0, 1.0, bad_range).is_err());
    assert!(fold_locus(&mut family, &x[1..], 1.0, 1.0, locus_options()).is_err());
    assert!(fold_locus(&mut family, &x, -1.0, 1.0, locus_options()).is_err());
    let empty = LocusOptions {
        parameter: (1.0, 1.0),
        ..locus_options()
    };
    assert!(fold_locus(&mut family, &x, 1.0, 1.0, empty).is_err());
    // Far from any fold (the linear regime at low frequency) the start is refused.
    let linear = nppf_engine::hb::HarmonicBalance::new(&sys, frf_options(3).hb)
        .unwrap()
        .linear_solution(0.5)
        .unwrap();
    assert!(fold_locus(&mut family, &linear, 0.5, 1.0, locus_options()).is_err());
}

/// The Duffing oscillator with damping ratio `zeta` and cubic coefficient `gamma`.
fn duffing_with(zeta: f64, gamma: f64) -> MechanicalSystem {
    support::duffing(zeta, gamma, FORCE)
}

#[test]
fn a_family_between_two_systems_continues_in_any_affine_parameter() {
    let options = frf_options(1);
    let sys = duffing();
    let frf = frequency_response(&sys, &options, |_| {}).unwrap();
    let fold = frf
        .bifurcations
        .iter()
        .find(|b| b.kind == BifurcationKind::Fold)
        .unwrap();
    // p = γ itself, between γ = 0 and γ = 1: the cusp at the γ of the nonlinear scale.
    let (a, b) = (duffing_with(ZETA, 0.0), duffing_with(ZETA, 1.0));
    let mut family = Family::between(&a, &b, options.hb).unwrap();
    let by_gamma = LocusOptions {
        parameter: (0.01, 1.0),
        ..locus_options()
    };
    let l = fold_locus(&mut family, &fold.x, fold.omega, GAMMA, by_gamma).unwrap();
    let (_, s_c, _) = cusp();
    assert_eq!(l.extrema.len(), 1);
    let gamma_c = l.extrema[0].point.parameter;
    assert!((gamma_c - s_c * GAMMA).abs() < 1e-7 * gamma_c, "{gamma_c}");

    // p = ζ, between ζ = 0 and ζ = 1 at γ = 0.5: the hysteresis closes at a cusp where ζ is
    // largest. Closed form: Ω = √3 ζ + √(3ζ² + 1) and 64 ζ³ Ω³ / (3√3 F²) = 3γ/4, solved here
    // by bisection on ζ.
    let residual = |z: f64| {
        let w = 3f64.sqrt() * z + (3.0 * z * z + 1.0).sqrt();
        64.0 * (z * w).powi(3) / (3.0 * 3f64.sqrt() * FORCE * FORCE) - 0.75 * GAMMA
    };
    let (mut lo, mut hi) = (1e-3, 0.5);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if residual(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let zeta_c = 0.5 * (lo + hi);
    let (a, b) = (duffing_with(0.0, GAMMA), duffing_with(1.0, GAMMA));
    let mut family = Family::between(&a, &b, options.hb).unwrap();
    let by_zeta = LocusOptions {
        parameter: (0.005, 0.5),
        ..locus_options()
    };
    let l = fold_locus(&mut family, &fold.x, fold.omega, ZETA, by_zeta).unwrap();
    assert_eq!(l.extrema.len(), 1, "{:?}", l.extrema);
    let e = &l.extrema[0];
    assert!(e.located && e.maximum && e.cusp, "{e:?}");
    assert!(
        (e.point.parameter - zeta_c).abs() < 1e-8,
        "{} vs {zeta_c}",
        e.point.parameter
    );
    // Systems of different sizes do not make a family.
    let two = MechanicalSystem::new(
        DMatrix::identity(2, 2),
        DMatrix::zeros(2, 2),
        DMatrix::identity(2, 2),
        vec![1.0, 0.0],
        vec![],
    )
    .unwrap();
    assert!(Family::between(&a, &two, options.hb).is_err());
}
