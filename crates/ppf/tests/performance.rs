//! What a design achieves (`nppf_ppf::performance`), checked against values found
//! independently: the linear closed forms at a vanishing level, and direct time
//! integration of the worst case on an isola.

use nppf_engine::hb::{max_abs, sin_slot, time_value};
use nppf_engine::time::{steady_state, Classification, SteadyStateOptions};
use nppf_ppf::model::{Excitation, Setup};
use nppf_ppf::performance::{equal_peaks, predict, reduction_db, PredictionOptions};
use nppf_ppf::system::{normalised_system, Control};
use num_complex::Complex64;

/// Table 1 at the given levels (N).
fn table1_at(levels: &[f64]) -> Setup {
    Setup {
        excitation: Excitation::new(levels.to_vec()).unwrap(),
        ..Setup::table1()
    }
}

/// The largest of `f` over a fine grid of `[0.5, 2.5]`, refined by golden section.
fn max_over(f: impl Fn(f64) -> f64) -> f64 {
    let n = 200_000;
    let w = |i: usize| 0.5 + 2.0 * i as f64 / n as f64;
    let i = (0..=n)
        .max_by(|&a, &b| f(w(a)).total_cmp(&f(w(b))))
        .unwrap();
    let (mut lo, mut hi) = (w(i.saturating_sub(1)), w((i + 1).min(n)));
    for _ in 0..60 {
        let (a, b) = (lo + 0.382 * (hi - lo), lo + 0.618 * (hi - lo));
        if f(a) > f(b) {
            hi = b;
        } else {
            lo = a;
        }
    }
    f(0.5 * (lo + hi))
}

/// At 1 µN (δ ~ 1e-11) the responses are linear: no control peaks at
/// `1 / (2ζ sqrt(1 − ζ²))`, the LPPF at the maximum of eq. (7) with the primary's damping,
/// and the reductions are 20 log10 of their ratio.
#[test]
fn a_vanishing_level_gives_the_linear_closed_forms() {
    let perf = predict(&table1_at(&[1e-6]), &PredictionOptions::default(), |_| {}).unwrap();
    let n = &perf.design.normalised;
    let (g, a, zeta) = (n.g, n.alpha_opt, 0.01f64);
    let none = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
    let lppf = max_over(|w| {
        let s = Complex64::new(0.0, w);
        let c = s * s + 2.0 * a * s + 1.0;
        (c / ((s * s + 2.0 * zeta * s + 1.0) * c - g)).norm()
    });
    let l = &perf.levels[0];
    assert!((l.none.from_rest.amplitude - none).abs() < 1e-6 * none);
    assert!((l.lppf.from_rest.amplitude - lppf).abs() < 1e-6 * lppf);
    let s = perf.summary();
    let lv = &s.levels[0];
    let expected_db = 20.0 * (none / lppf).log10();
    assert!((lv.lppf.peak_reduction_db.unwrap() - expected_db).abs() < 1e-5);
    assert!((lv.lppf.worst_reduction_db.unwrap() - expected_db).abs() < 1e-5);
    // In SI units: receptance = |y1| / k_t, frequency = Ω ω1 / 2π.
    let k_t = 270.27;
    assert!((lv.none.max_receptance_m_per_n - none / k_t).abs() < 1e-6 * none / k_t);
    let f1 = (k_t / 0.093f64).sqrt() / std::f64::consts::TAU;
    let omega_peak = (1.0 - 2.0 * zeta * zeta).sqrt();
    assert!((lv.none.max_frequency_hz - omega_peak * f1).abs() < 1e-4 * f1);
    // Linear: nothing detached, the worst case is the response from rest, and both
    // controllers have equal peaks.
    for p in [&l.none, &l.lppf, &l.nppf] {
        assert!(p.detached.is_empty());
        assert_eq!(p.worst, p.from_rest);
    }
    assert!(lv.lppf.equal_peaks && lv.nppf.equal_peaks);
    assert!((reduction_db(10.0, 1.0) - 20.0).abs() < 1e-12);
}

/// At 20 mN (δ = 0.00405) the NPPF of eq. (37) has a stable isola far above its response
/// from rest: the worst case is that isola, which direct time integration started on it
/// confirms, while time integration from rest at the same frequency stays low.
#[test]
fn the_worst_case_is_a_stable_isola_that_time_integration_confirms() {
    let perf = predict(&table1_at(&[0.020]), &PredictionOptions::default(), |_| {}).unwrap();
    let p = &perf.levels[0].nppf;
    assert!(
        p.worst.amplitude > 3.0 * p.from_rest.amplitude,
        "worst {:?}, from rest {:?}",
        p.worst,
        p.from_rest
    );
    assert!(!p.equal_peaks());
    // The stable point of largest |y1| on the detached branches.
    let (omega, x) = p
        .detached
        .iter()
        .flat_map(|d| {
            let r = &d.response;
            r.points()
                .iter()
                .enumerate()
                .filter(move |(i, _)| r.stable(*i) == Some(true))
                .map(|(_, q)| (q.omega, q.x.clone()))
        })
        .max_by(|a, b| max_abs(&a.1, 2, 5, 0).total_cmp(&max_abs(&b.1, 2, 5, 0)))
        .expect("a stable detached point");
    let hb = max_abs(&x, 2, 5, 0);
    assert!(hb > 0.98 * p.worst.amplitude && hb <= p.worst.amplitude);
    let sys = normalised_system(&p.params, Control::Nppf).unwrap();
    let state: Vec<f64> = (0..2)
        .map(|d| time_value(&x, 2, 5, d, 0.0))
        .chain((0..2).map(|d| {
            (1..=5)
                .map(|k| k as f64 * omega * x[sin_slot(k) * 2 + d])
                .sum()
        }))
        .collect();
    let opts = SteadyStateOptions::default();
    let on = steady_state(&sys, omega, &state, &opts).unwrap();
    assert_eq!(on.classification, Classification::Periodic);
    assert!(
        (on.max_abs[0] - hb).abs() < 1e-3 * hb,
        "{} vs {hb}",
        on.max_abs[0]
    );
    let rest = steady_state(&sys, omega, &[0.0; 4], &opts).unwrap();
    assert!(
        rest.max_abs[0] < 0.5 * hb,
        "from rest {} vs isola {hb}",
        rest.max_abs[0]
    );
}

/// At the paper's δ = 0.003 (F = 17.24 mN on Table 1) the NPPF's main branch has two equal
/// peaks, but a stable isola lies above them: not an equal-peak design.
#[test]
fn an_isola_above_equal_main_peaks_is_not_equal_peaks() {
    let force = (0.003 * 270.27f64.powi(3) / 2e8).sqrt();
    let perf = predict(&table1_at(&[force]), &PredictionOptions::default(), |_| {}).unwrap();
    let p = &perf.levels[0].nppf;
    assert!((perf.levels[0].delta - 0.003).abs() < 1e-12);
    let main: Vec<f64> = p.peaks.iter().map(|q| q.amplitude).collect();
    assert!(equal_peaks(&main, p.from_rest.amplitude), "{main:?}");
    assert!(p.detached.iter().any(|d| d.max_stable.is_some()));
    assert!(p.worst.amplitude > 3.0 * p.from_rest.amplitude);
    assert!(!p.equal_peaks());
    assert!(!perf.summary().levels[0].nppf.equal_peaks);
}

/// Levels and controls run in parallel (rayon); the result is the serial one bit for bit
/// (`{:?}` prints every float exactly), and progress ends at 1.
#[test]
fn the_parallel_prediction_is_the_serial_one() {
    let setup = table1_at(&[0.004, 0.0165, 0.020]);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut last = 0.0;
        let perf = pool
            .install(|| predict(&setup, &PredictionOptions::default(), |f| last = f))
            .unwrap();
        (format!("{:?}", perf.levels), last)
    };
    let (serial, serial_end) = run(1);
    let (parallel, parallel_end) = run(3);
    assert_eq!(serial, parallel);
    assert!((serial_end - 1.0).abs() < 1e-12 && (parallel_end - 1.0).abs() < 1e-12);
}
