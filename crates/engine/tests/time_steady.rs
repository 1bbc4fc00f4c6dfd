//! Steady states by time integration against closed forms and known dynamics: the
//! receptance of a linear oscillator, a quasi-periodic response beyond a Neimark-Sacker
//! bifurcation (the paper's Figure 5(c)) and a periodic one before it, a period-2
//! response of an autoparametric system, divergence and bad input.

use std::f64::consts::TAU;
use std::sync::Arc;

use nalgebra::DMatrix;
use nppf_engine::system::{MechanicalSystem, NonlinearElement, NonlinearForce};
use nppf_engine::time::{steady_state, Classification, SteadyState, SteadyStateOptions};
use nppf_engine::EngineError;

mod support;

fn sdof(m: f64, c: f64, k: f64, f: f64) -> MechanicalSystem {
    let one = |v| DMatrix::from_element(1, 1, v);
    MechanicalSystem::new(one(m), one(c), one(k), vec![f], vec![]).unwrap()
}

#[test]
fn linear_oscillator_reaches_the_receptance() {
    // 2 q'' + 0.3 q' + 5 q = 1.5 cos(Ω t): amplitude F / sqrt((k − m Ω²)² + (c Ω)²), a
    // single line at Ω. The first harmonic is exact up to the integration error; max |q|
    // comes from 64 samples per period refined by a parabola (error ≤ h⁴ / 96 ≈ 1e-6 for
    // h = 2π / 64); the line lies on bin 64 of the 64-period record.
    let (m, c, k, f) = (2.0, 0.3, 5.0, 1.5);
    let sys = sdof(m, c, k, f);
    for omega in [0.8, (k / m).sqrt(), 2.5] {
        let r = steady_state(&sys, omega, &[0.0, 0.0], &SteadyStateOptions::default()).unwrap();
        let exact = f / ((k - m * omega * omega).powi(2) + (c * omega).powi(2)).sqrt();
        let line = r.dominant_frequencies[0];
        println!(
            "Ω = {omega:.4}: H1 {:.10} max {:.10} exact {exact:.10}; {:?} after {} periods, \
             return distance {:.1e}; line at {:.10} ({} lines)",
            r.amplitude_h1[0],
            r.max_abs[0],
            r.classification,
            r.transient_periods,
            r.evidence.return_distances[0],
            line.angular(),
            r.dominant_frequencies.len()
        );
        assert_eq!(r.classification, Classification::Periodic);
        assert!(r.converged);
        assert!((r.amplitude_h1[0] / exact - 1.0).abs() < 1e-7);
        assert!((r.max_abs[0] / exact - 1.0).abs() < 1e-5);
        assert_eq!(r.dominant_frequencies.len(), 1);
        assert!((line.angular() / omega - 1.0).abs() < 1e-9);
        assert!((line.amplitude / exact - 1.0).abs() < 1e-7);
        // The record: 64 periods of 64 samples, and 65 section points.
        assert_eq!(r.time.len(), 64 * 64);
        assert_eq!(r.section.len(), 65);
        let period = TAU / omega;
        assert!((r.time[64] - r.time[0] - period).abs() < 1e-9 * period);
        assert!((r.time[0] / period - r.transient_periods as f64).abs() < 1e-9);
    }
}

/// The NPPF-controlled Duffing oscillator of the paper's Figure 5 (δ = 0.008).
fn figure_5_system() -> MechanicalSystem {
    support::nppf(0.008)
}

fn describe(r: &SteadyState) {
    println!(
        "Ω = {}: {:?}, settled {} after {} periods, return distances {:?}, spread {:.2e}, \
         max |q| {:?}, H1 {:?}, {} steps",
        r.omega,
        r.classification,
        r.converged,
        r.transient_periods,
        r.evidence
            .return_distances
            .iter()
            .map(|d| format!("{d:.1e}"))
            .collect::<Vec<_>>(),
        r.evidence.spread,
        r.max_abs,
        r.amplitude_h1,
        r.stats.steps
    );
    for p in &r.dominant_frequencies {
        println!(
            "    line at ω = {:.5} (ω/Ω = {:.4}), amplitude {:.4e}",
            p.angular(),
            p.angular() / r.omega,
            p.amplitude
        );
    }
}

#[test]
fn figure_5c_is_quasi_periodic_and_a_lower_frequency_is_periodic() {
    // The harmonic-balance engine finds the periodic solution unstable through a pair of
    // Neimark-Sacker multipliers between Ω ≈ 1.14 and 1.35, so at Ω = 1.16 the attractor
    // is a torus; at Ω = 0.9 the periodic solution is stable.
    let sys = figure_5_system();
    let options = SteadyStateOptions::default();
    let qp = steady_state(&sys, 1.16, &[0.0; 4], &options).unwrap();
    describe(&qp);
    assert_eq!(qp.classification, Classification::QuasiPeriodic);
    // A torus never settles to a fixed point of the section, however long the transient,
    // but its section is on the attractor: both halves of the record span one box.
    assert!(!qp.converged);
    println!("drift {:.2e}", qp.drift);
    assert!(qp.stationary && qp.drift < 2e-2, "{}", qp.drift);
    // No period up to 8 T: every return distance is far above the tolerance.
    assert!(qp.evidence.return_distances.iter().all(|&d| d > 1e-2));
    // The spectrum: the forcing line, and a strong line that is no multiple of Ω/k for
    // any k ≤ 8 (more than one bin, Ω/64, away from each), i.e. a second frequency.
    let omega = qp.omega;
    let bin = omega / 64.0;
    assert!(qp
        .dominant_frequencies
        .iter()
        .any(|p| (p.angular() - omega).abs() < 1e-6));
    let largest = qp.dominant_frequencies[0].amplitude;
    let incommensurate = qp.dominant_frequencies.iter().any(|p| {
        let w = p.angular();
        p.amplitude > 0.1 * largest
            && (1..=8).all(|k| {
                let sub = omega / k as f64;
                (w - (w / sub).round() * sub).abs() > bin
            })
    });
    assert!(incommensurate);
    // The time series for plotting: 64 periods of both DOFs.
    assert_eq!(qp.displacements.len(), 2);
    assert_eq!(qp.displacements[0].len(), qp.time.len());

    let periodic = steady_state(&sys, 0.9, &[0.0; 4], &options).unwrap();
    describe(&periodic);
    assert_eq!(periodic.classification, Classification::Periodic);
    assert!(periodic.converged);
    assert_eq!(periodic.dominant_frequencies.len(), 1);
    assert!((periodic.dominant_frequencies[0].angular() / 0.9 - 1.0).abs() < 1e-9);
}

#[test]
fn a_section_still_converging_is_not_stationary() {
    // q'' + 0.002 q' + q = cos(1.02 t) from rest, recorded at once: the free response
    // decays as e^{-0.001 t}, over half the record (32 periods, t ≈ 197) by a factor 0.82,
    // and its amplitude (≈ the forced one, 1 / |1 − 1.02²| ≈ 24.7) is comparable to the
    // section's size, so the halves' boxes differ by about a tenth of it.
    let sys = sdof(1.0, 0.002, 1.0, 1.0);
    let quick = SteadyStateOptions {
        max_transient_periods: 0,
        ..Default::default()
    };
    let r = steady_state(&sys, 1.02, &[0.0, 0.0], &quick).unwrap();
    println!("drift {:.3e}, {:?}", r.drift, r.classification);
    assert!(!r.converged);
    assert_eq!(r.classification, Classification::QuasiPeriodic);
    assert!(!r.stationary && r.drift > 5e-2, "{}", r.drift);
    // The same system after its transient: settled, stationary, periodic.
    let r = steady_state(
        &sys,
        1.02,
        &[0.0, 0.0],
        &SteadyStateOptions {
            max_transient_periods: 20_000,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(r.converged && r.stationary && r.drift < 1e-6, "{}", r.drift);
}

#[test]
fn section_drift_of_synthetic_sections() {
    use nppf_engine::time::section_drift;
    // A rotation by the golden angle on the unit circle, 65 points: each half of 32 points
    // fills the circle to within (π/32)²/2 ≈ 5e-3 of its extremes.
    let circle: Vec<Vec<f64>> = (0..65)
        .map(|n| {
            let phase = n as f64 * TAU * (5f64.sqrt() - 1.0) / 2.0;
            vec![phase.cos(), phase.sin()]
        })
        .collect();
    let d = section_drift(&circle).unwrap();
    assert!(d < 1e-2, "{d}");
    // The same circle shrinking by 1 % per point: the halves differ by about 1 − 0.99^32.
    let shrinking: Vec<Vec<f64>> = circle
        .iter()
        .enumerate()
        .map(|(n, s)| s.iter().map(|v| v * 0.99f64.powi(n as i32)).collect())
        .collect();
    let d = section_drift(&shrinking).unwrap();
    assert!(d > 0.2, "{d}");
    assert!(section_drift(&circle[..1]).is_err());
    assert_eq!(section_drift(&vec![vec![0.0; 2]; 4]).unwrap(), 0.0);
}

/// The coupling of an autoparametric system, from the potential `γ q0 q1² / 2`.
struct Quadratic {
    gamma: f64,
}

impl NonlinearForce for Quadratic {
    fn eval(&self, q: &[f64], _: &[f64], force: &mut [f64]) {
        force[0] += 0.5 * self.gamma * q[1] * q[1];
        force[1] += self.gamma * q[0] * q[1];
    }
    fn jacobian(&self, q: &[f64], _: &[f64], dq: &mut [f64], _: &mut [f64]) {
        dq[1] += self.gamma * q[1];
        dq[2] += self.gamma * q[1];
        dq[3] += self.gamma * q[0];
    }
}

#[test]
fn autoparametric_resonance_is_a_period_2_subharmonic() {
    // q0'' + 0.2 q0' + 4 q0 + (γ/2) q1² = 0.1 cos(2 t), q1'' + 2μ q1' + q1 + γ q0 q1 = 0,
    // γ = 1, μ = 0.02: forced at Ω = 2 = ω0 = 2 ω1. Alone, q0 would reach
    // A0 = 0.1 / (0.2 · 2) = 0.25; it drives q1 parametrically with depth h = γ A0 = 0.25,
    // above the threshold 4μ = 0.08 of the principal Mathieu instability, so q1 = 0 is
    // unstable and q1 grows at Ω/2: the steady state has period 2T. It saturates: by
    // first-order averaging, q1 is sustained when (γ a0 / 4)² = μ² + (γ d / 2)², with a0
    // q0's amplitude at Ω and d = −γ a1² / (4 ω0²) the static offset of q0 that detunes q1
    // (a1 is q1's amplitude), so a0 stays far below 0.25.
    let sys = MechanicalSystem::new(
        DMatrix::identity(2, 2),
        DMatrix::from_row_slice(2, 2, &[0.2, 0.0, 0.0, 0.04]),
        DMatrix::from_row_slice(2, 2, &[4.0, 0.0, 0.0, 1.0]),
        vec![0.1, 0.0],
        vec![NonlinearElement::Custom(Arc::new(Quadratic { gamma: 1.0 }))],
    )
    .unwrap();
    let options = SteadyStateOptions {
        output_dof: 1,
        ..Default::default()
    };
    let r = steady_state(&sys, 2.0, &[0.0, 0.01, 0.0, 0.0], &options).unwrap();
    describe(&r);
    assert_eq!(r.classification, Classification::Subharmonic { k: 2 });
    for (i, d) in r.evidence.return_distances.iter().enumerate() {
        assert_eq!(*d < 1e-6, (i + 1) % 2 == 0, "order {}: {d}", i + 1);
    }
    let line = r.dominant_frequencies[0];
    assert!((line.angular() - 1.0).abs() < 1e-9);
    let a1 = line.amplitude;
    let d = -a1 * a1 / 16.0;
    let a0 = 4.0 * (0.02f64.powi(2) + (d / 2.0).powi(2)).sqrt();
    println!(
        "q0 at Ω: {:.5} (averaging {a0:.5}, linear 0.25); q1 at Ω/2: {a1:.5}",
        r.amplitude_h1[0]
    );
    assert!((r.amplitude_h1[0] / a0 - 1.0).abs() < 0.02);
}

#[test]
fn divergence_and_bad_input_are_errors() {
    // Negative damping: q'' − 0.5 q' + q = cos t grows like e^{t/4} past the bound 1e12.
    let unstable = sdof(1.0, -0.5, 1.0, 1.0);
    let options = SteadyStateOptions::default();
    match steady_state(&unstable, 1.0, &[0.0, 0.0], &options) {
        Err(EngineError::Diverged(m)) => {
            println!("{m}");
            assert!(m.contains("steady state at Ω = 1"));
        }
        other => panic!("expected divergence, got {other:?}"),
    }
    let sys = sdof(1.0, 0.1, 1.0, 1.0);
    let invalid =
        |r: Result<SteadyState, EngineError>| matches!(r, Err(EngineError::InvalidInput(_)));
    assert!(invalid(steady_state(&sys, 0.0, &[0.0, 0.0], &options)));
    assert!(invalid(steady_state(&sys, f64::NAN, &[0.0, 0.0], &options)));
    assert!(invalid(steady_state(&sys, 1.0, &[0.0], &options)));
    assert!(invalid(steady_state(
        &sys,
        1.0,
        &[0.0, f64::INFINITY],
        &options
    )));
    for bad in [
        SteadyStateOptions {
            record_periods: 15,
            ..Default::default()
        },
        SteadyStateOptions {
            samples_per_period: 4,
            ..Default::default()
        },
        SteadyStateOptions {
            output_dof: 1,
            ..Default::default()
        },
        SteadyStateOptions {
            tolerance: -1.0,
            ..Default::default()
        },
        SteadyStateOptions {
            settle_periods: 0,
            ..Default::default()
        },
        SteadyStateOptions {
            record_periods: usize::MAX,
            ..Default::default()
        },
    ] {
        assert!(
            invalid(steady_state(&sys, 1.0, &[0.0, 0.0], &bad)),
            "{bad:?}"
        );
    }
    // Without transient and without time series: still a result.
    let quick = SteadyStateOptions {
        max_transient_periods: 0,
        keep_time_series: false,
        ..Default::default()
    };
    let r = steady_state(&sys, 1.0, &[0.0, 0.0], &quick).unwrap();
    assert!(r.time.is_empty() && r.displacements.is_empty() && r.transient_periods == 0);
}
