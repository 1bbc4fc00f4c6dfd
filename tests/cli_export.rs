//! `nppf export`: the exported C compiles with `cc -std=c99`, runs the same discrete law
//! as `nppf-controller` (10^6 samples, to 1e-12), and its linear response at 9 Hz is
//! `g1 G(j omega_a)` of the prewarped Tustin map (the closed form, to 1e-5).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::nppf;
use nppf_controller::{Controller, Params};
use serde_json::Value;

/// A C program that steps the exported controller on doubles read from stdin (native
/// byte order) and writes the forces to stdout.
const HARNESS: &str = r#"#include <stdio.h>
#include "nppf_controller.h"
int main(void)
{
    nppf_controller c;
    double x, f;
    nppf_controller_init(&c);
    while (fread(&x, sizeof x, 1, stdin) == 1) {
        f = nppf_controller_step(&c, x);
        if (fwrite(&f, sizeof f, 1, stdout) != 1) {
            return 1;
        }
    }
    return 0;
}
"#;

/// `nppf export ARGS --out DIR` into a fresh folder, compiled with the harness; returns
/// the folder and `controller.json`.
fn exported(name: &str, args: &[&str]) -> (PathBuf, Value) {
    let dir = std::env::temp_dir().join(format!("nppf-export-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.join("out");
    let mut all = vec!["export", "--out", out.to_str().unwrap()];
    all.extend_from_slice(args);
    let run = nppf(&all);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    std::fs::write(out.join("main.c"), HARNESS).unwrap();
    let cc = Command::new("cc")
        .current_dir(&out)
        .args([
            "-std=c99",
            "-pedantic",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-O2",
        ])
        .args(["-o", "harness", "main.c", "nppf_controller.c"])
        .output()
        .expect("cc runs");
    assert!(
        cc.status.success(),
        "{}",
        String::from_utf8_lossy(&cc.stderr)
    );
    let json = std::fs::read_to_string(out.join("controller.json")).unwrap();
    (out, serde_json::from_str(&json).unwrap())
}

/// The compiled controller's forces for the displacements `x`.
fn run_c(dir: &Path, x: &[f64]) -> Vec<f64> {
    use std::io::Write;
    let mut child = Command::new(dir.join("harness"))
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let bytes: Vec<u8> = x.iter().flat_map(|v| v.to_ne_bytes()).collect();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(&bytes).unwrap());
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    assert!(out.status.success());
    out.stdout
        .chunks_exact(8)
        .map(|b| f64::from_ne_bytes(b.try_into().unwrap()))
        .collect()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

fn params(json: &Value) -> Params {
    Params {
        g1: f(&json["g1_n_per_m"]),
        omega_f: f(&json["omega_f_rad_s"]),
        alpha: f(&json["alpha"]),
        kappa: f(&json["kappa"]),
    }
}

#[test]
fn the_exported_c_runs_the_controllers_law() {
    let (dir, json) = exported("nppf", &["--controller", "nppf"]);
    assert_eq!(json["controller"], "nppf");
    let fs = f(&json["sample_rate_hz"]);
    assert_eq!(fs, 10_000.0);
    // 10^6 samples: two sines through the resonance and a pseudo-random part (an LCG),
    // up to 2 mm, where the cubic changes the output by percents.
    let mut state = 12345u64;
    let x: Vec<f64> = (0..1_000_000)
        .map(|n| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let noise = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let t = n as f64 / fs;
            1e-3 * (std::f64::consts::TAU * 8.6 * t).sin()
                + 5e-4 * (std::f64::consts::TAU * 9.3 * t).sin()
                + 5e-4 * noise
        })
        .collect();
    let from_c = run_c(&dir, &x);
    let mut rust = Controller::new(params(&json), fs).unwrap();
    let from_rust: Vec<f64> = x.iter().map(|&v| rust.step(v)).collect();
    assert_eq!(from_c.len(), x.len());
    let scale = from_rust.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let worst = (from_c.iter().zip(&from_rust)).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(worst <= 1e-12 * scale, "{worst} of {scale}");
    // The cubic is at work: the LPPF of the same design differs by percents.
    let mut linear = Controller::new(
        Params {
            kappa: 0.0,
            ..params(&json)
        },
        fs,
    )
    .unwrap();
    let lin: Vec<f64> = x.iter().map(|&v| linear.step(v)).collect();
    let apart = (lin.iter().zip(&from_rust)).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(apart > 0.01 * scale, "{apart} of {scale}");
    // The Rust snippet names the same design.
    let snippet = std::fs::read_to_string(dir.join("nppf_controller.rs")).unwrap();
    assert!(
        snippet.contains(&format!("g1: {:e},", params(&json).g1)),
        "{snippet}"
    );
    assert!(
        snippet.contains("pub const SAMPLE_RATE_HZ: f64 = 1e4;"),
        "{snippet}"
    );
}

#[test]
fn the_exported_lppfs_response_at_9_hz_is_the_prewarped_tustin_map() {
    let (dir, json) = exported("lppf", &["--controller", "lppf", "--sample-rate", "5000"]);
    let (p, fs) = (params(&json), f(&json["sample_rate_hz"]));
    assert_eq!(p.kappa, 0.0);
    assert_eq!(fs, 5000.0);
    // 9 Hz for 7 s: the transient (rate alpha omega_f = 7.4 /s) dies below 1e-15 over
    // the first 5 s; the last second holds exactly 9 periods.
    let w = std::f64::consts::TAU * 9.0;
    let n = (7.0 * fs) as usize;
    let x: Vec<f64> = (0..n).map(|k| (w * k as f64 / fs).sin()).collect();
    let force = run_c(&dir, &x);
    let window = fs as usize;
    let dft = |s: &[f64]| {
        let (mut re, mut im) = (0.0, 0.0);
        for (k, v) in s[n - window..].iter().enumerate() {
            let phase = w * (n - window + k) as f64 / fs;
            re += v * phase.cos();
            im -= v * phase.sin();
        }
        (re, im)
    };
    let (xr, xi) = dft(&x);
    let (fr, fi) = dft(&force);
    let den = xr * xr + xi * xi;
    let measured = ((fr * xr + fi * xi) / den, (fi * xr - fr * xi) / den);
    // g1 G(j omega_a), G(s) = 1 / (s^2 + 2 alpha omega_f s + omega_f^2), at the warped
    // frequency omega_a = omega_f tan(omega T / 2) / tan(omega_f T / 2).
    let t = 1.0 / fs;
    let wa = p.omega_f * (w * t / 2.0).tan() / (p.omega_f * t / 2.0).tan();
    let (a, b) = (
        p.omega_f * p.omega_f - wa * wa,
        2.0 * p.alpha * p.omega_f * wa,
    );
    let expected = (p.g1 * a / (a * a + b * b), -p.g1 * b / (a * a + b * b));
    let error = ((measured.0 - expected.0).powi(2) + (measured.1 - expected.1).powi(2)).sqrt();
    let size = expected.0.hypot(expected.1);
    assert!(error <= 1e-5 * size, "{measured:?} against {expected:?}");
}

#[test]
fn export_refuses_what_it_cannot_write() {
    let dir = std::env::temp_dir().join(format!("nppf-export-refused-{}", std::process::id()));
    let x = dir.to_str().unwrap();
    let run = nppf(&[
        "export",
        "--out",
        "/nonexistent-dir/x",
        "--controller",
        "none",
    ]);
    assert_eq!(run.status.code(), Some(2), "{run:?}");
    let text = String::from_utf8_lossy(&run.stderr);
    assert!(
        text.contains("--controller: none has nothing to export"),
        "{text}"
    );
    let run = nppf(&["export", "--out", x, "--sample-rate", "50"]);
    assert!(!run.status.success());
    let text = String::from_utf8_lossy(&run.stderr);
    assert!(text.contains("--sample-rate"), "{text}");
    let run = nppf(&[
        "export",
        "--out",
        x,
        "--controller",
        "lppf",
        "--kappa-ratio",
        "2",
    ]);
    let text = String::from_utf8_lossy(&run.stderr);
    assert!(text.contains("--kappa-ratio"), "{text}");
    // Nothing written for a refused request.
    assert!(!dir.exists());
}

#[test]
fn the_test_bed_closed_with_the_exported_controller_is_the_designed_one() {
    // The exported NPPF read back by `testbed --controller-file` runs exactly the loop of
    // the controller `testbed` tunes itself (the same parameters, the same law).
    let dir = std::env::temp_dir().join(format!("nppf-export-bed-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.join("rig");
    let run = nppf(&["export", "--out", out.to_str().unwrap()]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let file = out.join("controller.json");
    let sine = [
        "testbed",
        "sine",
        "--force",
        "0.0165",
        "--frequency",
        "9.5",
        "--json",
    ];
    let tuned = common::json(&sine);
    let mut with_file = sine.to_vec();
    with_file.extend(["--controller-file", file.to_str().unwrap()]);
    let exported = common::json(&with_file);
    assert_eq!(tuned, exported);
    // A tuning flag beside the file is refused, and so is an edited file.
    let mut refused = with_file.clone();
    refused.extend(["--g1", "30000"]);
    let run = nppf(&refused);
    assert_eq!(run.status.code(), Some(2));
    let text = String::from_utf8_lossy(&run.stderr);
    assert!(
        text.contains("--g1") && text.contains("--controller-file"),
        "{text}"
    );
    let text = std::fs::read_to_string(&file).unwrap();
    let mut json: Value = serde_json::from_str(&text).unwrap();
    json["alpha"] = serde_json::json!(0.2);
    let edited = dir.join("edited.json");
    std::fs::write(&edited, json.to_string()).unwrap();
    let mut args = sine.to_vec();
    args.extend(["--controller-file", edited.to_str().unwrap()]);
    let run = nppf(&args);
    let text = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success() && text.contains("discrete"), "{text}");
}
