//! The harmonic-balance engine against direct time integration: periodic solutions
//! against integrated trajectories, and Hill's Floquet multipliers against the monodromy
//! matrix of the variational equations.

use nalgebra::DMatrix;
use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::{frequency_response, FrfOptions};
use nppf_engine::hb::{max_abs, HarmonicBalance, HbOptions};
use nppf_engine::stability::hill;
use nppf_engine::system::{MechanicalSystem, NonlinearElement};
use nppf_engine::time::{monodromy, Dop853, Dop853Options, Harmonic, HarmonicOde, OutputTimes};
use num_complex::Complex64;

mod support;
use support::{initial_state, nppf};

fn duffing() -> MechanicalSystem {
    support::duffing(0.05, 0.5, 0.3)
}

/// max |q_dof| over the `periods`-th forcing period of a trajectory started at the HB state.
fn integrated_max(
    sys: &MechanicalSystem,
    x: &[f64],
    h: usize,
    omega: f64,
    periods: usize,
    dof: usize,
) -> f64 {
    let n = sys.dofs();
    let (q, qd) = initial_state(x, n, h, omega);
    let mut y = [q, qd].concat();
    let period = std::f64::consts::TAU / omega;
    let mut ode = HarmonicOde::new(sys, Harmonic { omega });
    let mut solver = Dop853::new(
        2 * n,
        Dop853Options::default().with_tolerances(1e-11, 1e-13),
    )
    .unwrap();
    let t_end = periods as f64 * period;
    let mut max = 0.0f64;
    solver
        .integrate_dense(
            &mut ode,
            0.0,
            &mut y,
            t_end,
            OutputTimes::Uniform {
                start: t_end - period,
                step: period / 4000.0,
            },
            |_, s| max = max.max(s[dof].abs()),
        )
        .unwrap();
    max
}

fn sorted(mut m: Vec<Complex64>) -> Vec<Complex64> {
    m.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    m
}

fn frf(sys: &MechanicalSystem, h: usize, lo: f64, hi: f64) -> nppf_engine::frf::FrequencyResponse {
    let options = FrfOptions {
        hb: HbOptions {
            harmonics: h,
            time_samples: None,
        },
        continuation: ContinuationOptions {
            omega_start: lo,
            omega_end: hi,
            ..Default::default()
        },
        skip_stability: false,
        ..Default::default()
    };
    frequency_response(sys, &options, |_| {}).unwrap()
}

#[test]
fn stable_hb_solutions_are_trajectories() {
    for (sys, h, lo, hi) in [(duffing(), 7, 0.5, 2.5), (nppf(0.003), 5, 0.6, 1.5)] {
        let r = frf(&sys, h, lo, hi);
        let n = sys.dofs();
        let mut checked = 0;
        for (i, p) in r.points().iter().enumerate().step_by(9) {
            if r.stable(i) != Some(true) {
                continue;
            }
            let hb_max = max_abs(&p.x, n, h, 0);
            let ti_max = integrated_max(&sys, &p.x, h, p.omega, 30, 0);
            assert!(
                (hb_max - ti_max).abs() < 1e-3 * hb_max,
                "Omega {}: HB {hb_max} vs time {ti_max}",
                p.omega
            );
            checked += 1;
        }
        assert!(checked >= 5);
    }
}

#[test]
fn hill_multipliers_equal_monodromy_multipliers() {
    // Stable and unstable points of the Duffing FRF (folds) and of the NPPF at δ = 0.008
    // (Neimark-Sacker: a complex pair outside the unit circle).
    let cases = [(duffing(), 9, 0.5, 2.5), (nppf(0.008), 9, 0.6, 1.5)];
    let mut unstable_seen = 0;
    for (sys, h, lo, hi) in cases {
        let r = frf(&sys, h, lo, hi);
        let n = sys.dofs();
        let mut hb = HarmonicBalance::new(
            &sys,
            HbOptions {
                harmonics: h,
                time_samples: None,
            },
        )
        .unwrap();
        for (i, p) in r.points().iter().enumerate().step_by(7) {
            let f = hill(&mut hb, &p.x, p.omega).unwrap();
            let (q, qd) = initial_state(&p.x, n, h, p.omega);
            let m = monodromy(
                &sys,
                p.omega,
                &q,
                &qd,
                &Dop853Options::default().with_tolerances(1e-12, 1e-14),
            )
            .unwrap();
            let (a, b) = (
                sorted(f.multipliers.clone()),
                sorted(m.multipliers.iter().copied().collect()),
            );
            for (x, y) in a.iter().zip(&b) {
                assert!(
                    (x - y).norm() < 1e-6 * (1.0 + y.norm()),
                    "Omega {}: Hill {a:?} vs monodromy {b:?}",
                    p.omega
                );
            }
            let mono_stable = b.iter().all(|z| z.norm() < 1.0);
            assert_eq!(f.stable, mono_stable, "point {i}");
            if !f.stable {
                unstable_seen += 1;
            }
        }
    }
    assert!(unstable_seen >= 2);
}

/// Two DOFs with a quadratic spring and a cubic coupling: its branch has negative real
/// multipliers and two period doublings (the reviewer's case for the selection rule).
fn doubling_system() -> MechanicalSystem {
    MechanicalSystem::new(
        DMatrix::identity(2, 2),
        DMatrix::from_row_slice(2, 2, &[0.02, 0.0, 0.0, 0.03]),
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 2.3]),
        vec![0.3, 0.1],
        vec![
            NonlinearElement::Polynomial {
                dof: 0,
                to: None,
                coefficient: 1.0,
                exponent: 2,
            },
            NonlinearElement::cubic(0, Some(1), 0.5),
        ],
    )
    .unwrap()
}

#[test]
fn period_doubling_is_where_the_monodromy_has_a_multiplier_minus_one() {
    let sys = doubling_system();
    let h = 7;
    let r = frf(&sys, h, 1.5, 2.5);
    let mut hb = HarmonicBalance::new(
        &sys,
        HbOptions {
            harmonics: h,
            time_samples: None,
        },
    )
    .unwrap();
    let mono = |x: &[f64], omega: f64| {
        let (q, qd) = initial_state(x, 2, h, omega);
        let m = monodromy(
            &sys,
            omega,
            &q,
            &qd,
            &Dop853Options::default().with_tolerances(1e-12, 1e-14),
        )
        .unwrap();
        sorted(m.multipliers.iter().copied().collect())
    };
    // Hill agrees with the monodromy everywhere, negative real multipliers included.
    for p in r.points().iter().step_by(3) {
        let f = hill(&mut hb, &p.x, p.omega).unwrap();
        let (a, b) = (sorted(f.multipliers.clone()), mono(&p.x, p.omega));
        for (x, y) in a.iter().zip(&b) {
            assert!(
                (x - y).norm() < 1e-5,
                "Omega {}: Hill {a:?} vs monodromy {b:?}",
                p.omega
            );
        }
    }
    let pd: Vec<_> = r
        .bifurcations
        .iter()
        .filter(|b| b.kind == nppf_engine::bifurcation::BifurcationKind::PeriodDoubling)
        .collect();
    assert_eq!(pd.len(), 2, "{:?}", r.bifurcations);
    for b in pd {
        assert!(b.located);
        // Independently: the variational equations at the located point have a multiplier −1.
        let m = mono(&b.x, b.omega);
        let nearest = m
            .iter()
            .map(|z| (z + 1.0).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(nearest < 1e-5, "Omega {}: monodromy {m:?}", b.omega);
    }
}
