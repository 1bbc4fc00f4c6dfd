//! `nppf testbed` from the command line: the tests of section 3 on the virtual test bed,
//! checked against the closed-form receptance of the loop derived here from eq. (7) and
//! eq. (14) (not from the code under test) and against the paper's observations
//! (Figures 12 and 13(c)). Runs are shortened so that each takes well under a second in
//! release.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serde_json::Value;

/// Table 1.
const M1: f64 = 0.093;
const K_T: f64 = 270.27;
const G1: f64 = 39000.0;
/// Section 2.4: the primary's modal damping.
const ZETA: f64 = 0.01;

fn omega_1() -> f64 {
    (K_T / M1).sqrt()
}

/// Normalised gain g = g1 / (k_t omega_1^2) (eq. 4).
fn g() -> f64 {
    G1 / (K_T * omega_1().powi(2))
}

/// Eq. (14) with mu = 1 (eq. 11).
fn alpha_opt() -> f64 {
    (3.0 * g() / (4.0 * (2.0 - g()))).sqrt()
}

/// |x / F| (m/N) of the linear loop: eq. (7) with the primary's damping,
/// `y1 = C / ((s^2 + 2 zeta s + 1) C - g)`, `C = s^2 + 2 alpha s + 1`, `s = j f / f1`,
/// and `x / F = y1 / k_t`. Without control, `1 / (s^2 + 2 zeta s + 1) / k_t`.
fn closed_form(freq_hz: f64, controlled: bool) -> f64 {
    let w = std::f64::consts::TAU * freq_hz / omega_1();
    // Complex arithmetic by hand: (re, im).
    let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    let plant = (1.0 - w * w, 2.0 * ZETA * w);
    let norm = |a: (f64, f64)| a.0.hypot(a.1);
    if !controlled {
        return 1.0 / norm(plant) / K_T;
    }
    let c = (1.0 - w * w, 2.0 * alpha_opt() * w);
    let pc = mul(plant, c);
    norm(c) / norm((pc.0 - g(), pc.1)) / K_T
}

/// The local maxima (frequency, magnitude) of the closed form in `band`, on a 0.0005 Hz
/// grid.
fn closed_form_peaks(band: [f64; 2], controlled: bool) -> Vec<(f64, f64)> {
    let f: Vec<f64> = (0..=((band[1] - band[0]) / 5e-4) as usize)
        .map(|k| band[0] + 5e-4 * k as f64)
        .collect();
    let m: Vec<f64> = f.iter().map(|&f| closed_form(f, controlled)).collect();
    (1..m.len() - 1)
        .filter(|&i| m[i] > m[i - 1] && m[i] >= m[i + 1])
        .map(|i| (f[i], m[i]))
        .collect()
}

fn nppf() -> Command {
    Command::cargo_bin("nppf").unwrap()
}

/// Runs `nppf testbed ARGS --json` and parses stdout.
fn json(args: &[&str]) -> Value {
    let out = nppf()
        .arg("testbed")
        .args(args)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// `[(frequency_hz, magnitude)]` of a JSON list of peaks.
fn peaks(v: &Value) -> Vec<(f64, f64)> {
    v.as_array()
        .expect("a list of peaks")
        .iter()
        .map(|p| (f(&p["frequency_hz"]), f(&p["magnitude"])))
        .collect()
}

/// A fresh directory for one test's files.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("nppf-testbed-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Rows of a CSV file as numbers, with its header.
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn white_noise_lppf_matches_the_closed_form_receptance() {
    let dir = scratch("wn");
    let (out, plot) = (dir.join("frf.csv"), dir.join("frf.svg"));
    let r = json(&[
        "white-noise",
        "--controller",
        "lppf",
        "--duration",
        "100",
        "--out",
        s(&out),
        "--plot",
        s(&plot),
    ]);
    // The optimal LPPF of eq. (11), (14).
    let bed = &r["bed"];
    assert_eq!(bed["controller"], "lppf");
    assert!((f(&bed["alpha"]) / alpha_opt() - 1.0).abs() < 1e-9);
    assert!((f(&bed["omega_f"]) / omega_1() - 1.0).abs() < 1e-9);
    assert_eq!(f(&bed["g1"]), G1);
    // Two resonance peaks, each where the closed form has one (0.05 Hz resolution) and
    // as high within 3 % (measured: 0.5 % and 0.5 %, 7.73 vs 7.74 Hz, 9.15 vs 9.18 Hz).
    let measured = peaks(&r["peaks"]);
    let exact = closed_form_peaks([4.0, 15.0], true);
    assert_eq!(measured.len(), 2, "{measured:?}");
    assert_eq!(exact.len(), 2, "{exact:?}");
    for (m, e) in measured.iter().zip(&exact) {
        assert!((m.0 - e.0).abs() < 0.05, "peak at {} Hz vs {} Hz", m.0, e.0);
        assert!(
            (m.1 / e.1 - 1.0).abs() < 0.03,
            "peak {} vs {} m/N",
            m.1,
            e.1
        );
    }
    assert_eq!(r["segments"], 9);
    // The CSV: the estimate beside the closed form, which is eq. (7) to rounding; the
    // estimate within 3 % of it over the resonances.
    let (header, rows) = csv(&out);
    assert_eq!(
        header,
        [
            "frequency_hz",
            "magnitude_m_per_n",
            "phase_deg",
            "coherence",
            "closed_form_magnitude_m_per_n",
            "closed_form_phase_deg"
        ]
    );
    assert_eq!(rows.len(), 100_001);
    let mut checked = 0;
    for row in rows.iter().filter(|r| (6.5..=10.5).contains(&r[0])) {
        let exact = closed_form(row[0], true);
        assert!((row[4] / exact - 1.0).abs() < 1e-6, "{row:?} vs {exact}");
        assert!((row[1] / exact - 1.0).abs() < 0.03, "{row:?} vs {exact}");
        assert!(row[3] > 0.99, "coherence {row:?}");
        checked += 1;
    }
    assert_eq!(checked, 81);
    let svg = std::fs::read_to_string(&plot).unwrap();
    assert!(svg.starts_with("<svg") || svg.starts_with("<?xml"));
    assert!(svg.contains("f (Hz)") && svg.contains("closed form"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn white_noise_without_control_shows_the_one_percent_mode() {
    // One peak at f1 sqrt(1 - 2 zeta^2) = 8.58 Hz of height 1 / (2 zeta k_t) = 0.185 m/N;
    // 40 s segments resolve it to 2 % (the Hann window flattens a 0.17 Hz wide peak).
    let r = json(&[
        "white-noise",
        "--controller",
        "none",
        "--duration",
        "200",
        "--segment",
        "40",
    ]);
    let measured = peaks(&r["peaks"]);
    let exact = closed_form_peaks([4.0, 15.0], false);
    assert_eq!((measured.len(), exact.len()), (1, 1), "{measured:?}");
    assert!((exact[0].1 * 2.0 * ZETA * K_T - 1.0).abs() < 1e-3);
    assert!((measured[0].0 - exact[0].0).abs() < 0.03, "{measured:?}");
    assert!(
        (measured[0].1 / exact[0].1 - 1.0).abs() < 0.03,
        "{measured:?}"
    );
}

#[test]
fn white_noise_signals_file() {
    let dir = scratch("wn-signals");
    let sig = dir.join("signals.csv");
    let r = json(&[
        "white-noise",
        "--duration",
        "8",
        "--signals",
        s(&sig),
        "--every",
        "5",
    ]);
    assert_eq!(r["segment_duration"], 4.0);
    let (header, rows) = csv(&sig);
    assert_eq!(
        header,
        [
            "time_s",
            "disturbance_n",
            "displacement_m",
            "control_force_n"
        ]
    );
    assert_eq!(rows.len(), 16000);
    assert!((rows[1][0] - 5e-4).abs() < 1e-12);
    // 5 mN RMS of force by default.
    let rms = (rows.iter().map(|r| r[1] * r[1]).sum::<f64>() / rows.len() as f64).sqrt();
    assert!((rms / 5e-3 - 1.0).abs() < 0.05, "rms {rms}");
    std::fs::remove_dir_all(&dir).ok();
}

fn sweep_16_5_mn(controller: &str) -> Value {
    json(&[
        "sweep",
        "--controller",
        controller,
        "--force",
        "0.0165",
        "--from",
        "6.5",
        "--to",
        "11",
    ])
}

#[test]
fn figure_12_lppf_has_the_larger_second_peak_nppf_equal_peaks() {
    // 16.5 mN at the paper's 0.02 Hz/s over the resonances (225 s of sweep).
    let lppf = sweep_16_5_mn("lppf");
    let nppf = sweep_16_5_mn("nppf");
    for r in [&lppf, &nppf] {
        assert!(r["envelope_max"].is_f64() && r["envelope_max_frequency_hz"].is_f64());
        assert!(r["jump"].is_boolean());
        assert_eq!(r["samples"], 2_250_001);
    }
    let optimum = closed_form_peaks([4.0, 15.0], true)
        .iter()
        .map(|p| p.1)
        .fold(0.0, f64::max);
    let (pl, pn) = (peaks(&lppf["peaks"]), peaks(&nppf["peaks"]));
    assert_eq!((pl.len(), pn.len()), (2, 2), "{pl:?} {pn:?}");
    // Measured: LPPF 0.0185 and 0.0296 m/N (ratio 1.6), NPPF 0.0214 and 0.0218 (1.02).
    assert!(pl[1].1 > 1.4 * pl[0].1, "LPPF {pl:?}");
    assert!(pn[1].1 > pn[0].1 && pn[1].1 < 1.05 * pn[0].1, "NPPF {pn:?}");
    assert!(pl[1].1 > pn[1].1);
    // The NPPF keeps the linear optimum (closed form 0.0215 m/N) within 3 %; the LPPF's
    // maximum is 37 % above it, on the second peak near 9.6 Hz.
    assert!((f(&nppf["envelope_max"]) / optimum - 1.0).abs() < 0.03);
    assert!(f(&lppf["envelope_max"]) > 1.3 * optimum);
    assert!((9.3..9.9).contains(&f(&lppf["envelope_max_frequency_hz"])));
    assert_eq!(nppf["jump"], false);
}

#[test]
fn figure_13b_peaks_never_exceed_the_envelope_maximum() {
    // 27 mN with sensor noise: the peak-hold envelope is ragged; the reported peaks are
    // samples of it, the highest is envelope_max (at its frequency).
    let r = json(&["sweep", "--force", "0.027", "--sensor-noise", "1e-6"]);
    let emax = f(&r["envelope_max"]);
    let p = peaks(&r["peaks"]);
    assert!(!p.is_empty());
    assert!(p.iter().all(|p| p.1 <= emax), "{p:?} above {emax}");
    let top = p
        .iter()
        .fold((0.0, 0.0), |a, &b| if b.1 > a.1 { b } else { a });
    assert_eq!(top.1, emax);
    assert_eq!(top.0, f(&r["envelope_max_frequency_hz"]));
}

#[test]
fn weak_sweep_envelope_is_the_closed_form_receptance() {
    // 1 mN: delta = 1e-5, the loop is linear; at 0.02 Hz/s the envelope follows the
    // steady state. Measured 0.02153 and 0.02108 m/N at 7.75 and 9.19 Hz.
    let r = json(&[
        "sweep",
        "--controller",
        "lppf",
        "--force",
        "0.001",
        "--from",
        "6.5",
        "--to",
        "11",
    ]);
    let exact = closed_form_peaks([4.0, 15.0], true);
    let measured = peaks(&r["peaks"]);
    assert_eq!(measured.len(), 2, "{measured:?}");
    for (m, e) in measured.iter().zip(&exact) {
        assert!((m.0 - e.0).abs() < 0.05, "{m:?} vs {e:?}");
        assert!((m.1 / e.1 - 1.0).abs() < 0.01, "{m:?} vs {e:?}");
    }
    assert_eq!(r["jump"], false);
}

#[test]
fn sweep_csv_and_plot() {
    let dir = scratch("sweep");
    let (out, plot) = (dir.join("sweep.csv"), dir.join("sweep.png"));
    // 8 to 11 Hz at 0.5 Hz/s: 6 s, 60001 samples, every 10th written.
    let r = json(&[
        "sweep",
        "--force",
        "0.008",
        "--from",
        "8",
        "--to",
        "11",
        "--rate",
        "0.5",
        "--out",
        s(&out),
        "--every",
        "10",
        "--plot",
        s(&plot),
    ]);
    assert_eq!(r["samples"], 60_001);
    assert_eq!((f(&r["from_hz"]), f(&r["to_hz"])), (8.0, 11.0));
    let (header, rows) = csv(&out);
    assert_eq!(
        header,
        [
            "time_s",
            "frequency_hz",
            "normalised_m_per_n",
            "envelope_m_per_n",
            "disturbance_n",
            "displacement_m",
            "control_force_n"
        ]
    );
    assert_eq!(rows.len(), 6001);
    let mut emax: f64 = 0.0;
    for row in &rows {
        // f(t) = 8 + 0.5 t, F_d sin(2 pi (8 t + 0.25 t^2)), x / F_d.
        let t = row[0];
        assert!((row[1] - (8.0 + 0.5 * t)).abs() < 1e-6, "{row:?}");
        let phase = std::f64::consts::TAU * (8.0 * t + 0.25 * t * t);
        assert!((row[4] - 0.008 * phase.sin()).abs() < 1e-9, "{row:?}");
        assert!((row[2] - row[5] / 0.008).abs() < 1e-6 * row[2].abs().max(1e-6));
        emax = emax.max(row[3]);
    }
    // Every 10th sample of the envelope: its maximum within 0.1 % of the full record's.
    let ratio = emax / f(&r["envelope_max"]);
    assert!(ratio <= 1.0 + 1e-6 && ratio > 0.999, "{ratio}");
    let png = std::fs::read(&plot).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    std::fs::remove_dir_all(&dir).ok();
}

/// Lines of a sine response that are no multiple of the forcing frequency.
fn other_lines(r: &Value, forcing: f64) -> Vec<f64> {
    r["frequencies_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(f)
        .filter(|g| {
            let k = (g / forcing).round();
            (g - k * forcing).abs() > 0.02
        })
        .collect()
}

#[test]
fn figure_13c_sine_at_27_mn_is_quasi_periodic_at_9_9_hz() {
    let sine = |hz: &str| {
        json(&[
            "sine",
            "--controller",
            "nppf",
            "--force",
            "0.027",
            "--frequency",
            hz,
        ])
    };
    // 9.9 Hz: the forcing line and side lines (measured 10.41 and 9.39 Hz).
    let qp = sine("9.9");
    let lines: Vec<f64> = qp["frequencies_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(f)
        .collect();
    assert!(lines.len() > 1, "{lines:?}");
    assert!((lines[0] - 9.9).abs() < 0.01);
    assert!(other_lines(&qp, 9.9).len() >= 2, "{lines:?}");
    assert!(qp["max_displacement"].is_f64());
    // 10.3 Hz: periodic again, at a much smaller amplitude (measured 0.31 vs 0.73 mm).
    let periodic = sine("10.3");
    assert!(other_lines(&periodic, 10.3).is_empty(), "{periodic}");
    assert!(f(&periodic["max_displacement"]) < 0.5 * f(&qp["max_displacement"]));
}

#[test]
fn weak_sine_is_the_closed_form_and_the_csv_holds_the_record() {
    let dir = scratch("sine");
    let out = dir.join("sine.csv");
    let r = json(&[
        "sine",
        "--controller",
        "lppf",
        "--force",
        "0.001",
        "--frequency",
        "6",
        "--duration",
        "30",
        "--settle",
        "10",
        "--out",
        s(&out),
    ]);
    let exact = closed_form(6.0, true);
    assert!((f(&r["max_displacement"]) / (1e-3 * exact) - 1.0).abs() < 0.01);
    assert!((f(&r["max_normalised"]) / exact - 1.0).abs() < 0.01);
    assert_eq!(r["frequencies_hz"].as_array().unwrap().len(), 1);
    let (header, rows) = csv(&out);
    assert_eq!(
        header,
        [
            "time_s",
            "disturbance_n",
            "displacement_m",
            "control_force_n"
        ]
    );
    // Every 10th of the 300 000 samples by default (1 kHz): the record's maximum within
    // 1 − cos(π 6 / 1000) ≈ 2e-4 of the full one.
    assert_eq!(rows.len(), 30_000);
    assert!((rows[1][0] - 1e-3).abs() < 1e-12);
    let settled = rows
        .iter()
        .filter(|row| row[0] >= 10.0)
        .map(|row| row[2].abs())
        .fold(0.0, f64::max);
    let ratio = settled / f(&r["max_displacement"]);
    assert!(ratio <= 1.0 + 1e-9 && ratio > 1.0 - 3e-4, "{ratio}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Runs `nppf testbed ARGS`, expects a failure with a one-line message containing
/// `needle`, and no panic.
fn fails(args: &[&str], needle: &str) {
    let out = nppf().arg("testbed").args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: {err}");
    assert!(out.stdout.is_empty(), "{args:?}");
}

#[test]
fn bad_input_is_a_one_line_error_naming_the_flag() {
    let dir = scratch("errors");
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "[plant]\nm1 = 0.093\nk_t = 270.27\nk3 = 2e8\nspring = 1\n[controller]\ng1 = 39000\n",
    )
    .unwrap();
    let negative_mass = dir.join("negative.toml");
    std::fs::write(
        &negative_mass,
        "[plant]\nm1 = -1\nk_t = 270.27\nk3 = 2e8\n[controller]\ng1 = 39000\n",
    )
    .unwrap();
    fn sweep<'a>(extra: &[&'a str]) -> Vec<&'a str> {
        [&["sweep", "--force", "0.01"], extra].concat()
    }
    fails(
        &["sweep", "--force", "-0.01"],
        "--force: must be from 1.00000e-9 N",
    );
    fails(&["sweep", "--force", "NaN"], "--force: must be a finite");
    fails(&["sweep", "--force", "0"], "--force");
    fails(
        &sweep(&["--from", "11", "--to", "8"]),
        "--to: must be above",
    );
    fails(&sweep(&["--from", "9", "--to", "9"]), "--to: must be above");
    fails(&sweep(&["--rate", "0"]), "--rate: must be positive");
    fails(&sweep(&["--rate", "1e-9"]), "--rate: the run would last");
    fails(&sweep(&["--controller", "pid"]), "--controller");
    fails(&sweep(&["--kappa-ratio", "-1"]), "--kappa-ratio");
    fails(&sweep(&["--plot", "x.jpg"]), "--plot");
    fails(
        &["sine", "--force", "0.01", "--frequency", "0"],
        "--frequency: must be from 0.0666667 Hz",
    );
    fails(
        &["sine", "--force", "0.01", "--frequency", "-2"],
        "--frequency",
    );
    fails(
        &["sine", "--force", "0.01", "--frequency", "inf"],
        "--frequency: must be a finite",
    );
    fails(
        &[
            "sine",
            "--force",
            "0.01",
            "--frequency",
            "9",
            "--settle",
            "200",
        ],
        "--settle",
    );
    fails(&["white-noise", "--duration", "-1"], "--duration");
    fails(
        &["white-noise", "--duration", "1e12"],
        "--duration: the run would last",
    );
    fails(&["white-noise", "--alpha-ratio", "0"], "--alpha-ratio");
    fails(&["white-noise", "--g1", "1e9"], "--g1");
    fails(&["white-noise", "--g1", "nan"], "--g1: must be a finite");
    fails(
        &["white-noise", "--duration", "10", "--segment", "20"],
        "--segment",
    );
    fails(&["white-noise", "--band", "20:5"], "--band");
    fails(&["white-noise", "--every", "0"], "--every");
    fails(&["white-noise", "--config", s(&bad)], "--config");
    fails(&["white-noise", "--config", s(&bad)], "spring");
    fails(&["white-noise", "--config", s(&negative_mass)], "plant.m1");
    fails(
        &["white-noise", "--config", s(&dir.join("missing.toml"))],
        "--config",
    );
    fails(&["bogus-test"], "bogus-test");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_config_file_of_table_1_is_the_built_in_bed() {
    let dir = scratch("config");
    let file = dir.join("table1.toml");
    std::fs::write(
        &file,
        "[plant]\nm1 = 0.093\nk_t = 270.27\nk3 = 2e8\nzeta = 0.01\n[controller]\ng1 = 39000\n",
    )
    .unwrap();
    let args = [
        "sweep", "--force", "0.0165", "--from", "8", "--to", "11", "--rate", "0.2",
    ];
    let built_in = json(&args);
    let from_file = json(&[&args[..], &["--config", s(&file)]].concat());
    assert_eq!(built_in, from_file);
    // A different gain is retuned: alpha_opt of eq. (14) for g1 = 20000.
    let r = json(&[&args[..], &["--g1", "20000"]].concat());
    let g = 20000.0 / (K_T * omega_1().powi(2));
    let alpha = (3.0 * g / (4.0 * (2.0 - g))).sqrt();
    assert!((f(&r["bed"]["alpha"]) / alpha - 1.0).abs() < 1e-9);
    std::fs::remove_dir_all(&dir).ok();
}

/// Runs `nppf testbed ARGS`: refused with exit code 2, one line starting `error: FLAG`
/// and holding each of `needles`.
fn refused(args: &[&str], flag: &str, needles: &[&str]) {
    let out = nppf().arg("testbed").args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    assert!(
        err.starts_with(&format!("error: {flag}")),
        "{args:?}: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err} lacks {n}");
    }
    assert!(out.stdout.is_empty());
}

#[test]
fn meaningless_values_and_ignored_flags_are_refused_with_the_range() {
    // The largest force: the bed's 0.1 m of travel over the peak of the linear
    // receptance, which the closed form of eq. (7) puts near 0.0215 m/N (NPPF tuning).
    let peak = (400..1500)
        .map(|k| closed_form(k as f64 * 0.01, true))
        .fold(0.0, f64::max);
    let top = 0.1 / peak;
    let out = nppf()
        .args(["testbed", "white-noise", "--force-rms", "1e-200"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    let hi: f64 = err
        .split(" N ")
        .nth(1)
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{err}"));
    assert!((hi / top - 1.0).abs() < 0.02, "{hi} vs {top}: {err}");
    refused(
        &["white-noise", "--force-rms", "1e-200"],
        "--force-rms",
        &["from 1.00000e-9 N"],
    );
    refused(
        &["sweep", "--force", "100"],
        "--force",
        &["the bed's travel"],
    );
    refused(
        &["sine", "--force", "0.01", "--frequency", "1e-308"],
        "--frequency",
        &["from 0.0666667 Hz", "below 5000 Hz"],
    );
    refused(
        &["sine", "--force", "0.01", "--frequency", "6000"],
        "--frequency",
        &["half --sample-rate"],
    );
    refused(
        &["white-noise", "--segment", "0.001"],
        "--segment",
        &["from 3.33333 s", "to --duration (200 s)"],
    );
    refused(
        &["white-noise", "--duration", "4"],
        "--duration",
        &["6.66667"],
    );
    refused(
        &[
            "sweep",
            "--force",
            "0.01",
            "--controller",
            "none",
            "--kappa-ratio",
            "2",
        ],
        "--kappa-ratio",
        &["no effect with --controller none"],
    );
    refused(
        &[
            "sweep",
            "--force",
            "0.01",
            "--controller",
            "none",
            "--g1",
            "30000",
            "--alpha-ratio",
            "2",
        ],
        "--g1, --alpha-ratio",
        &["no effect with --controller none"],
    );
    refused(
        &[
            "sweep",
            "--force",
            "0.01",
            "--controller",
            "lppf",
            "--beta-rule",
            "exact",
        ],
        "--beta-rule",
        &["no effect with --controller lppf"],
    );
    refused(
        &["white-noise", "--signals", "x.csv", "--out", "x.csv"],
        "--signals",
        &["same file as --out"],
    );
    refused(
        &[
            "sweep", "--force", "0.01", "--out", "y.svg", "--plot", "y.svg",
        ],
        "--plot",
        &["same file as --out"],
    );
}
