//! The multi-mode plant ([`PlantModel::Modes`]) against the single-mode bed and against
//! the linear receptance of a modal model computed here.

use std::f64::consts::TAU;

use nppf_testbed::{BedConfig, ControllerKind, ModalPlant, PlantMode, PlantModel, TestBed, Tuning};
use num_complex::Complex64;

fn sine(force: f64, hz: f64, fs: f64) -> impl FnMut(usize) -> f64 {
    move |n| force * (TAU * hz * n as f64 / fs).sin()
}

/// Today's single mode written as one mass-normalised mode: `omega = sqrt(k_t / m1)`,
/// `input = output = 1 / sqrt(m1)`.
fn one_mode(c: &BedConfig) -> PlantModel {
    let phi = 1.0 / c.m1.sqrt();
    PlantModel::Modes(ModalPlant {
        modes: vec![PlantMode {
            omega: (c.k_t / c.m1).sqrt(),
            zeta: c.zeta,
            input: phi,
            output: phi,
        }],
        residual_flexibility: 0.0,
    })
}

#[test]
fn one_mode_is_todays_plant() {
    // The whole nonlinear loop (cubic spring, NPPF, negative damping) at 27 mN, 10 Hz.
    for kind in [ControllerKind::Nppf, ControllerKind::None] {
        let single = BedConfig::table1(&Tuning::optimal(kind)).unwrap();
        let mut modal = single.clone();
        modal.plant = one_mode(&single);
        let (a, b) = (TestBed::new(single).unwrap(), TestBed::new(modal).unwrap());
        let fs = a.config().sample_rate;
        let n = (3.0 * fs) as usize;
        let xa = a.simulate(n, sine(27e-3, 10.0, fs), |_| {}).unwrap();
        let xb = b.simulate(n, sine(27e-3, 10.0, fs), |_| {}).unwrap();
        let peak = xa.displacement.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let worst = xa
            .displacement
            .iter()
            .zip(&xb.displacement)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(
            peak > 1e-4 && worst <= 1e-12 * peak,
            "{kind:?}: worst {worst:e}, peak {peak:e}"
        );
        for f in [2.0, 8.58, 9.3, 40.0] {
            let (ra, rb) = (a.linear_receptance(f), b.linear_receptance(f));
            assert!(
                (ra - rb).norm() <= 1e-13 * ra.norm(),
                "{f} Hz: {ra} vs {rb}"
            );
        }
        assert_eq!(a.summary().plant_modes, 1);
    }
}

/// Three modes at the test bed beam's 8.58, 61.86 and 183.73 Hz (5 % damping so that
/// transients die within the run), a residual flexibility, non-collocated gains.
fn three_modes() -> ModalPlant {
    let mode = |hz: f64, input: f64, output: f64| PlantMode {
        omega: TAU * hz,
        zeta: 0.05,
        input,
        output,
    };
    ModalPlant {
        modes: vec![
            mode(8.58, 3.28, 3.1),
            mode(61.86, -4.0, -3.5),
            mode(183.73, 2.5, 2.9),
        ],
        residual_flexibility: 2e-6,
    }
}

#[test]
fn slow_sine_at_low_level_follows_the_modal_receptance() {
    let mut c = BedConfig::table1(&Tuning::optimal(ControllerKind::None)).unwrap();
    let mp = three_modes();
    c.plant = PlantModel::Modes(mp.clone());
    // No loop but the (negligible at this level) cubic spring: g_neg = 0 leaves the modal
    // damping 2 zeta omega.
    c.g_neg = 0.0;
    c.branches.negative_damping = false;
    c.branches.control = false;
    let bed = TestBed::new(c).unwrap();
    let fs = bed.config().sample_rate;
    let dt = 1.0 / fs;
    let force = 1e-5;
    for hz in [3.0, 8.0, 30.0, 62.0, 150.0, 300.0] {
        let (settle, record) = ((8.0 * fs) as usize, (2.0 * fs) as usize);
        let x = bed
            .simulate(settle + record, sine(force, hz, fs), |_| {})
            .unwrap()
            .displacement;
        // x_n = F Im(G e^{i w t_n}) over whole periods: G = 2i / (N F) sum x_n e^{-i w t_n}.
        let w = TAU * hz;
        let sum: Complex64 = (settle..settle + record)
            .map(|n| x[n] * Complex64::from_polar(1.0, -w * n as f64 * dt))
            .sum();
        let measured = Complex64::new(0.0, 2.0) * sum / (record as f64 * force);
        // The modal receptance sum_r o_r a_r / (w_r^2 - w^2 + 2 i zeta_r w_r w), seen
        // through the zero-order hold (a delay of half a sample and sinc(w T / 2)); the
        // residual flexibility reads the force held over the previous sample (delay T).
        let s = Complex64::new(0.0, w);
        let modal: Complex64 = mp
            .modes
            .iter()
            .map(|m| {
                m.output * m.input
                    / (m.omega * m.omega - w * w + Complex64::new(0.0, 2.0 * m.zeta * m.omega * w))
            })
            .sum();
        let half = 0.5 * w * dt;
        let expected = modal * (half.sin() / half) * (-s * 0.5 * dt).exp()
            + mp.residual_flexibility * (-s * dt).exp();
        assert!(
            (measured - expected).norm() < 1e-5 * expected.norm(),
            "{hz} Hz: {measured} vs {expected}"
        );
        // And the bed's own continuous receptance to within the hold's half-sample delay.
        let own = bed.linear_receptance(hz);
        assert!(
            (own - expected).norm() < 1.1 * half * expected.norm() + 1e-12,
            "{hz} Hz"
        );
    }
}

#[test]
fn bad_modal_data_is_an_error_naming_the_field() {
    let base = BedConfig::table1(&Tuning::default()).unwrap();
    type Spoil = fn(&mut ModalPlant);
    let cases: [(&str, Spoil); 4] = [
        ("plant.modes", |p| p.modes.clear()),
        ("plant.modes[1].omega", |p| p.modes[1].omega = -1.0),
        ("plant.modes[2].zeta", |p| p.modes[2].zeta = 1.5),
        ("plant.residual_flexibility", |p| {
            p.residual_flexibility = f64::NAN
        }),
    ];
    for (field, spoil) in cases {
        let mut mp = three_modes();
        spoil(&mut mp);
        let mut c = base.clone();
        c.plant = PlantModel::Modes(mp);
        let e = TestBed::new(c).unwrap_err().to_string();
        assert!(e.contains(field), "{field}: {e}");
    }
}

#[test]
fn closed_loop_on_three_modes_follows_the_sampled_loop() {
    // LPPF, negative damping and the (negligible) cubic spring on, 1 % modes: the
    // continuous loop closed on the modal model, computed here: the inherent damping
    // `2 zeta omega + g_neg a^2` per mode, `H = sum o a / (s^2 + c_r s + omega^2) + d`,
    // `x / F_d = H / (1 - H (g_neg s + g1 / C))`, `C = s^2 + 2 alpha omega_f s + omega_f^2`.
    // The discrete loop differs from that by terms of order `omega T` (0.1 % at 3 Hz,
    // 6.5 % at mode 2, where the sample delay of the large negative-damping loop acts on
    // a 1 % mode); with the hold and the backward difference put in, the rest (the
    // prewarped Tustin filter against `C`) is below 2e-6 (measured).
    let mut c = BedConfig::table1(&Tuning::optimal(ControllerKind::Lppf)).unwrap();
    let mut mp = three_modes();
    for m in &mut mp.modes {
        m.zeta = 0.01;
    }
    // Collocated, as the beam.
    for m in &mut mp.modes {
        m.output = m.input;
    }
    mp.modes[0].input = 1.0 / c.m1.sqrt();
    mp.modes[0].output = mp.modes[0].input;
    c.plant = PlantModel::Modes(mp.clone());
    let p = c.controller.params;
    let g_neg = c.g_neg;
    let bed = TestBed::new(c).unwrap();
    let fs = bed.config().sample_rate;
    let dt = 1.0 / fs;
    let force = 1e-5;
    for hz in [3.0, 7.0, 8.6, 11.0, 30.0, 62.0] {
        // Whole periods in the 5 s record.
        let (settle, record) = ((20.0 * fs) as usize, (5.0 * fs) as usize);
        let x = bed
            .simulate(settle + record, sine(force, hz, fs), |_| {})
            .unwrap()
            .displacement;
        let w = TAU * hz;
        let sum: Complex64 = (settle..settle + record)
            .map(|n| x[n] * Complex64::from_polar(1.0, -w * n as f64 * dt))
            .sum();
        let measured = Complex64::new(0.0, 2.0) * sum / (record as f64 * force);
        let s = Complex64::new(0.0, w);
        let h: Complex64 = mp
            .modes
            .iter()
            .map(|m| {
                let cr = 2.0 * m.zeta * m.omega + g_neg * m.input * m.input;
                m.output * m.input / (s * s + cr * s + m.omega * m.omega)
            })
            .sum::<Complex64>()
            + mp.residual_flexibility;
        let filter = s * s + 2.0 * p.alpha * p.omega_f * s + p.omega_f * p.omega_f;
        let expected = h / (1.0 - h * (g_neg * s + p.g1 / filter));
        // The same loop with the sampling's two leading effects: the plant seen through
        // the hold (half a sample, sinc; the residual a whole sample) and the backward
        // difference `(1 - z^-1) fs` for `s` in the negative-damping loop.
        let half = 0.5 * w * dt;
        let z_inv = (-s * dt).exp();
        let held: Complex64 = h - mp.residual_flexibility;
        let h_d =
            held * (half.sin() / half) * (-s * 0.5 * dt).exp() + mp.residual_flexibility * z_inv;
        let sampled = h_d / (1.0 - h_d * (g_neg * (1.0 - z_inv) * fs + p.g1 / filter));
        assert!(
            (measured - sampled).norm() < 1e-5 * sampled.norm()
                && (measured - expected).norm() < 0.1 * expected.norm(),
            "{hz} Hz: {measured} vs {sampled} (sampled), {expected} (continuous)"
        );
    }
}
