//! The Neimark-Sacker locus of the NPPF test system (g = 0.05, eq. 37), continued in
//! `(Ω, s)` with `δ = 0.008 s`, against two other methods: the monodromy matrix of direct
//! time integration (a complex pair on the unit circle) and the Neimark-Sacker points that
//! frequency responses at other δ locate from Hill's exponents.

mod support;

use nppf_engine::bifurcation::BifurcationKind;
use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::{frequency_response, FrfOptions};
use nppf_engine::hb::{sin_slot, time_value, HarmonicBalance, HbOptions};
use nppf_engine::locus::{
    critical_frequency, neimark_sacker_locus, Family, LocusEnd, LocusOptions,
};
use nppf_engine::time::{monodromy, Dop853Options};
use support::nppf;

const H: usize = 9;
const DELTA: f64 = 0.008;

fn options() -> FrfOptions {
    FrfOptions {
        hb: HbOptions {
            harmonics: H,
            time_samples: None,
        },
        continuation: ContinuationOptions {
            omega_start: 0.6,
            omega_end: 1.5,
            ..Default::default()
        },
        skip_stability: false,
        ..Default::default()
    }
}

#[test]
fn the_neimark_sacker_locus_has_multipliers_on_the_unit_circle() {
    let sys = nppf(DELTA);
    let r = frequency_response(&sys, &options(), |_| {}).unwrap();
    let ns: Vec<_> = r
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::NeimarkSacker && b.located)
        .collect();
    assert!(
        !ns.is_empty(),
        "the NPPF at delta = 0.008 has Neimark-Sacker points"
    );
    // κ from the critical multipliers against Hill's exponent nearest the axis.
    let kappa = critical_frequency(ns[0]).expect("a complex pair");
    let mut hb = HarmonicBalance::new(&sys, options().hb).unwrap();
    let hill = nppf_engine::stability::hill(&mut hb, &ns[0].x, ns[0].omega).unwrap();
    let nearest = hill
        .exponents
        .iter()
        .filter(|l| l.im > 0.0 && l.im < 0.5 * ns[0].omega)
        .min_by(|a, b| a.re.abs().total_cmp(&b.re.abs()))
        .unwrap();
    assert!(
        (nearest.im - kappa).abs() < 1e-8 * kappa,
        "{nearest} vs {kappa}"
    );
    // δ = 0.008 p: the family scales the nonlinear forces.
    let mut family = Family::nonlinear_scale(&sys, options().hb).unwrap();
    let locus_options = LocusOptions {
        omega: (0.6, 1.5),
        parameter: (0.6, 1.2),
        ..Default::default()
    };
    let l = neimark_sacker_locus(
        &mut family,
        &ns[0].x,
        ns[0].omega,
        1.0,
        kappa,
        locus_options,
    )
    .unwrap();
    assert!(
        l.points.len() > 10,
        "{} points, ends {:?}",
        l.points.len(),
        l.ends
    );
    // Below, the pair of multipliers meets at +1: the locus ends on the fold locus.
    assert!(l.ends.contains(&LocusEnd::Degenerate), "{:?}", l.ends);
    let spread = l.points.iter().map(|p| p.parameter).fold(0.0f64, f64::max)
        - l.points
            .iter()
            .map(|p| p.parameter)
            .fold(f64::INFINITY, f64::min);
    assert!(spread > 0.1, "the locus spans delta: {spread}");
    let n = sys.dofs();
    // Below δ ≈ 0.0065 the locus ends where the pair meets at +1 (κ → 0, the fold locus,
    // close to the isola's merge); the checks take points away from that end.
    let away: Vec<_> = l
        .points
        .iter()
        .filter(|p| p.parameter * DELTA > 0.007)
        .collect();
    assert!(away.len() > 10);
    for p in away.iter().step_by(away.len() / 4) {
        let delta = p.parameter * DELTA;
        let s = nppf(delta);
        // Time integration over one period from the harmonic-balance state.
        let q: Vec<f64> = (0..n).map(|i| time_value(&p.x, n, H, i, 0.0)).collect();
        let qd: Vec<f64> = (0..n)
            .map(|i| {
                (1..=H)
                    .map(|k| k as f64 * p.omega * p.x[sin_slot(k) * n + i])
                    .sum()
            })
            .collect();
        let m = monodromy(
            &s,
            p.omega,
            &q,
            &qd,
            &Dop853Options::default().with_tolerances(1e-12, 1e-14),
        )
        .unwrap();
        let on_circle = m
            .multipliers
            .iter()
            .filter(|mu| mu.im.abs() > 1e-3)
            .map(|mu| (mu.norm() - 1.0).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(
            on_circle < 1e-5,
            "delta = {delta}, Omega = {}: |mu| - 1 = {on_circle:e}",
            p.omega
        );
        // The frequency response at this δ locates a Neimark-Sacker point here.
        let rr = frequency_response(&s, &options(), |_| {}).unwrap();
        let nearest = rr
            .bifurcations
            .iter()
            .filter(|b| b.kind == BifurcationKind::NeimarkSacker)
            .map(|b| (b.omega - p.omega).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest < 1e-6,
            "delta = {delta}: nearest located point {nearest:e} from {}",
            p.omega
        );
    }
}

#[test]
fn a_start_off_the_locus_is_refused() {
    let sys = nppf(DELTA);
    let x = HarmonicBalance::new(&sys, options().hb)
        .unwrap()
        .linear_solution(0.6)
        .unwrap();
    let mut family = Family::nonlinear_scale(&sys, options().hb).unwrap();
    let options = LocusOptions {
        parameter: (0.5, 1.5),
        ..Default::default()
    };
    assert!(neimark_sacker_locus(&mut family, &x, 0.6, 1.0, 0.1, options).is_err());
    assert!(neimark_sacker_locus(&mut family, &x, 0.6, 1.0, 0.0, options).is_err());
}
