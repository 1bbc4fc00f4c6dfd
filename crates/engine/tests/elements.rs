//! The element families of `nppf_engine::elements` in the harmonic balance against
//! finite differences (the AFT's analytic Jacobian) and against direct time integration
//! (the HB first harmonic against the steady state of DOP853 on the same system).

use nalgebra::DMatrix;
use nppf_engine::continuation::{Balance, ContinuationOptions, Corrector};
use nppf_engine::elements::{
    Damper, DamperLaw, Friction, Gap, GapSides, Jenkins, Saturation, SaturationShape,
};
use nppf_engine::hb::{amplitude_h1, HarmonicBalance, HbOptions};
use nppf_engine::system::{MechanicalSystem, NonlinearElement};
use nppf_engine::time::{steady_state, Classification, SteadyStateOptions};

fn saturation(
    dof: usize,
    to: Option<usize>,
    k: f64,
    limit: f64,
    shape: SaturationShape,
) -> NonlinearElement {
    NonlinearElement::Saturation {
        dof,
        to,
        law: Saturation {
            stiffness: k,
            limit,
            shape,
        },
    }
}

fn gap(dof: usize, to: Option<usize>, k: f64, g: f64, sides: GapSides) -> NonlinearElement {
    NonlinearElement::Gap {
        dof,
        to,
        law: Gap {
            stiffness: k,
            gap: g,
            sides,
        },
    }
}

fn friction(dof: usize, to: Option<usize>, limit: f64, eps: f64) -> NonlinearElement {
    NonlinearElement::Friction {
        dof,
        to,
        law: Friction {
            limit,
            regularisation: eps,
        },
    }
}

fn damper(dof: usize, to: Option<usize>, c: f64, law: DamperLaw) -> NonlinearElement {
    NonlinearElement::Damper {
        dof,
        to,
        law: Damper {
            coefficient: c,
            law,
        },
    }
}

fn jenkins(dof: usize, to: Option<usize>, k: f64, limit: f64) -> NonlinearElement {
    NonlinearElement::Jenkins {
        dof,
        to,
        law: Jenkins {
            stiffness: k,
            limit,
        },
    }
}

/// Every kind, in a named list.
fn every_kind(dof: usize, to: Option<usize>) -> Vec<(&'static str, NonlinearElement)> {
    vec![
        (
            "smooth saturation",
            saturation(dof, to, 0.8, 0.15, SaturationShape::Smooth),
        ),
        (
            "hard saturation",
            saturation(dof, to, 0.8, 0.15, SaturationShape::Hard),
        ),
        ("two-sided gap", gap(dof, to, 2.0, 0.1, GapSides::Both)),
        ("one-sided gap", gap(dof, to, 2.0, 0.05, GapSides::Positive)),
        ("friction", friction(dof, to, 0.1, 0.05)),
        (
            "quadratic damper",
            damper(dof, to, 0.3, DamperLaw::Quadratic),
        ),
        ("cubic damper", damper(dof, to, 0.3, DamperLaw::Cubic)),
        ("jenkins", jenkins(dof, to, 1.0, 0.1)),
    ]
}

fn two_dof(elements: Vec<NonlinearElement>) -> MechanicalSystem {
    MechanicalSystem::new(
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.5]),
        DMatrix::from_row_slice(2, 2, &[0.05, -0.01, -0.01, 0.04]),
        DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 1.5]),
        vec![0.5, 0.2],
        elements,
    )
    .unwrap()
}

#[test]
fn aft_jacobians_match_finite_differences() {
    // Harmonics of decreasing size on both DOFs, first harmonics (~0.3) that cross every
    // kink (limits at 0.19, gaps at 0.05 and 0.1, slip at 0.1), a small mean.
    for (grounded, to) in [(true, None), (false, Some(1))] {
        for (name, e) in every_kind(0, to) {
            let mut elements = vec![e];
            if !grounded {
                // A second element on DOF 1, grounded, so both placements are exercised.
                elements.extend(
                    every_kind(1, None)
                        .into_iter()
                        .filter(|(n, _)| *n == name)
                        .map(|(_, e)| e),
                );
            }
            let sys = two_dof(elements);
            let h = 5;
            let mut hb = HarmonicBalance::new(
                &sys,
                HbOptions {
                    harmonics: h,
                    time_samples: None,
                },
            )
            .unwrap();
            let x: Vec<f64> = (0..hb.len())
                .map(|i| {
                    let slot = i / 2;
                    let size = if slot == 0 {
                        0.05
                    } else {
                        0.4 / (slot * slot) as f64
                    };
                    size * (1.3 * i as f64 + 0.4).sin()
                })
                .collect();
            let worst = hb.check_jacobian(&x, 1.1);
            println!(
                "{name} ({}): worst {worst:.2e}, {} samples",
                if grounded { "grounded" } else { "between DOFs" },
                hb.time_samples()
            );
            // Central differences at h = 1e-6 |x|: about 1e-9 on smooth laws; a kink that a
            // perturbation moves across a sample adds O(h) on a few entries.
            assert!(worst < 1e-6, "{name}: {worst:e}");
        }
    }
}

/// `q'' + 2ζ q' + q + f_e = F cos Ωt` with one element `e`.
fn oscillator(e: NonlinearElement, zeta: f64, force: f64) -> MechanicalSystem {
    MechanicalSystem::new(
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::from_element(1, 1, 2.0 * zeta),
        DMatrix::from_element(1, 1, 1.0),
        vec![force],
        vec![e],
    )
    .unwrap()
}

/// The HB solution at Ω by damped Newton from the linear response.
fn hb_solution(sys: &MechanicalSystem, h: usize, omega: f64) -> (Vec<f64>, usize) {
    let mut hb = HarmonicBalance::new(
        sys,
        HbOptions {
            harmonics: h,
            time_samples: None,
        },
    )
    .unwrap();
    let ns = hb.time_samples();
    let mut x = hb.linear_solution(omega).unwrap();
    let mut corrector = Corrector::new(
        &mut hb,
        ContinuationOptions {
            omega_start: 0.5 * omega,
            omega_end: 1.5 * omega,
            ..Default::default()
        },
    )
    .unwrap();
    corrector.solve_fixed_omega(&mut x, omega, 100).unwrap();
    (x, ns)
}

/// HB first-harmonic amplitudes and means against the time-integrated steady state.
fn compare(name: &str, sys: &MechanicalSystem, h: usize, omegas: &[f64], tolerance: f64) {
    let n = sys.dofs();
    for &omega in omegas {
        let (x, ns) = hb_solution(sys, h, omega);
        let steady = steady_state(
            sys,
            omega,
            &vec![0.0; 2 * n],
            &SteadyStateOptions::default(),
        )
        .unwrap();
        assert_eq!(
            steady.classification,
            Classification::Periodic,
            "{name} at {omega}"
        );
        assert!(steady.converged, "{name} at {omega}");
        for dof in 0..n {
            let hb_a = amplitude_h1(&x, n, dof);
            let ti_a = steady.amplitude_h1[dof];
            let d = &steady.displacements[dof];
            let mean = d.iter().sum::<f64>() / d.len() as f64;
            let rel = (hb_a - ti_a).abs() / ti_a;
            println!(
                "{name}: Ω = {omega}, DOF {dof}, H = {h}, {ns} samples: HB {hb_a:.8} vs time {ti_a:.8} (rel. {rel:.1e}); mean {:.2e} vs {mean:.2e}",
                x[dof]
            );
            assert!(
                rel < tolerance,
                "{name} at Ω = {omega}, DOF {dof}: HB {hb_a} vs time {ti_a}"
            );
            assert!(
                (x[dof] - mean).abs() < tolerance * ti_a,
                "{name}: mean {} vs {mean}",
                x[dof]
            );
        }
    }
}

// Tolerances: the time integration (DOP853 at rtol 1e-10, settled to 1e-8) is accurate to
// about 1e-7 here; the HB error is its truncation at H plus the aliasing of the AFT. A
// smooth law (tanh, cubic damper) converges fast in H: 1e-5 at H = 7. A law with kinks
// (hard saturation, gap, Jenkins) or a C¹ one (quadratic damper) has force harmonics
// decaying as 1/k² to 1/k³ and displacement harmonics as 1/k⁴ or faster: at H = 9 with
// the non-smooth default of 16 samples per slot the first harmonic is within 1e-3
// (measured: at most 1e-4, for the Jenkins element at Ω = 1.1; 2e-5 for the gaps and the
// hard saturation).

#[test]
fn smooth_laws_agree_with_time_integration() {
    let sat = oscillator(
        saturation(0, None, 0.8, 0.15, SaturationShape::Smooth),
        0.05,
        0.2,
    );
    compare("smooth saturation", &sat, 7, &[0.8, 1.2], 1e-5);
    let cubic = oscillator(damper(0, None, 0.3, DamperLaw::Cubic), 0.02, 0.2);
    compare("cubic damper", &cubic, 7, &[0.9, 1.0], 1e-5);
}

#[test]
fn kinked_laws_agree_with_time_integration() {
    let hard = oscillator(
        saturation(0, None, 0.8, 0.15, SaturationShape::Hard),
        0.05,
        0.2,
    );
    compare("hard saturation", &hard, 9, &[0.8, 1.2], 1e-3);
    let both = oscillator(gap(0, None, 2.0, 0.3, GapSides::Both), 0.05, 0.3);
    compare("two-sided gap", &both, 9, &[0.7, 2.0], 1e-3);
    let one = oscillator(gap(0, None, 2.0, 0.1, GapSides::Positive), 0.05, 0.2);
    compare("one-sided gap", &one, 9, &[0.6, 1.6], 1e-3);
    let quad = oscillator(damper(0, None, 0.3, DamperLaw::Quadratic), 0.02, 0.2);
    compare("quadratic damper", &quad, 9, &[0.9, 1.0], 1e-3);
    // tanh friction is smooth but steep: at sliding speeds well above ε the force is nearly
    // a square wave (harmonics ~ 1/k up to k ~ r'/ε), so it needs more harmonics (at H = 7
    // the error was 5e-4 at Ω = 0.7).
    let fr = oscillator(friction(0, None, 0.08, 0.05), 0.02, 0.2);
    compare("friction", &fr, 15, &[0.7, 1.0], 1e-3);
}

#[test]
fn jenkins_agrees_with_time_integration() {
    // Grounded: the slider slips at both ends of each cycle (amplitude above μN/k = 0.1).
    let grounded = oscillator(jenkins(0, None, 1.0, 0.1), 0.02, 0.15);
    compare("jenkins", &grounded, 9, &[0.8, 1.1, 1.4], 1e-3);
    // Between two DOFs.
    let between = two_dof(vec![jenkins(0, Some(1), 1.0, 0.05)]);
    compare("jenkins between DOFs", &between, 9, &[0.6, 1.3], 1e-3);
}

#[test]
fn a_sticking_jenkins_element_is_its_spring() {
    // Below the slip amplitude μN/k = 0.1 the slider never moves: the oscillator is linear
    // with stiffness 1 + k = 2, amplitude F / |2 − Ω² + 2iζΩ| (closed form).
    let (zeta, force, omega) = (0.02, 0.02, 0.8);
    let sys = oscillator(jenkins(0, None, 1.0, 0.1), zeta, force);
    let (x, _) = hb_solution(&sys, 5, omega);
    let exact = force / ((2.0 - omega * omega).powi(2) + (2.0 * zeta * omega).powi(2)).sqrt();
    assert!(exact < 0.1);
    let a = amplitude_h1(&x, 1, 0);
    assert!((a - exact).abs() < 1e-12 * exact, "{a} vs {exact}");
    // No higher harmonics.
    assert!(x[3..].iter().all(|v| v.abs() < 1e-14), "{x:?}");
}

#[test]
fn the_sparse_system_renumbers_every_kind_onto_its_nonlinear_dofs() {
    use nppf_engine::sparse::SparseSystem;
    // Five DOFs, elements on 1, 2 and 3 only: the condensed balance's AFT sees them as
    // local DOFs 0, 1, 2 with the same forces.
    let n = 5;
    let elements = vec![
        jenkins(3, Some(1), 1.0, 0.1),
        gap(2, None, 2.0, 0.05, GapSides::Negative),
        friction(1, Some(2), 0.05, 0.05),
        saturation(3, None, 0.8, 0.15, SaturationShape::Hard),
        damper(2, Some(3), 0.3, DamperLaw::Quadratic),
    ];
    let full = MechanicalSystem::new(
        DMatrix::identity(n, n),
        DMatrix::identity(n, n) * 0.01,
        DMatrix::identity(n, n),
        vec![1.0; n],
        elements,
    )
    .unwrap();
    let sparse = SparseSystem::from_dense(&full).unwrap();
    assert_eq!(sparse.nonlinear_dofs(), &[1, 2, 3]);
    let part = sparse.nonlinear_part();
    assert_eq!(part.internal_states(), 1);
    let q = [0.7, -0.2, -0.3, 0.25, 0.9];
    let qd = [0.1, 0.4, -0.6, 0.2, -1.0];
    let mut f = vec![0.0; n];
    full.nonlinear_force(&q, &qd, &mut f);
    let mut local = vec![0.0; 3];
    part.nonlinear_force(&q[1..4], &qd[1..4], &mut local);
    assert_eq!(&f[1..4], &local[..]);
    assert!(
        f[0] == 0.0 && f[4] == 0.0 && f[1..4].iter().all(|v| *v != 0.0),
        "{f:?}"
    );
    // A custom law is refused, and an element out of range named.
    let bad = SparseSystem::new(
        nppf_engine::sparse::SparseMatrix::identity(2),
        nppf_engine::sparse::SparseMatrix::identity(2),
        nppf_engine::sparse::SparseMatrix::identity(2),
        vec![1.0; 2],
        vec![jenkins(0, Some(2), 1.0, 0.1)],
    );
    assert!(
        matches!(bad, Err(nppf_engine::EngineError::InvalidInput(m)) if m.contains("out of range"))
    );
}
