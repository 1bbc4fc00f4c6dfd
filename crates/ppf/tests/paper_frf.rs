//! The frequency responses of section 2.4 (Figures 4 and 5) by the harmonic-balance engine,
//! and the linear case against the closed-form receptance eq. (7).

use nppf_engine::bifurcation::BifurcationKind;
use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::{frequency_response, FrequencyResponse, FrfOptions};
use nppf_engine::hb::{amplitude_h1, max_abs, HbOptions};
use nppf_ppf::model::Normalised;
use nppf_ppf::system::{normalised_system, Control};
use num_complex::Complex64;

const G: f64 = 0.05;

/// μ = 1 (eq. 11), α from eq. (14), β from eq. (37) times `beta_ratio`, ζ = 1 %.
fn paper_params(delta: f64, beta_ratio: f64) -> Normalised {
    Normalised {
        omega_1: 1.0,
        mu: 1.0,
        g: G,
        delta,
        beta: (2.0 * G - 9.0 / 16.0 * G * G) * beta_ratio,
        alpha: (3.0 * G / (4.0 * (2.0 - G))).sqrt(),
        zeta: 0.01,
    }
}

fn frf(p: &Normalised, control: Control) -> FrequencyResponse {
    frf_range(p, control, 1.5)
}

fn frf_range(p: &Normalised, control: Control, omega_end: f64) -> FrequencyResponse {
    let sys = normalised_system(p, control).unwrap();
    let options = FrfOptions {
        hb: HbOptions::default(),
        continuation: ContinuationOptions {
            omega_start: 0.6,
            omega_end,
            ..Default::default()
        },
        skip_stability: false,
        ..Default::default()
    };
    let r = frequency_response(&sys, &options, |_| {}).unwrap();
    assert!(r.branch.termination.is_complete());
    r
}

/// Local maxima of max_t |y1| along the branch.
fn peaks(r: &FrequencyResponse) -> Vec<(f64, f64)> {
    let a: Vec<f64> = r
        .points()
        .iter()
        .map(|p| max_abs(&p.x, 2, r.harmonics, 0))
        .collect();
    (1..a.len() - 1)
        .filter(|&i| a[i] > a[i - 1] && a[i] >= a[i + 1])
        .map(|i| (r.points()[i].omega, a[i]))
        .collect()
}

fn count(r: &FrequencyResponse, kind: BifurcationKind) -> usize {
    r.bifurcations.iter().filter(|b| b.kind == kind).count()
}

#[test]
fn linear_lppf_matches_the_receptance_of_eq_7() {
    let mut p = paper_params(0.0, 0.0);
    p.zeta = 0.0;
    let r = frf(&p, Control::Lppf);
    let (a, m) = (p.alpha, p.mu);
    for pt in r.points() {
        let s = Complex64::new(0.0, pt.omega);
        let num = s * s + 2.0 * a * m * s + m * m;
        let den =
            s.powi(4) + 2.0 * a * m * s.powi(3) + m * m * s * s + s * s + 2.0 * a * m * s + m * m
                - G;
        let exact = (num / den).norm();
        assert!(
            (amplitude_h1(&pt.x, 2, 0) - exact).abs() < 1e-9 * exact,
            "Omega {}",
            pt.omega
        );
        // A linear response has no higher harmonics.
        assert!((max_abs(&pt.x, 2, 5, 0) - exact).abs() < 1e-9 * exact);
    }
    assert!(r.bifurcations.is_empty());
    assert!((0..r.points().len()).all(|i| r.stable(i) == Some(true)));
}

#[test]
fn figure_4a_equal_peaks_at_beta_opt_and_folds_at_four_times() {
    let opt = frf(&paper_params(0.003, 1.0), Control::Nppf);
    let pk = peaks(&opt);
    assert_eq!(pk.len(), 2, "{pk:?}");
    assert!((pk[0].1 - pk[1].1).abs() / pk[0].1 < 0.05, "{pk:?}");
    assert!(opt.bifurcations.is_empty());

    // β/β_opt = 1/4 … 4: the first peak rises with β, the second falls.
    let quarter = peaks(&frf(&paper_params(0.003, 0.25), Control::Nppf));
    assert!(
        quarter[0].1 < pk[0].1 && quarter[1].1 > pk[1].1,
        "{quarter:?} vs {pk:?}"
    );

    let four = frf(&paper_params(0.003, 4.0), Control::Nppf);
    assert_eq!(
        count(&four, BifurcationKind::Fold),
        2,
        "{:?}",
        four.bifurcations
    );
    assert_eq!(count(&four, BifurcationKind::NeimarkSacker), 0);
    for b in &four.bifurcations {
        // A fold has a multiplier at +1.
        assert!(
            b.critical_multipliers
                .iter()
                .any(|m| (m - 1.0).norm() < 1e-6),
            "{b:?}"
        );
    }
}

#[test]
fn figure_4b_and_5a_lppf_detunes_where_nppf_does_not() {
    let lppf = peaks(&frf(&paper_params(0.003, 0.0), Control::Lppf));
    let nppf = peaks(&frf(&paper_params(0.003, 1.0), Control::Nppf));
    let ratio = |p: &[(f64, f64)]| p[1].1 / p[0].1;
    assert!(ratio(&lppf) > 1.3, "LPPF {lppf:?}");
    assert!((ratio(&nppf) - 1.0).abs() < 0.05, "NPPF {nppf:?}");
    // Weak forcing: the LPPF keeps its linear equal peaks.
    let weak = peaks(&frf(&paper_params(0.0001, 0.0), Control::Lppf));
    assert!((ratio(&weak) - 1.0).abs() < 0.03, "{weak:?}");
}

#[test]
fn figure_5b_nppf_at_delta_0_008_has_a_neimark_sacker_pair() {
    let r = frf(&paper_params(0.008, 1.0), Control::Nppf);
    assert_eq!(
        count(&r, BifurcationKind::NeimarkSacker),
        2,
        "{:?}",
        r.bifurcations
    );
    let ns: Vec<_> = r
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::NeimarkSacker)
        .collect();
    for b in &ns {
        // A complex pair on the unit circle.
        assert!(
            b.critical_multipliers
                .iter()
                .all(|m| (m.norm() - 1.0).abs() < 1e-6 && m.im.abs() > 1e-3),
            "{b:?}"
        );
    }
    // Figure 5(c)'s Ω = 1.16 lies between them, on the unstable stretch.
    let (lo, hi) = (ns[0].omega.min(ns[1].omega), ns[0].omega.max(ns[1].omega));
    assert!(lo < 1.16 && 1.16 < hi, "{lo} {hi}");
}

#[test]
fn figure_5b_full_range_has_both_folds_of_the_merged_branch() {
    // Over [0.6, 2.2] the δ = 0.008 NPPF branch climbs to its fold near Ω = 2.05 and comes
    // back to a second fold near 1.18 (the "first fold" where the paper's quasi-periodic
    // branch breaks): both must be found and located, and no step may jump across a tip.
    let r = frf_range(&paper_params(0.008, 1.0), Control::Nppf, 2.2);
    assert_eq!(count(&r, BifurcationKind::Fold), 2, "{:?}", r.bifurcations);
    assert_eq!(count(&r, BifurcationKind::NeimarkSacker), 2);
    assert!(r.bifurcations.iter().all(|b| b.located));
    let folds: Vec<f64> = r
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::Fold)
        .map(|b| b.omega)
        .collect();
    assert!(
        folds.iter().any(|&w| w > 2.0) && folds.iter().any(|&w| w < 1.3),
        "{folds:?}"
    );
    // Consecutive points are close in the relative (scaled) sense of the continuation.
    for w in r.points().windows(2) {
        let scale = w[0].x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let dx = w[0]
            .x
            .iter()
            .zip(&w[1].x)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            dx < 0.25 * scale,
            "jump between Omega {} and {}",
            w[0].omega,
            w[1].omega
        );
    }
}
