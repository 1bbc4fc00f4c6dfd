//! Frequency sweeps by time integration: the hysteresis of a Duffing oscillator in stepped
//! sweeps up and down, with the jumps at the folds of the one-term closed form, and the
//! continuous linear sine sweep, whose envelope tends to the receptance as the sweep slows
//! and whose jumps trail the folds.

use std::f64::consts::TAU;

use nalgebra::DMatrix;
use nppf_engine::system::{MechanicalSystem, NonlinearElement};
use nppf_engine::time::{
    linear_sweep, omega_steps, stepped_sweep, Classification, LinearSweepOptions, SteadyState,
    SteadyStateOptions, SweepRecord,
};
use nppf_engine::EngineError;
use num_complex::Complex64;

fn sdof(c: f64, f: f64, cubic: f64) -> MechanicalSystem {
    let one = |v| DMatrix::from_element(1, 1, v);
    let nonlinear = if cubic == 0.0 {
        vec![]
    } else {
        vec![NonlinearElement::cubic(0, None, cubic)]
    };
    MechanicalSystem::new(one(1.0), one(c), one(1.0), vec![f], nonlinear).unwrap()
}

/// q'' + 0.1 q' + q + 0.5 q³ = 0.3 cos(Ω t).
fn duffing() -> MechanicalSystem {
    sdof(0.1, 0.3, 0.5)
}

/// The one-term harmonic balance of [`duffing`]: `G(u, w) = u [(1 − w + 0.375 u)² + 0.01 w]
/// − 0.09 = 0` with `u = A²`, `w = Ω²`, and its derivative `∂G/∂u`.
fn closed_form(u: f64, w: f64) -> (f64, f64) {
    let p = 1.0 - w + 0.375 * u;
    (
        u * (p * p + 0.01 * w) - 0.09,
        p * p + 0.01 * w + 0.75 * u * p,
    )
}

/// A fold of the closed form (`G = 0`, `∂G/∂u = 0`) by Newton's method from `(u, w)`;
/// returns `(A, Ω)`.
fn fold(mut u: f64, mut w: f64) -> (f64, f64) {
    for _ in 0..50 {
        let (g, gu) = closed_form(u, w);
        let p = 1.0 - w + 0.375 * u;
        // Jacobian of (G, G_u) with respect to (u, w).
        let (a, b) = (gu, u * (-2.0 * p + 0.01));
        let (c, d) = (1.5 * p + 0.28125 * u, -2.0 * p + 0.01 - 0.75 * u);
        let det = a * d - b * c;
        u -= (d * g - b * gu) / det;
        w -= (a * gu - c * g) / det;
    }
    let (g, gu) = closed_form(u, w);
    assert!(g.abs() < 1e-14 && gu.abs() < 1e-14 && u > 0.0 && w > 0.0);
    (u.sqrt(), w.sqrt())
}

/// The largest root `A` of the closed form at `Ω`, by bisection on `G(u) = 0` from above
/// (G grows like u³ for large u and is negative at u = 0).
fn largest_amplitude(omega: f64) -> f64 {
    let w = omega * omega;
    let mut hi = 100.0;
    // Step down until G changes sign, then bisect.
    let mut lo = hi;
    while closed_form(lo, w).0 > 0.0 {
        hi = lo;
        lo *= 0.99;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if closed_form(mid, w).0 > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo.sqrt()
}

/// Index `i` of the largest jump of max |q| between steps `i` and `i + 1`, and its ratio.
fn largest_jump(results: &[SteadyState]) -> (usize, f64) {
    results
        .windows(2)
        .enumerate()
        .map(|(i, w)| {
            let (a, b) = (w[0].max_abs[0], w[1].max_abs[0]);
            (i, a.max(b) / a.min(b))
        })
        .max_by(|x, y| x.1.total_cmp(&y.1))
        .unwrap()
}

#[test]
fn stepped_sweeps_show_the_hysteresis_between_the_folds() {
    let (a_low, lower) = fold(0.5, 1.6);
    let (a_high, upper) = fold(4.0, 2.4);
    println!(
        "closed-form folds: Ω = {lower:.5} (A = {a_low:.4}), Ω = {upper:.5} (A = {a_high:.4})"
    );
    assert!(lower < upper);

    let sys = duffing();
    let step = 0.01;
    let options = SteadyStateOptions {
        record_periods: 16,
        samples_per_period: 32,
        keep_time_series: false,
        ..Default::default()
    };
    let mut calls = Vec::new();
    let up = stepped_sweep(
        &sys,
        &omega_steps(1.0, 1.8, step).unwrap(),
        &[0.0, 0.0],
        &options,
        |f| calls.push(f),
    )
    .unwrap();
    assert_eq!(calls.len(), up.len());
    assert!(calls.windows(2).all(|w| w[0] < w[1]) && *calls.last().unwrap() == 1.0);
    let down = stepped_sweep(
        &sys,
        &omega_steps(1.8, 1.0, step).unwrap(),
        &[0.0, 0.0],
        &options,
        |_| {},
    )
    .unwrap();

    // Up: on the high branch until the step after the upper fold, then down.
    let (i, ratio) = largest_jump(&up);
    let (before, after) = (&up[i], &up[i + 1]);
    println!(
        "up: jump by {ratio:.2} from Ω = {:.2} (max |q| {:.4}) to Ω = {:.2} ({:.4})",
        before.omega, before.max_abs[0], after.omega, after.max_abs[0]
    );
    assert!(before.max_abs[0] > after.max_abs[0] && ratio > 5.0);
    assert!((after.omega - upper).abs() <= step);
    assert!(before.omega <= upper + 1e-9 && upper <= after.omega + 1e-9);
    // Down: on the low branch until the step after the lower fold, then up.
    let (j, ratio) = largest_jump(&down);
    let (before, after) = (&down[j], &down[j + 1]);
    println!(
        "down: jump by {ratio:.2} from Ω = {:.2} (max |q| {:.4}) to Ω = {:.2} ({:.4})",
        before.omega, before.max_abs[0], after.omega, after.max_abs[0]
    );
    assert!(before.max_abs[0] < after.max_abs[0] && ratio > 2.0);
    assert!((after.omega - lower).abs() <= step);
    assert!(after.omega <= lower + 1e-9 && lower <= before.omega + 1e-9);

    // Between the folds the branches differ; outside they are one periodic solution.
    let mut worst_high = 0.0f64;
    for u in &up {
        let d = down
            .iter()
            .find(|d| (d.omega - u.omega).abs() < 1e-9)
            .unwrap();
        assert_eq!(u.classification, Classification::Periodic);
        assert_eq!(d.classification, Classification::Periodic);
        if u.omega > lower + step && u.omega < upper - step {
            assert!(u.max_abs[0] > 2.0 * d.max_abs[0], "Ω = {}", u.omega);
            // The high branch against the closed form's largest root: one harmonic leaves
            // out the third, of relative size 0.125 A² / (9 Ω² − 1) ≈ 2 % near the upper fold.
            let rel = u.amplitude_h1[0] / largest_amplitude(u.omega) - 1.0;
            worst_high = worst_high.max(rel.abs());
        } else if u.omega < lower - step || u.omega > upper + step {
            assert!(
                (u.max_abs[0] / d.max_abs[0] - 1.0).abs() < 1e-6,
                "Ω = {}",
                u.omega
            );
        }
    }
    println!("high branch: first harmonic within {worst_high:.2e} of the one-term closed form");
    assert!(worst_high < 0.03);
}

/// The steady state `[q(0), q'(0)]` of `q'' + 0.1 q' + q = cos(ω t)`.
fn linear_start(omega: f64) -> [f64; 2] {
    let h = receptance(omega);
    [h.re, (Complex64::i() * omega * h).re]
}

fn receptance(omega: f64) -> Complex64 {
    Complex64::new(1.0 - omega * omega, 0.1 * omega).inv()
}

/// Worst relative difference between the envelope and |H(2π f(t))| over the sweep.
fn envelope_error(r: &SweepRecord) -> f64 {
    r.frequency
        .iter()
        .zip(&r.envelope[0])
        .map(|(f, e)| (e / receptance(TAU * f).norm() - 1.0).abs())
        .fold(0.0, f64::max)
}

#[test]
fn slow_linear_sweep_follows_the_receptance() {
    // q'' + 0.1 q' + q = cos(φ(t)) from Ω = 0.5 to 1.5, started on the steady state at 0.5:
    // the envelope departs from |H(Ω(t))| only through the sweep rate (the response lags
    // and rings after the peak), an error of first order in the rate.
    let sys = sdof(0.1, 1.0, 0.0);
    let options = |rate| LinearSweepOptions {
        f_start: 0.5 / TAU,
        f_end: 1.5 / TAU,
        rate,
        sample_rate: 5.0,
        ..Default::default()
    };
    let mut progress = Vec::new();
    let fast = linear_sweep(&sys, &linear_start(0.5), &options(4e-5), |f| {
        progress.push(f)
    })
    .unwrap();
    let slow = linear_sweep(&sys, &linear_start(0.5), &options(1e-5), |_| {}).unwrap();
    let (e_fast, e_slow) = (envelope_error(&fast), envelope_error(&slow));
    println!(
        "envelope vs receptance: {e_fast:.3e} at rate 4e-5, {e_slow:.3e} at 1e-5 (ratio {:.2}); \
         {} samples, {} steps",
        e_fast / e_slow,
        slow.time.len(),
        slow.stats.steps
    );
    assert!(e_slow < 0.025);
    assert!((3.0..5.0).contains(&(e_fast / e_slow)));

    // The record: t_j = j / fs up to the duration (1 / 2π) / 4e-5, and f(t) = f0 + r t.
    let duration = 1.0 / TAU / 4e-5;
    assert_eq!(fast.time.len(), (duration * 5.0).floor() as usize + 1);
    for j in [0, 1000, fast.time.len() - 1] {
        assert!((fast.time[j] - j as f64 / 5.0).abs() < 1e-9);
        assert!((fast.frequency[j] - (0.5 / TAU + 4e-5 * fast.time[j])).abs() < 1e-12);
    }
    assert_eq!(fast.response[0].len(), fast.time.len());
    assert!(progress.len() > 100 && progress.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!((progress[0], *progress.last().unwrap()), (0.0, 1.0));
}

#[test]
fn continuous_sweeps_jump_past_the_folds() {
    // A sweep crosses a fold with a delay that shrinks with the rate (a slow passage
    // through a saddle-node): the jump trails the fold in the direction of the sweep.
    let (_, lower) = fold(0.5, 1.6);
    let (_, upper) = fold(4.0, 2.4);
    let sys = duffing();
    let jump_at = |from: f64, to: f64, rate: f64| {
        let options = LinearSweepOptions {
            f_start: from / TAU,
            f_end: to / TAU,
            rate,
            sample_rate: 5.0,
            ..Default::default()
        };
        let r = linear_sweep(&sys, &[0.0, 0.0], &options, |_| {}).unwrap();
        // The largest change of the envelope over 10 time units.
        let (e, lag) = (&r.envelope[0], 50);
        let (j, _) = (lag..e.len())
            .map(|j| (j, (e[j] - e[j - lag]).abs()))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        TAU * r.frequency[j - lag / 2]
    };
    let (up_fast, up_slow) = (jump_at(1.0, 1.8, 1e-4), jump_at(1.0, 1.8, 1e-5));
    let (down_fast, down_slow) = (jump_at(1.8, 1.0, 1e-4), jump_at(1.8, 1.0, 1e-5));
    println!(
        "up: folds at {upper:.4}, jumps at {up_fast:.4} (rate 1e-4), {up_slow:.4} (1e-5); \
         down: fold at {lower:.4}, jumps at {down_fast:.4}, {down_slow:.4}"
    );
    assert!(upper < up_slow && up_slow < up_fast && up_slow - upper < 0.02);
    assert!(lower > down_slow && down_slow > down_fast && lower - down_slow < 0.02);
}

#[test]
fn bad_sweeps_are_errors() {
    let sys = duffing();
    let invalid =
        |r: Result<SweepRecord, EngineError>| matches!(r, Err(EngineError::InvalidInput(_)));
    let base = LinearSweepOptions::default();
    for bad in [
        LinearSweepOptions {
            f_end: base.f_start,
            ..base.clone()
        },
        LinearSweepOptions {
            rate: 0.0,
            ..base.clone()
        },
        LinearSweepOptions {
            sample_rate: 0.5,
            ..base.clone()
        },
        LinearSweepOptions {
            dofs: vec![1],
            ..base.clone()
        },
        LinearSweepOptions {
            dofs: vec![],
            ..base.clone()
        },
        LinearSweepOptions {
            rate: 1e-30,
            ..base.clone()
        },
    ] {
        assert!(
            invalid(linear_sweep(&sys, &[0.0, 0.0], &bad, |_| {})),
            "{bad:?}"
        );
    }
    assert!(invalid(linear_sweep(&sys, &[0.0], &base, |_| {})));
    let options = SteadyStateOptions::default();
    assert!(matches!(
        stepped_sweep(&sys, &[], &[0.0, 0.0], &options, |_| {}),
        Err(EngineError::InvalidInput(_))
    ));
    // A step that diverges names the step.
    let unstable = sdof(-0.5, 1.0, 0.0);
    match stepped_sweep(&unstable, &[1.0, 1.1], &[0.0, 0.0], &options, |_| {}) {
        Err(EngineError::Diverged(m)) => assert!(m.contains("step 0"), "{m}"),
        other => panic!("expected divergence, got {other:?}"),
    }
}
