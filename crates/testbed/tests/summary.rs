//! The summaries the CLI and the Python package report, against closed forms.

use nppf_ppf::model::Setup;
use nppf_testbed::{BedConfig, ControllerKind, TestBed, Tuning};

fn bed(kind: ControllerKind) -> TestBed {
    let tuning = Tuning {
        kind,
        ..Default::default()
    };
    TestBed::new(BedConfig::from_setup(&Setup::table1(), &tuning).unwrap()).unwrap()
}

#[test]
fn closed_form_peak_without_control_is_the_oscillators() {
    // 1 / (m s^2 + c s + k): peak at f_n sqrt(1 - 2 zeta^2), of 1 / (2 zeta k sqrt(1 - zeta^2)).
    let bed = bed(ControllerKind::None);
    let c = bed.config();
    let damping = c.inherent_damping()
        - if c.branches.negative_damping {
            c.g_neg
        } else {
            0.0
        };
    let zeta = damping / (2.0 * (c.k_t * c.m1).sqrt());
    let f_n = (c.k_t / c.m1).sqrt() / std::f64::consts::TAU;
    let peaks = bed.closed_form_peaks([0.8 * f_n, 1.2 * f_n], 0.001);
    assert_eq!(peaks.len(), 1, "{peaks:?}");
    let f = f_n * (1.0 - 2.0 * zeta * zeta).sqrt();
    let m = 1.0 / (2.0 * zeta * c.k_t * (1.0 - zeta * zeta).sqrt());
    assert!(
        (peaks[0].frequency_hz - f).abs() < 1e-4 * f,
        "{peaks:?} vs {f}"
    );
    assert!(
        (peaks[0].magnitude - m).abs() < 1e-6 * m,
        "{peaks:?} vs {m}"
    );
}

#[test]
fn the_tuned_lppf_has_two_closed_form_peaks_around_the_resonance() {
    let bed = bed(ControllerKind::Lppf);
    let c = bed.config();
    let f_n = (c.k_t / c.m1).sqrt() / std::f64::consts::TAU;
    let peaks = bed.closed_form_peaks([0.6 * f_n, 1.4 * f_n], 0.001);
    assert_eq!(peaks.len(), 2, "{peaks:?}");
    assert!(peaks[0].frequency_hz < f_n && f_n < peaks[1].frequency_hz);
}

#[test]
fn the_summary_names_the_controller_and_the_loop() {
    let s = bed(ControllerKind::Lppf).summary();
    assert_eq!(s.controller, "lppf");
    assert_eq!(s.kappa, 0.0);
    let n = bed(ControllerKind::Nppf);
    let s = n.summary();
    assert_eq!(s.controller, "nppf");
    assert_eq!(s.kappa, n.config().controller.params.kappa);
    assert!(s.kappa > 0.0);
    assert_eq!(s.sample_rate, n.config().sample_rate);
}
