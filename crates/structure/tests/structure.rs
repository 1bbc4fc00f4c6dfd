//! The structure crate against independent values: the cantilever frequency equation
//! with a tip mass, the modal mass at the tip by the exact shape's integral, Table 1's
//! test bed fit, the single-mode limit against the single-DOF design, and the modal
//! truncation.

use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::{frequency_response, FrfOptions};
use nppf_engine::hb::{max_abs, HbOptions};
use nppf_engine::nalgebra::DMatrix;
use nppf_ppf::model::{ControllerGain, Excitation, Normalised, Plant, Setup};
use nppf_ppf::performance::predict;
use nppf_ppf::system::{normalised_system, Control};
use nppf_structure::beam::Beam;
use nppf_structure::closed_loop::{LoopController, ModalModel};
use nppf_structure::design::{design_structure, StructureOptions};
use nppf_structure::structure::{Gain, Structure};
use nppf_structure::testbed::{fit_testbed, testbed_beam, TABLE1_KT, TABLE1_M1};

/// The cantilever's frequency equation with a tip mass m_t (Blevins, *Formulas for
/// Natural Frequency and Mode Shape*, 1979, Table 8-8):
/// `1 + cos βL cosh βL + (m_t β / ρA)(cos βL sinh βL − sin βL cosh βL) = 0`.
fn frequency_equation(beta: f64, l: f64, ratio: f64) -> f64 {
    let x = beta * l;
    1.0 + x.cos() * x.cosh() + ratio * beta * (x.cos() * x.sinh() - x.sin() * x.cosh())
}

/// The first `count` roots βL of the frequency equation, by a scan and bisection.
fn roots(l: f64, ratio: f64, count: usize) -> Vec<f64> {
    let mut out = Vec::new();
    let (mut a, step) = (0.01 / l, 0.001 / l);
    while out.len() < count {
        let b = a + step;
        if frequency_equation(a, l, ratio).signum() != frequency_equation(b, l, ratio).signum() {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if frequency_equation(lo, l, ratio).signum()
                    == frequency_equation(mid, l, ratio).signum()
                {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            out.push(0.5 * (lo + hi));
        }
        a = b;
    }
    out
}

fn beam(tip: f64, elements: usize) -> Beam {
    Beam::new(0.45, 0.03, 0.003, 70e9, 2700.0, elements, tip).unwrap()
}

fn structure(b: Beam, position: f64) -> Structure {
    Structure::from_beam(
        b,
        0.01,
        position,
        position,
        2e8,
        Some(Gain::G1(39000.0)),
        vec![0.0165],
    )
    .unwrap()
}

#[test]
fn beam_frequencies_match_the_frequency_equation_with_a_tip_mass() {
    for tip in [0.0, 0.0274, 0.2] {
        let b = beam(tip, 40);
        let s = structure(b.clone(), 0.45);
        let exact = roots(b.length, tip / b.rho_a(), 3);
        for (r, beta) in exact.iter().enumerate() {
            let w = beta * beta * (b.ei() / b.rho_a()).sqrt();
            let fe = s.modes.omega[r];
            assert!(
                (fe / w - 1.0).abs() < 1e-4,
                "tip {tip}, mode {}: FE {fe} vs exact {w}",
                r + 1
            );
        }
    }
    // Without tip mass the first root is the textbook βL = 1.8751.
    let r = roots(0.45, 0.0, 1)[0] * 0.45;
    assert!((r - 1.875_104).abs() < 1e-5, "{r}");
}

#[test]
fn a_fine_mesh_keeps_the_lowest_modes_and_the_static_flexibility() {
    // 1000 elements: the highest frequency is 2 × 10⁷ times the lowest, whose digits an
    // eigen-solve accurate to ε max λ would lose (it gave f1 0.1 % high).
    let b = beam(0.0, 1000);
    let s = structure(b.clone(), 0.45);
    let exact = roots(b.length, 0.0, 2);
    for (r, beta) in exact.iter().enumerate() {
        let w = beta * beta * (b.ei() / b.rho_a()).sqrt();
        let fe = s.modes.omega[r];
        assert!(
            (fe / w - 1.0).abs() < 2e-6,
            "mode {}: FE {fe} vs exact {w}",
            r + 1
        );
    }
    // A tip load on a cantilever: L³ / (3 EI), which cubic elements reproduce at a node;
    // K's condition number (10¹⁵ here) leaves about six digits (a dense LU gave four).
    let exact = b.length.powi(3) / (3.0 * b.ei());
    let f = s.static_flexibility().unwrap();
    assert!((f / exact - 1.0).abs() < 2e-6, "{f} vs {exact}");
}

#[test]
fn modal_mass_at_the_tip_matches_the_exact_shapes_integral() {
    // Exact shape with a tip mass (the moment-free end fixes σ; the shear condition gives
    // the frequency equation): φ = cosh βx − cos βx − σ (sinh βx − sin βx),
    // σ = (cosh βL + cos βL) / (sinh βL + sin βL). Modal mass referred to the tip:
    // (ρA ∫ φ² dx + m_t φ(L)²) / φ(L)², by Simpson's rule on 20 000 intervals.
    for tip in [0.0, 0.0274] {
        let b = beam(tip, 40);
        let s = structure(b.clone(), 0.45);
        let l = b.length;
        for (r, beta) in roots(l, tip / b.rho_a(), 2).into_iter().enumerate() {
            let x = beta * l;
            let sigma = (x.cosh() + x.cos()) / (x.sinh() + x.sin());
            let phi = |y: f64| {
                let z = beta * y;
                z.cosh() - z.cos() - sigma * (z.sinh() - z.sin())
            };
            let n = 20_000;
            let h = l / n as f64;
            let integral: f64 = (0..=n)
                .map(|i| {
                    let w = if i == 0 || i == n {
                        1.0
                    } else if i % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    };
                    w * phi(i as f64 * h).powi(2)
                })
                .sum::<f64>()
                * h
                / 3.0;
            let exact = (b.rho_a() * integral + tip * phi(l).powi(2)) / phi(l).powi(2);
            let fe = s.at_actuator(r).modal_mass.unwrap();
            assert!(
                (fe / exact - 1.0).abs() < 1e-4,
                "tip {tip}, mode {}: FE {fe} vs exact {exact}",
                r + 1
            );
        }
        // The bare cantilever's classic value: a quarter of the beam's mass at the tip.
        if tip == 0.0 {
            let m = s.at_actuator(0).modal_mass.unwrap();
            assert!((m / (0.25 * b.rho_a() * l) - 1.0).abs() < 1e-3, "{m}");
        }
    }
}

#[test]
fn the_testbed_beam_reproduces_table_1() {
    let (mt, xa) = fit_testbed().unwrap();
    let s = testbed_beam().unwrap();
    let m = s.at_actuator(0);
    assert!((m.modal_mass.unwrap() / TABLE1_M1 - 1.0).abs() < 1e-8);
    assert!((m.modal_stiffness.unwrap() / TABLE1_KT - 1.0).abs() < 1e-8);
    let f1 = s.natural_frequencies_hz()[0];
    assert!((f1 - 8.58).abs() < 0.005, "{f1}");
    // The fitted values: a tip mass of about a quarter of the beam's mass, the actuator
    // inboard of the tip.
    assert!(
        (0.02..0.04).contains(&mt) && (0.3..0.45).contains(&xa),
        "{mt} {xa}"
    );
    let layout = s.layout.as_ref().unwrap();
    assert_eq!((layout.actuator_position, layout.beam.tip_mass), (xa, mt));
}

/// A 2-DOF structure, ground–k_a–m_a–k_b–m_b, actuator and sensor on m_a; with a large
/// `k_b / m_b` mode 2 is far above mode 1.
fn two_dof(separation: f64) -> Structure {
    let (ma, ka): (f64, f64) = (0.08, 250.0);
    let mb = 0.013;
    let kb = mb * (separation * (ka / ma).sqrt()).powi(2);
    let m = DMatrix::from_row_slice(2, 2, &[ma, 0.0, 0.0, mb]);
    let k = DMatrix::from_row_slice(2, 2, &[ka + kb, -kb, -kb, kb]);
    let md = nppf_structure::modes::modes(&m, &k).unwrap();
    let c = md.modal_damping(&m, 0.01);
    Structure::new(
        m,
        c,
        k,
        vec![1.0, 0.0],
        vec![1.0, 0.0],
        2e8,
        Some(Gain::G1(39000.0)),
        vec![0.004, 0.0165],
        None,
    )
    .unwrap()
}

#[test]
fn one_mode_without_correction_is_eq_5_and_6_exactly() {
    let s = two_dof(30.0);
    let model = ModalModel::new(&s, 0, 0.0, false).unwrap();
    assert_eq!(model.kept, vec![0]);
    let at = s.at_actuator(0);
    let (m1, kt) = (at.modal_mass.unwrap(), at.modal_stiffness.unwrap());
    let plant = Plant::new(m1, kt, 0.0, s.k3, 0.01).unwrap();
    let ctl = LoopController {
        g1: 39000.0,
        omega_f: 1.03 * plant.omega_1(),
        alpha: 0.14,
        kappa: 2e15,
    };
    let controller =
        nppf_ppf::model::Controller::new(ctl.g1, ctl.omega_f, ctl.alpha, ctl.kappa).unwrap();
    let p = Normalised::from_dimensional(&plant, &controller, 0.0165).unwrap();
    let ours = model.system(s.k3, 0.0165, &[ctl]).unwrap();
    let paper = normalised_system(&p, Control::Nppf).unwrap();
    let close = |a: &DMatrix<f64>, b: &DMatrix<f64>| (a - b).amax() <= 1e-12 * b.amax();
    assert!(close(ours.mass(), paper.mass()));
    assert!(
        close(ours.damping(), paper.damping()),
        "{} vs {}",
        ours.damping(),
        paper.damping()
    );
    assert!(close(ours.stiffness(), paper.stiffness()));
    assert_eq!(ours.forcing(), paper.forcing());
    let mut f1 = [0.0; 2];
    let mut f2 = [0.0; 2];
    ours.nonlinear_force(&[0.7, -1.1], &[0.0, 0.0], &mut f1);
    paper.nonlinear_force(&[0.7, -1.1], &[0.0, 0.0], &mut f2);
    for i in 0..2 {
        assert!(
            (f1[i] - f2[i]).abs() <= 1e-12 * f2[i].abs().max(1e-300),
            "{f1:?} vs {f2:?}"
        );
    }
}

#[test]
fn far_modes_leave_the_single_mode_design_unchanged() {
    // Mode 2 at 30 × mode 1: the structure's design and check must agree with today's
    // single-DOF design and prediction of mode 1's modal parameters (computed here by
    // hand from the 2 x 2 eigenproblem, not by the crate).
    let s = two_dof(30.0);
    let (ma, mb) = (s.mass[(0, 0)], s.mass[(1, 1)]);
    let (ka_kb, kb) = (s.stiffness[(0, 0)], s.stiffness[(1, 1)]);
    // det(K − λ M) = 0: ma mb λ² − (ka_kb mb + kb ma) λ + (ka_kb kb − kb²) = 0.
    let (a, b, c) = (ma * mb, -(ka_kb * mb + kb * ma), ka_kb * kb - kb * kb);
    let l1 = (-b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
    // Shape (1, r): (ka_kb − l1 ma) − kb r = 0; modal mass at DOF 0: ma + mb r².
    let ratio = (ka_kb - l1 * ma) / kb;
    let m1 = ma + mb * ratio * ratio;
    let setup = Setup {
        plant: Plant::new(m1, l1 * m1, 0.0, 2e8, 0.01).unwrap(),
        controller: ControllerGain { g1: 39000.0 },
        excitation: Excitation::new(vec![0.004, 0.0165]).unwrap(),
    };
    let options = StructureOptions {
        max_frequency_hz: Some(1.0),
        ..Default::default()
    };
    let sdof = predict(&setup, &options.prediction, |_| {})
        .unwrap()
        .summary();
    let d = design_structure(&s, &options, |_| {}).unwrap().summary;
    let rel = |x: f64, y: f64| (x / y - 1.0).abs();
    assert!(rel(d.lppf.g, sdof.lppf.g) < 1e-9);
    assert!(rel(d.lppf.alpha, sdof.lppf.alpha) < 1e-9);
    assert!(rel(d.lppf.omega_f_rad_s, sdof.lppf.omega_f_rad_s) < 1e-9);
    assert!(rel(d.nppf.kappa, sdof.nppf.kappa) < 1e-9);
    assert!(rel(d.natural_frequency_hz, sdof.natural_frequency_hz) < 1e-9);
    // The other mode's quasi-static flexibility at mode 1 is (ω1/ω2)² ≈ 1e-3 of mode
    // 1's: the peaks agree to a few parts in ten thousand (measured: below 4e-4).
    for (l, r) in d.levels.iter().zip(&sdof.levels) {
        for (x, y) in [(&l.none, &r.none), (&l.lppf, &r.lppf), (&l.nppf, &r.nppf)] {
            eprintln!(
                "{} mN: structure {} / {}, single mode {} / {} (from rest / worst)",
                l.force_n * 1e3,
                x.max_receptance_m_per_n,
                x.worst_receptance_m_per_n,
                y.max_receptance_m_per_n,
                y.worst_receptance_m_per_n
            );
            assert!(
                rel(x.max_receptance_m_per_n, y.max_receptance_m_per_n) < 2e-3,
                "{} mN: {} vs {}",
                l.force_n * 1e3,
                x.max_receptance_m_per_n,
                y.max_receptance_m_per_n
            );
            assert!(
                rel(x.worst_receptance_m_per_n, y.worst_receptance_m_per_n) < 2e-3,
                "{} mN worst: {} vs {}",
                l.force_n * 1e3,
                x.worst_receptance_m_per_n,
                y.worst_receptance_m_per_n
            );
            assert!((x.max_frequency_hz / y.max_frequency_hz - 1.0).abs() < 5e-3);
        }
    }
    assert!(d.closed_loop_stable);
}

#[test]
fn adding_modes_changes_the_testbed_response_by_less_than_1e_6() {
    // The NPPF's response from rest at the test bed's 16.5 mN over the design range,
    // with the default model (modes up to 3 x the highest analysed frequency, plus the
    // static correction) against every one of the 80 modes.
    let s = testbed_beam().unwrap();
    let top = 1.2 * 1.2 * s.modes.omega[2];
    let peak = |omega_max: f64, correction: bool| {
        let model = ModalModel::new(&s, 0, omega_max, correction).unwrap();
        let plant = Plant::new(0.093, 270.27, 0.0, 2e8, 0.01).unwrap();
        let ctl = LoopController {
            g1: 39000.0,
            omega_f: plant.omega_1(),
            alpha: 0.1391,
            kappa: plant.kappa(0.099),
        };
        let sys = model.system(s.k3, 0.0165, &[ctl]).unwrap();
        let frf = FrfOptions {
            hb: HbOptions::default(),
            continuation: ContinuationOptions {
                omega_start: 0.5,
                omega_end: 2.5,
                ..Default::default()
            },
            skip_stability: true,
            ..Default::default()
        };
        let r = frequency_response(&sys, &frf, |_| {}).unwrap();
        let n = sys.dofs();
        (
            r.points()
                .iter()
                .map(|p| max_abs(&p.x, n, 5, 0))
                .fold(0.0, f64::max),
            model.kept.len(),
        )
    };
    let (default, kept) = peak(3.0 * top, true);
    let (all, every) = peak(f64::INFINITY, true);
    assert_eq!(every, 80);
    assert!(kept < 10, "{kept}");
    let (bare, _) = peak(3.0 * top, false);
    eprintln!("default model ({kept} modes + correction) {default}, without correction {bare}, all 80 modes {all}");
    // Stated in the crate's docs: below 1e-3; measured: about 1e-12, the static
    // correction carrying the truncated modes' flexibility.
    assert!((default / all - 1.0).abs() < 1e-6, "{default} vs {all}");
    assert!((bare / all - 1.0).abs() > (default / all - 1.0).abs());
}

#[test]
fn a_design_that_destabilises_the_loop_is_refused_not_reported() {
    // At zero frequency the filter (DC gain 1/ω_f²) closes the collocated loop into the
    // static stiffness K - (g1/ω_f²) b bᵀ: a real pole crosses zero once
    // g1 > ω_f² / (bᵀ K⁻¹ b), the static flexibility's closed form.
    let on = |g1: f64| {
        let s = Structure::from_beam(
            beam(0.0274, 20),
            0.01,
            0.375,
            0.375,
            2e8,
            Some(Gain::G1(g1)),
            vec![0.0165],
        )
        .unwrap();
        let options = StructureOptions {
            mode: 2,
            ..StructureOptions::default()
        };
        let flexibility = s.static_flexibility().unwrap();
        (design_structure(&s, &options, |_| {}), flexibility)
    };
    let (stable, flexibility) = on(39000.0);
    let summary = match stable {
        Ok(d) => d.summary,
        Err(e) => panic!("{e}"),
    };
    let omega_f = summary.lppf.omega_f_rad_s;
    let limit = summary.closed_loop.g1_max.unwrap();
    let exact = omega_f * omega_f / flexibility;
    assert!((limit / exact - 1.0).abs() < 1e-6, "{limit} vs {exact}");
    // Above it: refused, with no response, the pole and the limit named.
    let e = match on(2.0 * exact).0 {
        Ok(_) => panic!("an unstable loop's design was reported"),
        Err(e) => e,
    };
    assert!(matches!(e, nppf_structure::StructureError::Unstable(_)));
    let text = e.to_string();
    assert!(
        text.starts_with("mode 2: the closed loop is unstable with the LPPF designed on it")
            && text.contains("damping ratio -1")
            && text.contains("no response or reduction is reported")
            && text.contains("it is stable below g1 = "),
        "{text}"
    );
}

#[test]
fn unsupported_or_uncontrollable_designs_are_refused() {
    // A free two-mass chain (a rigid-body mode): modes are computed, the design refused.
    let m = DMatrix::identity(2, 2);
    let k = DMatrix::from_row_slice(2, 2, &[1.0, -1.0, -1.0, 1.0]);
    let c = DMatrix::identity(2, 2) * 0.01;
    let s = Structure::new(
        m,
        c.clone(),
        k,
        vec![1.0, 0.0],
        vec![1.0, 0.0],
        1.0,
        Some(Gain::G(0.05)),
        vec![0.1],
        None,
    )
    .unwrap();
    assert!(s.modes.omega[0].abs() < 1e-7);
    let e = design_structure(&s, &StructureOptions::default(), |_| {}).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("stiffness: the structure has a rigid-body mode"),
        "{e}"
    );
    // Two equal masses, symmetric springs, actuator on DOF 0 and sensor on DOF 1: mode 2
    // moves them in antiphase, so a PPF from that sensor would be a positive feedback.
    let m = DMatrix::identity(2, 2);
    let k = DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 2.0]);
    let s = Structure::new(
        m,
        c,
        k,
        vec![1.0, 0.0],
        vec![0.0, 1.0],
        1.0,
        Some(Gain::G(0.05)),
        vec![0.1],
        None,
    )
    .unwrap();
    let options = StructureOptions {
        mode: 2,
        ..Default::default()
    };
    let e = design_structure(&s, &options, |_| {}).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("sensor: mode 2 moves the sensor in antiphase"),
        "{e}"
    );
    let options = StructureOptions {
        mode: 3,
        ..Default::default()
    };
    let e = design_structure(&s, &options, |_| {}).unwrap_err();
    assert!(
        e.to_string().starts_with("mode: must be from 1 to 2"),
        "{e}"
    );
}

/// The levels run in parallel (rayon): one thread and two give the same design, spillover
/// included, to the bit.
#[test]
fn the_design_is_the_same_on_one_thread_and_two() {
    let mut s = two_dof(3.0);
    s.levels = vec![0.004, 0.0165, 0.027];
    let options = StructureOptions::default();
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| design_structure(&s, &options, |_| {}).unwrap().summary)
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one.levels.len(), 3);
    assert!(!one.spillover.is_empty(), "the test needs a spillover mode");
    assert_eq!(one, two);
}

#[test]
fn the_beams_softer_response_at_27_mn_is_static_flexibility_and_mode_2_at_3_omega() {
    // docs/commands/design.md: uncontrolled at 27 mN the beam's peak (max |x| at the
    // actuator, main branch) is 4.5 % below the single mode's (eq. 5-6). At H = 1 there is
    // no third harmonic, so the other modes answer the cubic force only quasi-statically:
    // that part is the static flexibility. From H = 3 on, the third harmonic (3 x 17.1
    // = 51 Hz, 0.83 of mode 2's 61.9 Hz) drives mode 2 as well; a model of modes 1-2 and
    // the correction gives what the default one (modes 1-5) does.
    let s = testbed_beam().unwrap();
    let top = 1.2 * 1.2 * s.modes.omega[2];
    let peak = |omega_max: f64, correction: bool, harmonics: usize| {
        let model = ModalModel::new(&s, 0, omega_max, correction).unwrap();
        let sys = model.system(s.k3, 0.027, &[]).unwrap();
        let frf = FrfOptions::over(harmonics, [0.5, 2.5]);
        let frf = FrfOptions {
            skip_stability: true,
            ..frf
        };
        let r = frequency_response(&sys, &frf, |_| {}).unwrap();
        let n = sys.dofs();
        let top = r
            .points()
            .iter()
            .map(|p| (max_abs(&p.x, n, harmonics, 0), p.omega));
        top.fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
    };
    let change = |h: usize| peak(3.0 * top, true, h).0 / peak(0.0, false, h).0 - 1.0;
    let (first_harmonic, all) = (change(1), change(5));
    eprintln!("beam against single mode at 27 mN: H = 1 {first_harmonic}, H = 5 {all}");
    assert!(
        first_harmonic < -0.012 && first_harmonic > -0.025,
        "{first_harmonic}"
    );
    assert!(all < -0.04 && all > -0.05, "{all}");
    let (two_modes, _) = peak(1.01 * s.modes.omega[1], true, 5);
    let (default, at) = peak(3.0 * top, true, 5);
    assert!(
        (two_modes / default - 1.0).abs() < 1e-4,
        "{two_modes} {default}"
    );
    // The peak's third harmonic against mode 2 (Ω normalised by mode 1's frequency).
    let ratio = 3.0 * at * s.modes.omega[0] / s.modes.omega[1];
    assert!((ratio - 0.83).abs() < 0.01, "{ratio}");
}
