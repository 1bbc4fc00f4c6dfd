//! `nppf testbed ... --model beam`: the virtual test bed on the first modes of
//! `builtin:testbed-beam`, checked against the paper's numbers (Table 1: mode 1 at
//! `sqrt(k_t / m1) / 2 pi = 8.58 Hz`, its undamped-oscillator peak `1 / (2 zeta k_t)`; the
//! beam's mode 2 at 61.86 Hz) and against the single-mode bed.

use std::path::PathBuf;

use assert_cmd::Command;
use serde_json::Value;

const M1: f64 = 0.093;
const K_T: f64 = 270.27;
const ZETA: f64 = 0.01;
/// The beam's mode 2 (crates/structure/src/testbed.rs).
const MODE2_HZ: f64 = 61.86;

fn f1() -> f64 {
    (K_T / M1).sqrt() / std::f64::consts::TAU
}

fn run_json(args: &[&str]) -> Value {
    let out = Command::cargo_bin("nppf")
        .unwrap()
        .args(args)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn scratch(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("nppf-testbed-beam-{name}-{}", std::process::id()))
}

#[test]
fn white_noise_on_the_beam_shows_mode_1_and_mode_2() {
    let csv = scratch("wn.csv");
    let csv_s = csv.to_str().unwrap();
    let j = run_json(&[
        "testbed",
        "white-noise",
        "--model",
        "beam",
        "--controller",
        "none",
        "--band",
        "2:100",
        "--duration",
        "100",
        "--out",
        csv_s,
    ]);
    let bed = &j["bed"];
    assert_eq!(bed["model"], "beam");
    assert_eq!(bed["plant_modes"], 5);
    let hz: Vec<f64> = bed["mode_frequencies_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!((hz[0] - f1()).abs() < 1e-6 * f1(), "{hz:?}");
    assert!(
        (hz[1] - MODE2_HZ).abs() < 0.01 && (hz[2] - 183.73).abs() < 0.01,
        "{hz:?}"
    );
    // Mode 1: the estimate's peak at 8.58 Hz (0.05 Hz resolution), of about the
    // oscillator's 1 / (2 zeta k_t) (the higher modes add their flexibility, ~0.1 %).
    let p = &j["peaks"][0];
    let (f, m) = (
        p["frequency_hz"].as_f64().unwrap(),
        p["magnitude"].as_f64().unwrap(),
    );
    let sdof = 1.0 / (2.0 * ZETA * K_T);
    assert!((f - f1()).abs() < 0.05, "{p}");
    assert!((m / sdof - 1.0).abs() < 0.02, "{m} vs {sdof}");
    // Mode 2: a local maximum of the H1 estimate near 61.86 Hz, coherent.
    let text = std::fs::read_to_string(&csv).unwrap();
    let _ = std::fs::remove_file(&csv);
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').map(|v| v.parse().ok()).collect())
        .collect();
    let band: Vec<&Vec<f64>> = rows
        .iter()
        .filter(|r| (45.0..80.0).contains(&r[0]))
        .collect();
    let top = band.iter().max_by(|a, b| a[1].total_cmp(&b[1])).unwrap();
    assert!((top[0] - MODE2_HZ).abs() < 0.2 && top[3] > 0.9, "{top:?}");
    // A resonance, not the band's edge: well above the level at 50 and 75 Hz.
    let at = |hz: f64| {
        band.iter()
            .min_by(|a, b| (a[0] - hz).abs().total_cmp(&(b[0] - hz).abs()))
            .unwrap()[1]
    };
    assert!(
        top[1] > 3.0 * at(50.0) && top[1] > 3.0 * at(75.0),
        "{top:?}"
    );
    // And `peaks` reports it (it is 0.2 % of mode 1, far below a relative threshold, but
    // stands far above the valleys beside it), at the closed form's peak within the
    // scatter of a 100 s H1 estimate (1 % here; mode 1's is 3 %).
    let peaks = j["peaks"].as_array().unwrap();
    assert_eq!(peaks.len(), 2, "{peaks:?}");
    let closed = j["closed_form_peaks"].as_array().unwrap();
    let (est, exact) = (&peaks[1], &closed[1]);
    let f = |v: &Value, k: &str| v[k].as_f64().unwrap();
    assert!((f(est, "frequency_hz") - MODE2_HZ).abs() < 0.2, "{est}");
    assert!(
        (f(est, "magnitude") / f(exact, "magnitude") - 1.0).abs() < 2e-2,
        "{est} vs {exact}"
    );
}

#[test]
fn sweep_on_the_beam_is_close_to_the_single_mode_bed() {
    let args = ["testbed", "sweep", "--force", "16.5e-3", "--rate", "0.1"];
    let single = run_json(&args);
    let mut beam_args = args.to_vec();
    beam_args.extend(["--model", "beam"]);
    let beam = run_json(&beam_args);
    assert_eq!(single["bed"]["model"], "single-mode");
    assert_eq!(single["bed"]["plant_modes"], 1);
    assert_eq!(beam["bed"]["model"], "beam");
    // The same controller (tuned on Table 1, which mode 1 of the beam reproduces).
    for key in ["g1", "alpha", "kappa", "omega_f"] {
        assert_eq!(single["bed"][key], beam["bed"][key], "{key}");
    }
    // The higher modes' flexibility changes the controlled envelope by well under 2 %,
    // and its peak frequency by under 0.1 Hz.
    let e = |j: &Value, k: &str| j[k].as_f64().unwrap();
    let (es, eb) = (e(&single, "envelope_max"), e(&beam, "envelope_max"));
    assert!((eb / es - 1.0).abs() < 0.02, "{eb} vs {es}");
    let (fs, fb) = (
        e(&single, "envelope_max_frequency_hz"),
        e(&beam, "envelope_max_frequency_hz"),
    );
    assert!((fb - fs).abs() < 0.1, "{fb} vs {fs}");
}

#[test]
fn beam_with_a_design_file_is_refused() {
    let out = Command::cargo_bin("nppf")
        .unwrap()
        .args([
            "testbed",
            "sine",
            "--model",
            "beam",
            "--config",
            "x.toml",
            "--force",
            "1e-3",
            "--frequency",
            "8",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--config") && err.contains("--model beam"),
        "{err}"
    );
}

#[test]
fn sine_on_the_beam_runs() {
    let j = run_json(&[
        "testbed",
        "sine",
        "--model",
        "beam",
        "--force",
        "4e-3",
        "--frequency",
        "8",
        "--duration",
        "10",
        "--settle",
        "5",
    ]);
    assert_eq!(j["bed"]["model"], "beam");
    assert_eq!(j["test"], "sine");
}
