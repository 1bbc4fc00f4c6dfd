//! Forcing-dependent NPPF tuning: the optimised beta is no worse than either rule and than
//! any beta of an independent fine scan.

use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::FrfOptions;
use nppf_engine::hb::HbOptions;
use nppf_ppf::model::Normalised;
use nppf_ppf::tuning::forcing::{optimal_beta, worst_response};
use nppf_ppf::tuning::nppf::{beta_opt_exact, beta_opt_series};

#[test]
fn optimal_beta_beats_the_rules_and_a_fine_scan() {
    let g: f64 = 0.05;
    let p = Normalised {
        omega_1: 1.0,
        mu: 1.0,
        g,
        delta: 0.005,
        beta: 0.0,
        alpha: (3.0 * g / (4.0 * (2.0 - g))).sqrt(),
        zeta: 0.01,
    };
    let options = FrfOptions {
        hb: HbOptions {
            harmonics: 3,
            time_samples: None,
        },
        continuation: ContinuationOptions {
            omega_start: 0.6,
            omega_end: 2.4,
            ..Default::default()
        },
        skip_stability: true,
    };
    let rules = [beta_opt_series(g), beta_opt_exact(g).unwrap()];
    let beta_max = 4.0 * rules[0];
    let (beta, peak) = optimal_beta(&p, &options, beta_max, &rules).unwrap();
    for r in rules {
        let at_rule = worst_response(&Normalised { beta: r, ..p }, &options).unwrap();
        assert!(peak <= at_rule + 1e-12, "optimum {peak} vs rule {at_rule}");
    }
    // An independent scan on a different grid finds nothing noticeably lower.
    for i in 0..=24 {
        let b = beta_max * (i as f64 + 0.5) / 25.0;
        let v = worst_response(&Normalised { beta: b, ..p }, &options).unwrap();
        assert!(
            v >= peak * (1.0 - 2e-3),
            "beta {b}: {v} below the optimum {peak} at {beta}"
        );
    }
}
