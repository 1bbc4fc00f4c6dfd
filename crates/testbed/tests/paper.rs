//! What the test bed must show (issue 5): the experiments of section 3 on the simulated
//! bed, against closed forms and the paper's observations. Long runs over all of Table 1
//! are `#[ignore]`d: `cargo test --release -p nppf-testbed -- --ignored`.

use nppf_ppf::tuning::lppf::{alpha_opt, Lppf};
use nppf_testbed::config::Sensor;
use nppf_testbed::sine::SineOptions;
use nppf_testbed::sweep::{SweepOptions, SweepResult};
use nppf_testbed::white_noise::{WhiteNoiseOptions, WhiteNoiseResult};
use nppf_testbed::{BedConfig, ControllerKind, Peak, TestBed, Tuning};
use num_complex::Complex64;

const M1: f64 = 0.093;
const K_T: f64 = 270.27;
const ZETA: f64 = 0.01;

fn omega_1() -> f64 {
    (K_T / M1).sqrt()
}

/// The closed-form receptance of the linear loop, derived here from eq. (7) and not from
/// the bed: with the primary's damping added (section 2.4, NOTES.md),
/// `y1 = C / ((s^2 + 2 zeta s + 1) C - g)`, `C = s^2 + 2 alpha mu s + mu^2`,
/// `s = j Omega`, `Omega = omega / omega_1`; dimensionally `x / F = y1 / k_t` (eq. 4).
fn closed_form(freq_hz: f64, g1: f64, alpha: f64) -> Complex64 {
    let w1 = omega_1();
    let g = g1 / (K_T * w1 * w1);
    let s = Complex64::new(0.0, std::f64::consts::TAU * freq_hz / w1);
    let c = s * s + 2.0 * alpha * s + 1.0;
    c / ((s * s + 2.0 * ZETA * s + 1.0) * c - g) / K_T
}

fn lppf_bed(tuning: Tuning) -> TestBed {
    TestBed::new(BedConfig::table1(&tuning).unwrap()).unwrap()
}

fn largest_error_in(r: &WhiteNoiseResult, band: [f64; 2], exact: impl Fn(f64) -> Complex64) -> f64 {
    r.frf
        .frequencies
        .iter()
        .zip(&r.frf.h)
        .filter(|(f, _)| (band[0]..=band[1]).contains(*f))
        .map(|(&f, h)| (h.norm() / exact(f).norm() - 1.0).abs())
        .fold(0.0, f64::max)
}

#[test]
fn closed_form_is_eq_7_and_the_bed_uses_it() {
    // Undamped, it is eq. (7) of the tuning code over k_t ...
    let g1 = 39000.0;
    let g = g1 / (K_T * omega_1().powi(2));
    let l = Lppf {
        mu: 1.0,
        alpha: alpha_opt(g),
        g,
    };
    let undamped = |f: f64| {
        let w1 = omega_1();
        let s = Complex64::new(0.0, std::f64::consts::TAU * f / w1);
        let c = s * s + 2.0 * l.alpha * s + 1.0;
        c / ((s * s + 1.0) * c - g) / K_T
    };
    for f in [3.0, 7.7, 8.6, 9.4, 14.0] {
        let y1 = l.receptance(std::f64::consts::TAU * f / omega_1());
        assert!((undamped(f) - y1 / K_T).norm() < 1e-12 * undamped(f).norm());
    }
    // ... and the bed's own closed form of its loop is the same.
    let bed = lppf_bed(Tuning::default());
    for f in [3.0, 7.7, 8.6, 9.4, 14.0] {
        let (a, b) = (bed.linear_receptance(f), closed_form(f, g1, l.alpha));
        assert!((a - b).norm() < 1e-12 * b.norm(), "{f} Hz: {a} vs {b}");
    }
}

#[test]
fn white_noise_h1_matches_the_closed_form_receptance() {
    // Section 3.1 with the optimal LPPF, cubic branches off, 200 s of noise.
    let bed = lppf_bed(Tuning::default());
    let r = bed
        .white_noise(&WhiteNoiseOptions::default(), |_| {})
        .unwrap();
    let alpha = bed.config().controller.params.alpha;
    let exact = |f: f64| closed_form(f, 39000.0, alpha);
    let error = largest_error_in(&r, [6.5, 10.5], exact);
    println!("white noise, LPPF: largest |H1| error in 6.5-10.5 Hz {error:.4}");
    assert!(error < 0.03, "largest error near resonance {error}");
    // The two resonance peaks of the estimate are those of the closed form.
    let p = &r.summary.peaks;
    assert_eq!(p.len(), 2, "{p:?}");
    for peak in p {
        let local_max = (-50..=50)
            .map(|k| peak.frequency_hz + 0.002 * k as f64)
            .map(|f| (f, exact(f).norm()))
            .fold((0.0, 0.0), |m, v| if v.1 > m.1 { v } else { m });
        println!("  peak {peak:?} vs closed form {local_max:?}");
        assert!((peak.frequency_hz - local_max.0).abs() < 0.05);
        assert!((peak.magnitude / local_max.1 - 1.0).abs() < 0.03);
    }
}

/// The larger over the smaller of two peaks.
fn peak_ratio(p: &[Peak]) -> f64 {
    assert_eq!(p.len(), 2, "{p:?}");
    let (a, b) = (p[0].magnitude, p[1].magnitude);
    a.max(b) / a.min(b)
}

#[test]
fn figure_8_alpha_opt_minimises_the_maximum_receptance() {
    // alpha from 1/100 to 100 times alpha_opt, 200 s records with 40 s segments (the
    // light damping at alpha_opt / 100 needs the finer resolution).
    let options = WhiteNoiseOptions {
        segment_duration: 40.0,
        ..Default::default()
    };
    let mut maxima = Vec::new();
    for ratio in [0.01, 0.1, 1.0, 10.0, 100.0] {
        let bed = lppf_bed(Tuning {
            alpha_ratio: ratio,
            ..Tuning::default()
        });
        let r = bed.white_noise(&options, |_| {}).unwrap();
        let alpha = bed.config().controller.params.alpha;
        let exact = |f: f64| closed_form(f, 39000.0, alpha);
        let top = r
            .summary
            .peaks
            .iter()
            .map(|p| p.magnitude)
            .fold(0.0, f64::max);
        let exact_top = (0..5000)
            .map(|k| exact(4.0 + 0.002 * k as f64).norm())
            .fold(0.0, f64::max);
        println!(
            "alpha ratio {ratio}: {} peaks, max {top:.4} m/N (closed form {exact_top:.4})",
            r.summary.peaks.len()
        );
        // The Hann window flattens the sharpest peak (alpha_opt / 100: 0.08 Hz wide at
        // 0.025 Hz resolution); 9 averages leave a random error of a few percent.
        let tolerance = match ratio {
            0.01 => 0.15,
            1.0 => 0.03,
            _ => 0.05,
        };
        assert!(
            (top / exact_top - 1.0).abs() < tolerance,
            "{top} vs {exact_top}"
        );
        maxima.push((ratio, top, r.summary.peaks.len()));
    }
    let best = maxima.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    assert_eq!(best.0, 1.0, "{maxima:?}");
    // Too little damping: two sharp peaks; far too much: the filter is shut and one
    // lightly damped peak is left.
    assert_eq!(maxima[0].2, 2);
    assert_eq!(maxima[4].2, 1);
}

#[test]
fn figure_9_the_peaks_fall_with_the_gain() {
    // Eq. (15): the optimal peak scales as sqrt(2 / g).
    let options = WhiteNoiseOptions {
        duration: 100.0,
        ..Default::default()
    };
    let mut previous = f64::INFINITY;
    for g1 in [10000.0, 20000.0, 39000.0] {
        let bed = lppf_bed(Tuning {
            g1: Some(g1),
            ..Tuning::default()
        });
        let r = bed.white_noise(&options, |_| {}).unwrap();
        let alpha = bed.config().controller.params.alpha;
        let error = largest_error_in(&r, [6.5, 10.5], |f| closed_form(f, g1, alpha));
        let top = r
            .summary
            .peaks
            .iter()
            .map(|p| p.magnitude)
            .fold(0.0, f64::max);
        println!("g1 {g1}: peaks {:?}, error {error:.4}", r.summary.peaks);
        assert!(error < 0.04, "g1 {g1}: error {error}");
        assert_eq!(r.summary.peaks.len(), 2);
        assert!(peak_ratio(&r.summary.peaks) < 1.1);
        assert!(top < previous);
        previous = top;
    }
}

fn sweep(kind: ControllerKind, options: &SweepOptions) -> SweepResult {
    TestBed::table1(kind)
        .unwrap()
        .sweep(options, |_| {})
        .unwrap()
}

#[test]
fn figure_12_lppf_detunes_and_nppf_restores_equal_peaks_at_16_5_mn() {
    // 16.5 mN (delta = 0.0028), 0.02 Hz/s over the resonances (6.5 to 11 Hz, 225 s).
    let options = SweepOptions {
        force: 16.5e-3,
        from_hz: 6.5,
        to_hz: 11.0,
        ..Default::default()
    };
    let lppf = sweep(ControllerKind::Lppf, &options);
    let nppf = sweep(ControllerKind::Nppf, &options);
    let (rl, rn) = (
        peak_ratio(&lppf.summary.peaks),
        peak_ratio(&nppf.summary.peaks),
    );
    println!("16.5 mN LPPF: {:?}", lppf.summary);
    println!("16.5 mN NPPF: {:?}", nppf.summary);
    println!("peak ratios: LPPF {rl:.3}, NPPF {rn:.3}");
    // The LPPF's second peak grows (hardening), the NPPF's stay equal within 5 %.
    assert!(rl > 1.4 && lppf.summary.peaks[1].magnitude > lppf.summary.peaks[0].magnitude);
    assert!(rn < 1.05, "NPPF peak ratio {rn}");
    // ... at about the linear optimum (0.0215 m/N at weak forcing), far below the LPPF.
    assert!(nppf.summary.envelope_max < 0.8 * lppf.summary.envelope_max);
    assert!((nppf.summary.envelope_max / 0.0215 - 1.0).abs() < 0.05);
    assert!(!nppf.summary.jump);
}

/// The roughness of the envelope over `band` (Hz): averaged over bins of 0.01 Hz (0.5 s
/// of sweep, against a modulation period of 2-3 s), the mean absolute second difference
/// over the mean. Near zero for a smooth curve (a resonance peak or valley
/// included); modulation (beating of two frequencies) makes it large.
fn modulation(r: &SweepResult, band: [f64; 2]) -> f64 {
    let bin = (0.01 / 0.02 * r.signals.sample_rate) as usize;
    let e: Vec<f64> = r
        .envelope
        .chunks(bin)
        .enumerate()
        .filter(|(b, _)| (band[0]..=band[1]).contains(&r.frequency_hz(b * bin + bin / 2)))
        .map(|(_, c)| c.iter().sum::<f64>() / c.len() as f64)
        .collect();
    let second: Vec<f64> = e
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs())
        .collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    mean(&second) / mean(&e)
}

#[test]
fn figure_13_nppf_at_27_mn_is_modulated_near_10_hz_then_jumps() {
    // The harmonic balance of eq. (5)-(6) at delta = 0.0074 puts a Neimark-Sacker point
    // at 9.82 Hz: from there the periodic response is unstable. As in the experiment,
    // sensor noise (1 um RMS) lets the instability grow during the sweep.
    let mut config = BedConfig::table1(&Tuning::optimal(ControllerKind::Nppf)).unwrap();
    config.sensor = Sensor {
        noise_rms: 1e-6,
        ..Sensor::default()
    };
    let bed = TestBed::new(config).unwrap();
    let options = SweepOptions {
        force: 27e-3,
        from_hz: 8.5,
        to_hz: 10.8,
        ..Default::default()
    };
    let r = bed.sweep(&options, |_| {}).unwrap();
    let (smooth, modulated) = (modulation(&r, [9.0, 9.75]), modulation(&r, [9.9, 10.18]));
    println!("27 mN NPPF: {:?}", r.summary);
    println!("roughness: 9.0-9.75 Hz {smooth:.2e}, 9.9-10.18 Hz {modulated:.2e}");
    assert!(
        smooth < 2e-3 && modulated > 10.0 * smooth,
        "{smooth} {modulated}"
    );
    // The paper: the response jumps down to the main branch after about 10.1 Hz.
    assert!(r.summary.jump);
    let at = r.summary.jump_frequency_hz.unwrap();
    assert!((10.0..10.5).contains(&at), "jump at {at} Hz");
}

#[test]
fn figure_13c_sine_excitation_at_27_mn_is_quasi_periodic_below_10_2_hz() {
    // From rest, 100 s at each frequency, the last 60 s analysed.
    let bed = TestBed::table1(ControllerKind::Nppf).unwrap();
    let mut result = Vec::new();
    for f in [9.7, 9.9, 10.1, 10.3] {
        let r = bed
            .sine(
                &SineOptions {
                    force: 27e-3,
                    frequency_hz: f,
                    ..Default::default()
                },
                |_| {},
            )
            .unwrap();
        let s = r.summary;
        // Lines at other than multiples of the forcing frequency, above 5 % of the main.
        let other = s
            .frequencies_hz
            .iter()
            .zip(&s.amplitudes)
            .filter(|(&g, &a)| {
                let k = (g / f).round();
                (g - k * f).abs() > 0.02 && a > 0.05 * s.amplitudes[0]
            })
            .count();
        println!(
            "{f} Hz: max {:.4} m/N, lines {:?} Hz, amplitudes {:?}",
            s.max_normalised, s.frequencies_hz, s.amplitudes
        );
        assert!((s.frequencies_hz[0] - f).abs() < 0.01);
        result.push((f, s.max_normalised, other));
    }
    // 9.7 Hz: periodic, before the Neimark-Sacker point; 9.9 and 10.1 Hz: more than one
    // frequency component; 10.3 Hz: periodic again, at a much smaller amplitude.
    assert_eq!(result[0].2, 0, "{result:?}");
    assert!(result[1].2 >= 2 && result[2].2 >= 2, "{result:?}");
    assert_eq!(result[3].2, 0, "{result:?}");
    assert!(result[3].1 < 0.5 * result[2].1, "{result:?}");
}

#[test]
#[ignore = "long: 19 full 550 s sweeps (about 8 s in release)"]
fn figures_10_11_13_full_sweeps_over_table_1() {
    let full = SweepOptions::default();
    println!("Figure 10, LPPF:");
    let mut previous = 0.0;
    for force in [4e-3, 8e-3, 12e-3, 16.5e-3] {
        let r = sweep(ControllerKind::Lppf, &SweepOptions { force, ..full });
        println!("  {force} N: {:?}", r.summary);
        assert!(r.summary.envelope_max > previous);
        previous = r.summary.envelope_max;
    }
    println!("Figure 11, NPPF at 16.5 mN, kappa / kappa_opt:");
    let mut ratios = Vec::new();
    for kappa_ratio in [0.25, 0.5, 1.0, 2.0, 4.0] {
        let bed = TestBed::new(
            BedConfig::table1(&Tuning {
                kind: ControllerKind::Nppf,
                kappa_ratio,
                ..Tuning::default()
            })
            .unwrap(),
        )
        .unwrap();
        let r = bed.sweep(&full, |_| {}).unwrap();
        let p = &r.summary.peaks;
        println!("  {kappa_ratio}: {p:?}");
        // Too little kappa: the second peak is the larger; too much: the first (at 4
        // times the optimum the two have merged into one).
        let ratio = match p.as_slice() {
            [a, b] => b.magnitude / a.magnitude,
            _ => 0.0,
        };
        ratios.push((kappa_ratio, ratio));
    }
    let best = ratios
        .iter()
        .min_by(|a, b| (a.1 - 1.0).abs().total_cmp(&(b.1 - 1.0).abs()))
        .unwrap();
    assert_eq!(best.0, 1.0, "{ratios:?}");
    assert!(ratios[0].1 > 1.2 && ratios[3].1 < 0.8, "{ratios:?}");
    println!("Figure 13, NPPF:");
    for force in [8e-3, 12e-3, 16.5e-3, 20e-3, 23e-3, 27e-3] {
        let r = sweep(ControllerKind::Nppf, &SweepOptions { force, ..full });
        println!("  {force} N: {:?}", r.summary);
        if force <= 20e-3 {
            // The NPPF holds the linear optimum up to 20 mN.
            assert!((r.summary.envelope_max / 0.0215 - 1.0).abs() < 0.06);
            assert!(!r.summary.jump);
        }
    }
}
