//! Forcing-dependent NPPF tuning. At δ = 0.005 (g = 0.05) the isola dominates every β up
//! to 6.39 times eq. (37), beyond the old search bound of 4 times: the search must go past
//! it, stop just where the isola vanishes (the objective is lower on neither side), and
//! never do worse than the rules. Just below that β the probe search alone misses the
//! isola (its one-term seeds have none there): continued in β from where the probes find
//! it, it counts.
//!
//! The from-rest objective (the main branch alone) is checked against a brute-force scan
//! of the main branch's largest peak over β, and against what it tunes: equal peaks. At
//! δ = 0.003 the two objectives give two β, each better than the other at its own figure.

use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::{frequency_response, peaks, FrfOptions, Peak};
use nppf_engine::hb::{max_abs, HbOptions};
use nppf_ppf::model::Normalised;
use nppf_ppf::system::{normalised_system, Control};
use nppf_ppf::tuning::forcing::{
    optimal_beta_search, robust_beta_search, worst_response, Objective, TrackedObjective,
};
use nppf_ppf::tuning::nppf::{beta_opt_exact, beta_opt_series};

const G: f64 = 0.05;

fn params(delta: f64) -> Normalised {
    Normalised {
        omega_1: 1.0,
        mu: 1.0,
        g: G,
        delta,
        beta: 0.0,
        alpha: (3.0 * G / (4.0 * (2.0 - G))).sqrt(),
        zeta: 0.01,
    }
}

fn options() -> FrfOptions {
    FrfOptions {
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
        ..Default::default()
    }
}

#[test]
fn the_search_goes_past_the_old_bound_to_where_the_isola_vanishes() {
    let (p, options) = (params(0.005), options());
    let rules = [beta_opt_series(G), beta_opt_exact(G).unwrap()];
    let old_bound = 4.0 * rules[0];
    let o = optimal_beta_search(&p, &options, old_bound, &rules, Objective::Worst, |_| {}).unwrap();
    assert!(!o.at_bound && !o.at_range_end, "{o:?}");
    assert!(o.beta > 1.5 * old_bound && o.beta < o.beta_max, "{o:?}");
    // Never above the rules, and the rules' values are no lower than the probe search's.
    for (&r, &v) in rules.iter().zip(&o.at_rules) {
        assert!(o.peak <= v, "optimum {} vs rule {v}", o.peak);
        let probes = worst_response(&Normalised { beta: r, ..p }, &options).unwrap();
        assert!(
            v >= probes * (1.0 - 1e-9),
            "rule {r}: {v} below the probes' {probes}"
        );
    }
    // A minimum: a step to the right is not lower (the main branch's peak grows with β),
    // and a step to the left is far higher (the isola, continued from eq. 37, is back).
    let h = 1e-3 * o.beta;
    let right = worst_response(
        &Normalised {
            beta: o.beta + h,
            ..p
        },
        &options,
    )
    .unwrap();
    assert!(right >= o.peak * (1.0 - 1e-9), "{right} right of {o:?}");
    let mut objective = TrackedObjective::new(&p, &options);
    objective.eval(rules[0]).unwrap();
    let left = objective.eval(o.beta - h).unwrap();
    assert!(left > 1.5 * o.peak, "{left} left of {o:?}");
}

/// Between 6.0 and 6.39 times eq. (37) at δ = 0.005 (H = 3) the isola still exists in the
/// H-harmonic balance (`max |y1|` 23.4 to 24.0) but the one-term seeds of the probe search
/// have none (13.8 to 14.3, the main branch): only its continuation in β, from eq. (37)
/// where the probes find it, counts it.
#[test]
fn an_isola_the_probes_miss_is_continued_in_beta() {
    let (p, options) = (params(0.005), options());
    let series = beta_opt_series(G);
    let mut objective = TrackedObjective::new(&p, &options);
    let at_rule = objective.eval(series).unwrap();
    assert!(at_rule > 20.0, "the isola at eq. (37): {at_rule}");
    for r in [6.05, 6.2, 6.35] {
        let beta = r * series;
        let tracked = objective.eval(beta).unwrap();
        let probes = worst_response(&Normalised { beta, ..p }, &options).unwrap();
        assert!(
            probes < 15.0 && tracked > 23.0,
            "{r} x eq. 37: tracked {tracked} vs probes {probes}"
        );
        // Evaluating again, with more known, never gives less (but for rounding: the isola
        // is traced again from another point).
        let again = objective.eval(beta).unwrap();
        assert!(
            again >= tracked * (1.0 - 1e-9),
            "{r}: again {again} vs {tracked}"
        );
    }
}

/// At δ = 0.003 the probe search finds by itself the isola that eq. (37) leaves (since
/// the continuation closes small isolas).
#[test]
fn the_probes_find_the_isola_eq_37_leaves_at_delta_0_003() {
    let p = Normalised {
        beta: beta_opt_series(G),
        ..params(0.003)
    };
    let probes = worst_response(&p, &options()).unwrap();
    assert!((probes - 23.59).abs() < 0.01, "{probes}");
}

/// The objective over 0 to 40 times eq. (37) at three δ, printed (H = 5): the isola's
/// plateau, the drop where it vanishes, the main branch's peak growing after it.
#[test]
#[ignore = "about 10 s: cargo test --release -p nppf-ppf --test forcing_tuning -- --ignored --nocapture"]
fn objective_over_a_wide_range_of_beta() {
    let options = FrfOptions {
        hb: HbOptions::default(),
        ..options()
    };
    let series = beta_opt_series(G);
    for delta in [0.005, 0.007, 0.01] {
        let p = params(delta);
        let mut objective = TrackedObjective::new(&p, &options);
        let values: Vec<(f64, f64)> = (0..=80)
            .map(|i| {
                let r = i as f64 / 2.0;
                (r, objective.eval(r * series).unwrap())
            })
            .collect();
        let drop = values
            .windows(2)
            .max_by(|a, b| (a[0].1 - a[1].1).total_cmp(&(b[0].1 - b[1].1)))
            .unwrap();
        println!(
            "delta {delta}: {:.3} at eq. (37), drop from {:.3} to {:.3} between {} and {} times it, {:.3} at 40 times",
            values[2].1, drop[0].1, drop[1].1, drop[0].0, drop[1].0, values[80].1
        );
        // After the drop the objective only grows: the minimum is at the drop.
        let after = values.iter().position(|v| v.0 == drop[1].0).unwrap();
        assert!(values[after..].windows(2).all(|w| w[1].1 >= w[0].1));
        assert!(drop[0].1 - drop[1].1 > 3.0);
    }
}

/// The refined peaks of the main branch (continued from the low end of the range) of the
/// NPPF with parameters `p`, largest first: computed here from the engine directly.
fn main_branch_peaks(p: &Normalised, options: &FrfOptions) -> Vec<Peak> {
    let sys = normalised_system(p, Control::Nppf).unwrap();
    let h = options.hb.harmonics;
    let r = frequency_response(&sys, options, |_| {}).unwrap();
    let mut found = peaks(&sys, options, &r, |x| max_abs(x, 2, h, 0)).unwrap();
    found.sort_by(|a, b| b.amplitude.total_cmp(&a.amplitude));
    found
}

/// The from-rest optimum at δ = 0.003 (H = 3) against a brute-force scan of the main
/// branch's largest peak over β in [0, 0.4] (step 0.0025): no scanned β does better, the
/// β is within one step of the scan's best, and there the main branch's two resonances are
/// equal (to 1e-4; what eq. 36 asks at first order in δ), unlike at eq. (37) (2.5 % apart).
#[test]
fn the_from_rest_optimum_is_the_main_branch_minimax() {
    let (p, options) = (params(0.003), options());
    let rules = [beta_opt_series(G), beta_opt_exact(G).unwrap()];
    let o = optimal_beta_search(
        &p,
        &options,
        4.0 * rules[1],
        &rules,
        Objective::FromRest,
        |_| {},
    )
    .unwrap();
    assert_eq!(o.objective, Objective::FromRest);
    assert!(!o.at_bound && !o.at_range_end, "{o:?}");
    assert_eq!(o.peak, o.largest.from_rest.peak);
    let largest = |beta: f64| main_branch_peaks(&Normalised { beta, ..p }, &options)[0].amplitude;
    let scan: Vec<(f64, f64)> = (0..=160)
        .map(|i| {
            let beta = 0.0025 * i as f64;
            (beta, largest(beta))
        })
        .collect();
    let best = scan
        .iter()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .copied()
        .unwrap();
    assert!(o.peak <= best.1 * (1.0 + 1e-9), "{o:?} vs scan {best:?}");
    assert!((o.beta - best.0).abs() <= 0.0025, "{o:?} vs scan {best:?}");
    assert!((o.peak - largest(o.beta)).abs() < 1e-9 * o.peak, "{o:?}");
    // Equal peaks at the optimum (the minimax of a rising and a falling resonance), not at
    // eq. (37).
    let two = |beta: f64| {
        let pk = main_branch_peaks(&Normalised { beta, ..p }, &options);
        assert!(pk.len() >= 2, "{beta}: {} peaks", pk.len());
        (pk[0].amplitude - pk[1].amplitude) / pk[0].amplitude
    };
    assert!(
        two(o.beta) < 1e-4,
        "unequal peaks at the optimum: {}",
        two(o.beta)
    );
    assert!(two(rules[0]) > 1e-2, "eq. (37): {}", two(rules[0]));
}

/// At δ = 0.003 the two objectives give two β: eq. (37) and the from-rest optimum leave
/// the isola (max |y1| above 20), the worst-case optimum removes it at a larger β and pays
/// for it on the main branch. Each optimum is no worse than the other at its own figure,
/// and both figures are reported for both.
#[test]
fn the_two_objectives_differ_at_delta_0_003() {
    let (p, options) = (params(0.003), options());
    let rules = [beta_opt_series(G), beta_opt_exact(G).unwrap()];
    let search = |objective| {
        optimal_beta_search(&p, &options, 4.0 * rules[1], &rules, objective, |_| {}).unwrap()
    };
    let (worst, rest) = (search(Objective::Worst), search(Objective::FromRest));
    assert!(
        worst.largest.worst.peak <= rest.largest.worst.peak,
        "{worst:?} {rest:?}"
    );
    assert!(
        rest.largest.from_rest.peak <= worst.largest.from_rest.peak,
        "{worst:?} {rest:?}"
    );
    assert!(worst.beta > 1.1 * rest.beta, "{worst:?} {rest:?}");
    assert!(rest.largest.worst.peak > 20.0 && worst.largest.worst.peak < 8.0);
    // The worst figure of the from-rest optimum is at least what the probes alone find.
    let probes = worst_response(
        &Normalised {
            beta: rest.beta,
            ..p
        },
        &options,
    )
    .unwrap();
    assert!(
        rest.largest.worst.peak >= probes * (1.0 - 1e-9),
        "{probes} {rest:?}"
    );
    // Never above each other's figures at the rules, and the main branch below the worst.
    for o in [&worst, &rest] {
        for l in std::iter::once(&o.largest).chain(&o.rules_largest) {
            assert!(l.from_rest.peak <= l.worst.peak, "{o:?}");
        }
        for (l, v) in o.rules_largest.iter().zip(&o.at_rules) {
            assert!(o.peak <= *v && l.get(o.objective).peak == *v, "{o:?}");
        }
    }
}

/// The robust from-rest β over two δ: its figure is the larger of the two main branches'
/// largest peaks there, computed here directly; and no worse than the β optimal at either.
#[test]
fn the_robust_from_rest_figure_is_the_largest_over_delta() {
    let options = options();
    let rules = [beta_opt_series(G), beta_opt_exact(G).unwrap()];
    let deltas = [0.002, 0.003];
    let mut steps = 0;
    let r = robust_beta_search(
        &params(0.0),
        &deltas,
        &options,
        4.0 * rules[1],
        &rules,
        Objective::FromRest,
        |s| {
            steps += 1;
            assert_eq!(s.evaluations, steps);
        },
    )
    .unwrap();
    assert_eq!(steps, r.evaluations);
    let at = |delta: f64, beta: f64| {
        main_branch_peaks(
            &Normalised {
                beta,
                ..params(delta)
            },
            &options,
        )[0]
        .amplitude
    };
    let direct = deltas.iter().map(|&d| at(d, r.beta)).fold(0.0, f64::max);
    assert!((r.peak - direct).abs() < 1e-9 * direct, "{r:?} vs {direct}");
    for &d in &deltas {
        let o = optimal_beta_search(
            &params(d),
            &options,
            4.0 * rules[1],
            &rules,
            Objective::FromRest,
            |_| {},
        )
        .unwrap();
        let there = deltas.iter().map(|&e| at(e, o.beta)).fold(0.0, f64::max);
        assert!(r.peak <= there * (1.0 + 1e-9), "{d}: {r:?} vs {there}");
    }
}
