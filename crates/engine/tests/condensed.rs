//! The condensed harmonic balance against the full one: the Jacobian against finite
//! differences, the residual against the full residual with the linear DOFs eliminated,
//! and whole frequency responses of a chain (issue 13's rod) against the full balance.

use nppf_engine::condensed::{self, CondensedBalance};
use nppf_engine::continuation::{trace_branch, Balance, ContinuationOptions, Corrector};
use nppf_engine::frf::{self, FrfOptions};
use nppf_engine::hb::{max_abs, HarmonicBalance, HbOptions};
use nppf_engine::nalgebra::DMatrix;
use nppf_engine::sparse::{SparseMatrix, SparseSystem};
use nppf_engine::system::{MechanicalSystem, NonlinearElement};

/// Issue 13's chain: `N` unit masses, fixed-free, the free end at DOF 0, springs scaled so
/// that ω₁ = 1, `C = 0.02 I + 0.01 K`, forcing and a cubic spring at DOF 0.
fn chain(n: usize, cubic: f64, force: f64) -> MechanicalSystem {
    let s = (std::f64::consts::PI / (2.0 * (2 * n + 1) as f64)).sin();
    let k = 1.0 / (4.0 * s * s);
    let stiffness = DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            if i == 0 {
                k
            } else {
                2.0 * k
            }
        } else if i.abs_diff(j) == 1 {
            -k
        } else {
            0.0
        }
    });
    let damping = DMatrix::identity(n, n) * 0.02 + &stiffness * 0.01;
    let mut f = vec![0.0; n];
    f[0] = force;
    MechanicalSystem::new(
        DMatrix::identity(n, n),
        damping,
        stiffness,
        f,
        vec![NonlinearElement::cubic(0, None, cubic)],
    )
    .unwrap()
}

/// A non-symmetric 6-DOF system with three nonlinear DOFs (grounded, relative and
/// quadratic elements), forced at a linear DOF.
fn unsymmetric() -> MechanicalSystem {
    let n = 6;
    let k = DMatrix::from_fn(n, n, |i, j| match i.abs_diff(j) {
        0 => 2.5 + 0.1 * i as f64,
        1 => -1.0 + if i > j { 0.15 } else { 0.0 },
        _ => 0.0,
    });
    let mut c = DMatrix::identity(n, n) * 0.03 + &k * 0.01;
    c[(4, 1)] += 0.02;
    let mut m = DMatrix::identity(n, n);
    m[(2, 3)] = 0.1;
    m[(3, 2)] = 0.1;
    m[(5, 5)] = 1.7;
    MechanicalSystem::new(
        m,
        c,
        k,
        vec![0.0, 0.3, 0.0, 0.0, 0.1, 0.0],
        vec![
            NonlinearElement::cubic(0, None, 0.8),
            NonlinearElement::cubic(3, Some(0), 0.4),
            NonlinearElement::Polynomial {
                dof: 5,
                to: None,
                coefficient: 0.2,
                exponent: 2,
            },
        ],
    )
    .unwrap()
}

fn sample_x(len: usize) -> Vec<f64> {
    (0..len)
        .map(|i| 0.3 * ((i as f64) * 0.77 + 0.3).sin() / (1.0 + 0.3 * i as f64))
        .collect()
}

#[test]
fn jacobian_matches_finite_differences() {
    for full in [chain(5, 1.5, 0.05), unsymmetric()] {
        let sparse = SparseSystem::from_dense(&full).unwrap();
        let mut cb = CondensedBalance::new(
            &sparse,
            HbOptions {
                harmonics: 3,
                time_samples: None,
            },
        )
        .unwrap();
        let x = sample_x(cb.len());
        let worst = cb.check_jacobian(&x, 1.13);
        assert!(worst < 1e-7, "worst {worst:e}");
    }
}

#[test]
fn residual_is_the_full_residual_with_the_linear_dofs_eliminated() {
    for full in [chain(7, 1.5, 0.05), unsymmetric()] {
        let sparse = SparseSystem::from_dense(&full).unwrap();
        let opts = HbOptions {
            harmonics: 4,
            time_samples: None,
        };
        let mut cb = CondensedBalance::new(&sparse, opts).unwrap();
        let mut hb = HarmonicBalance::new(&full, opts).unwrap();
        let (n, m) = (full.dofs(), sparse.nonlinear_dofs().len());
        let nl = sparse.nonlinear_dofs().to_vec();
        let omega = 0.93;
        let x = sample_x(cb.len());
        let mut rc = vec![0.0; cb.len()];
        cb.residual(&x, omega, &mut rc);
        let all: Vec<usize> = (0..n).collect();
        let xf = cb.recover(&x, omega, &all).unwrap();
        let mut rf = vec![0.0; hb.len()];
        hb.residual(&xf, omega, &mut rf);
        let scale = rc.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for c in 0..9 {
            for i in 0..n {
                match nl.binary_search(&i) {
                    // The nonlinear DOFs' rows are the condensed residual.
                    Ok(a) => {
                        assert!((rf[c * n + i] - rc[c * m + a]).abs() < 1e-12 * scale);
                    }
                    // The linear DOFs satisfy their equations exactly.
                    Err(_) => assert!(rf[c * n + i].abs() < 1e-12 * scale, "{}", rf[c * n + i]),
                }
            }
        }
    }
}

#[test]
fn a_linear_system_is_refused() {
    let full = MechanicalSystem::new(
        DMatrix::identity(2, 2),
        DMatrix::identity(2, 2),
        DMatrix::identity(2, 2),
        vec![1.0, 0.0],
        vec![],
    )
    .unwrap();
    let sparse = SparseSystem::from_dense(&full).unwrap();
    assert!(CondensedBalance::new(&sparse, HbOptions::default()).is_err());
}

fn frf_options(skip_stability: bool) -> FrfOptions {
    FrfOptions {
        hb: HbOptions::default(),
        continuation: ContinuationOptions {
            omega_start: 0.6,
            omega_end: 1.5,
            ..Default::default()
        },
        skip_stability,
        ..Default::default()
    }
}

/// The chain's response by both balances: at every point of the full branch the
/// condensed solution at the same Ω (Newton from the full point's nonlinear DOFs) gives
/// every DOF's amplitude to 1e-8, and the refined peaks agree to 1e-6. The forcing is
/// chosen so that the resonance bends over (two folds) at every N.
fn compare_with_full(n: usize, force: f64) {
    let full = chain(n, 1.0, force);
    let sparse = SparseSystem::from_dense(&full).unwrap();
    let options = frf_options(true);
    let h = options.hb.harmonics;
    let reference = frf::frequency_response(&full, &options, |_| {}).unwrap();
    assert!(reference.branch.termination.is_complete());
    let mut cb = CondensedBalance::new(&sparse, options.hb).unwrap();
    let branch = trace_branch(&mut cb, options.continuation, |_| {}).unwrap();
    assert!(branch.termination.is_complete(), "{:?}", branch.termination);
    // Both reach the same largest Ω-turning structure: as many folds.
    let folds = |slopes: Vec<f64>| slopes.windows(2).filter(|w| w[0] * w[1] < 0.0).count();
    assert_eq!(
        folds(reference.points().iter().map(|p| p.omega_slope()).collect()),
        folds(branch.points.iter().map(|p| p.omega_slope()).collect()),
        "N = {n}: fold count"
    );
    assert_eq!(
        folds(branch.points.iter().map(|p| p.omega_slope()).collect()),
        2,
        "N = {n}: the resonance must bend over"
    );
    let m = sparse.nonlinear_dofs().len();
    let slots = 2 * h + 1;
    let all: Vec<usize> = (0..n).collect();
    let mut worst = 0.0f64;
    {
        let mut corrector = Corrector::new(&mut cb, options.continuation).unwrap();
        for p in reference.points() {
            let mut x: Vec<f64> = (0..slots * m)
                .map(|c| p.x[(c / m) * n + sparse.nonlinear_dofs()[c % m]])
                .collect();
            corrector.solve_fixed_omega(&mut x, p.omega, 20).unwrap();
            let xf = corrector.hb().recover(&x, p.omega, &all).unwrap();
            for d in 0..n {
                let (a, b) = (max_abs(&p.x, n, h, d), max_abs(&xf, n, h, d));
                worst = worst.max((a - b).abs() / a.max(1e-300));
            }
        }
    }
    assert!(
        worst < 1e-8,
        "N = {n}: worst relative amplitude difference {worst:e}"
    );
    let full_peaks = frf::peaks(&full, &options, &reference, |x| max_abs(x, n, h, 0)).unwrap();
    let cpeaks = condensed::peaks(&sparse, &options, &branch, 0).unwrap();
    assert_eq!(full_peaks.len(), cpeaks.len(), "N = {n}: peaks");
    assert!(!cpeaks.is_empty());
    for (a, b) in full_peaks.iter().zip(&cpeaks) {
        assert!(
            ((a.amplitude - b.amplitude) / a.amplitude).abs() < 1e-6,
            "N = {n}: {a:?} {b:?}"
        );
        assert!(
            (a.omega - b.omega).abs() < 1e-6,
            "N = {n}: {} {}",
            a.omega,
            b.omega
        );
    }
    // A linear DOF's peak (the fixed end's neighbour), recovered.
    let d = n - 1;
    let full_peaks = frf::peaks(&full, &options, &reference, |x| max_abs(x, n, h, d)).unwrap();
    let cpeaks = condensed::peaks(&sparse, &options, &branch, d).unwrap();
    assert_eq!(full_peaks.len(), cpeaks.len());
    for (a, b) in full_peaks.iter().zip(&cpeaks) {
        assert!(
            ((a.amplitude - b.amplitude) / a.amplitude).abs() < 1e-6,
            "N = {n}, DOF {d}"
        );
    }
}

#[test]
fn chain_of_2_matches_the_full_balance() {
    compare_with_full(2, 0.03);
}

#[test]
fn chain_of_8_matches_the_full_balance() {
    compare_with_full(8, 0.08);
}

#[test]
fn chain_of_20_matches_the_full_balance() {
    compare_with_full(20, 0.4);
}

#[test]
fn stability_and_bifurcations_match_the_full_balance() {
    // The second case folds sharply at the resonance tip (Ω = 1.408).
    for (n, force) in [(3, 0.03), (2, 0.1)] {
        let full = chain(n, 1.0, force);
        let sparse = SparseSystem::from_dense(&full).unwrap();
        let options = frf_options(false);
        let reference = frf::frequency_response(&full, &options, |_| {}).unwrap();
        let response = condensed::frequency_response(&sparse, &options, |_| {}).unwrap();
        let stability = response.stability.as_ref().expect("stability computed");
        assert_eq!(stability.floquet.len(), response.points().len());
        let (a, b) = (&reference.bifurcations, &stability.bifurcations);
        assert!(!a.is_empty());
        assert_eq!(a.len(), b.len(), "{a:?}\n{b:?}");
        for (p, q) in a.iter().zip(b) {
            assert_eq!(p.kind, q.kind);
            assert!(p.located && q.located, "N = {n}: {} {}", p.omega, q.omega);
            assert!((p.omega - q.omega).abs() < 1e-6, "{} {}", p.omega, q.omega);
        }
    }
    // Skipped when asked.
    let big = SparseSystem::from_dense(&chain(40, 1.0, 0.03)).unwrap();
    let mut quick = frf_options(true);
    quick.continuation.omega_end = 0.7;
    let r = condensed::frequency_response(&big, &quick, |_| {}).unwrap();
    assert!(r.stability.is_none() && r.stable(0).is_none());
}

#[test]
fn rayleigh_combination_is_the_sum() {
    let m = SparseMatrix::identity(3);
    let k = SparseMatrix::from_triplets(3, &[(0, 0, 2.0), (0, 1, -1.0), (1, 0, -1.0), (2, 2, 1.0)])
        .unwrap();
    let c = SparseMatrix::combination(0.02, &m, 0.01, &k).unwrap();
    assert_eq!(c.get(0, 0), 0.02 + 0.02);
    assert_eq!(c.get(1, 0), -0.01);
    assert_eq!(c.get(1, 1), 0.02);
}
