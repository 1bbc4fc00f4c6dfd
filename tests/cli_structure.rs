//! `nppf modes --structure` and `nppf design --structure` against values computed here:
//! the 2 x 2 eigenproblem by hand, and the linear closed-loop receptance of the full
//! (unreduced) structure with the filter, by complex arithmetic on a fine grid.

mod common;

use num_complex::Complex64;
use serde_json::Value;

const CHAIN: &str = "mass = [[0.08, 0.0], [0.0, 0.013]]\n\
stiffness = [[520.0, -270.0], [-270.0, 270.0]]\n\
damping = [[0.052, -0.027], [-0.027, 0.027]]\n\
[actuator]\ndof = 0\nk3 = 2e8\n[controller]\ng1 = 39000\n[excitation]\nlevels = [1e-7]\n";

fn file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("nppf-cli-structure-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn modes_of_a_two_mass_chain_are_those_of_the_2x2_eigenproblem() {
    let p = file("chain_modes.toml", CHAIN);
    let v = common::json(&["modes", "--structure", p.to_str().unwrap(), "--json"]);
    let (ma, mb, k11, k12, k22): (f64, f64, f64, f64, f64) = (0.08, 0.013, 520.0, -270.0, 270.0);
    // det(K − λ M) = ma mb λ² − (k11 mb + k22 ma) λ + (k11 k22 − k12²) = 0.
    let (a, b, c) = (ma * mb, -(k11 * mb + k22 * ma), k11 * k22 - k12 * k12);
    let d = (b * b - 4.0 * a * c).sqrt();
    for (r, l) in [(-b - d) / (2.0 * a), (-b + d) / (2.0 * a)]
        .into_iter()
        .enumerate()
    {
        let f = v["natural_frequencies_hz"][r].as_f64().unwrap();
        assert!((f / (l.sqrt() / std::f64::consts::TAU) - 1.0).abs() < 1e-12);
        // Shape (1, s) with (k11 − λ ma) + k12 s = 0; modal mass at DOF 0: ma + mb s².
        let s = -(k11 - l * ma) / k12;
        let m = v["modal_mass"][r].as_f64().unwrap();
        assert!((m / (ma + mb * s * s) - 1.0).abs() < 1e-10, "{m}");
        let k = v["modal_stiffness"][r].as_f64().unwrap();
        assert!((k / (l * (ma + mb * s * s)) - 1.0).abs() < 1e-10);
    }
    // Σ 1/k_r is the static flexibility (K⁻¹)_00 = k22 / det K.
    let flex = v["static_flexibility_m_per_n"].as_f64().unwrap();
    assert!((flex / (k22 / c) - 1.0).abs() < 1e-12);
}

#[test]
fn modes_of_the_builtin_beam_reproduce_table_1_and_write_the_shapes() {
    let dir = std::env::temp_dir().join(format!("nppf-cli-modes-{}", std::process::id()));
    let v = common::json(&[
        "modes",
        "--structure",
        "builtin:testbed-beam",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!((v["modal_mass"][0].as_f64().unwrap() - 0.093).abs() < 1e-9);
    assert!((v["modal_stiffness"][0].as_f64().unwrap() - 270.27).abs() < 1e-7);
    assert!((v["natural_frequencies_hz"][0].as_f64().unwrap() - 8.58).abs() < 0.005);
    let csv = std::fs::read_to_string(dir.join("shapes.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    // Header, the clamp and 40 nodes; 80 modes after x.
    assert_eq!(lines.len(), 42);
    assert!(lines[0].starts_with("\"x_m\",\"mode_1\""));
    assert_eq!(lines[0].split(',').count(), 81);
    let last: Vec<f64> = lines[41].split(',').map(|x| x.parse().unwrap()).collect();
    assert!((last[0] - 0.45).abs() < 1e-12 && last[1] > 0.0);
    std::fs::remove_dir_all(&dir).ok();
}

/// The linear closed-loop receptance at DOF 0 of the full chain with LPPF filters
/// `(g1, ω_f, α)`: `(K − ω² M + iω C − Σ g1 b cᵀ / D(ω)) q = b`,
/// `D = ω_f² − ω² + 2iα ω_f ω`.
fn closed_loop_receptance(w: f64, filters: &[(f64, f64, f64)]) -> f64 {
    let m = [[0.08, 0.0], [0.0, 0.013]];
    let k = [[520.0, -270.0], [-270.0, 270.0]];
    let c = [[0.052, -0.027], [-0.027, 0.027]];
    let mut a = [[Complex64::new(0.0, 0.0); 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            a[i][j] = Complex64::new(k[i][j] - w * w * m[i][j], w * c[i][j]);
        }
    }
    for &(g1, wf, alpha) in filters {
        a[0][0] -= g1 / Complex64::new(wf * wf - w * w, 2.0 * alpha * wf * w);
    }
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    (a[1][1] / det).norm()
}

/// The largest receptance over `[0.5, 2.5] w1` on a fine grid.
fn grid_max(w1: f64, filters: &[(f64, f64, f64)]) -> f64 {
    (0..200_000)
        .map(|i| w1 * (0.5 + 2.0 * i as f64 / 200_000.0))
        .map(|w| closed_loop_receptance(w, filters))
        .fold(0.0, f64::max)
}

#[test]
fn design_on_a_structure_matches_the_full_linear_closed_loop() {
    // At 1e-7 N the cubic spring is negligible (its force 1e-8 of the linear one at the
    // peak; at 1e-5 N it already lowers the sharp uncontrolled peak by 2e-5): the LPPF
    // peak from rest is the linear closed loop's maximum over frequency.
    let p = file("chain_design.toml", CHAIN);
    let out =
        std::env::temp_dir().join(format!("nppf-cli-design-structure-{}", std::process::id()));
    let v: Value = common::json(&[
        "design",
        "--structure",
        p.to_str().unwrap(),
        "--mode",
        "1",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    let f = |x: &Value| x.as_f64().unwrap();
    let (wf, alpha) = (f(&v["lppf"]["omega_f_rad_s"]), f(&v["lppf"]["alpha"]));
    assert_eq!(f(&v["lppf"]["mu"]), 1.0);
    let w1 = f(&v["natural_frequency_hz"]) * std::f64::consts::TAU;
    assert!((wf / w1 - 1.0).abs() < 1e-12);
    for (key, filters) in [("none", vec![]), ("lppf", vec![(39000.0, wf, alpha)])] {
        let max = grid_max(w1, &filters);
        let got = f(&v["levels"][0][key]["max_receptance_m_per_n"]);
        assert!((got / max - 1.0).abs() < 1e-5, "{key}: {got} vs {max}");
    }
    assert_eq!(v["closed_loop_stable"], Value::Bool(true));
    assert_eq!(v["spillover"][0]["mode"], 2);
    assert!(v["single_mode"]["lppf"]["g"].is_number());
    for name in [
        "summary.json",
        "frf.csv",
        "frf_lppf.svg",
        "single_mode/frf_nppf.png",
    ] {
        assert!(out.join(name).exists(), "{name}");
    }
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn bad_structures_are_refused_with_the_key() {
    let p = file("chain_bad.toml", &CHAIN.replace("dof = 0", "dof = 5"));
    let out = common::nppf(&["modes", "--structure", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("actuator.dof: DOF 5 is out of range"), "{e}");
    let p = file("chain_ok.toml", CHAIN);
    let out = common::nppf(&["design", "--structure", p.to_str().unwrap(), "--mode", "3"]);
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("mode: must be from 1 to 2"), "{e}");
    let out = common::nppf(&["design", "--mode", "1"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn the_example_structure_files_run() {
    let root = env!("CARGO_MANIFEST_DIR");
    let beam = common::json(&[
        "modes",
        "--structure",
        &format!("{root}/examples/testbed_beam.toml"),
        "--json",
    ]);
    let builtin = common::json(&["modes", "--structure", "builtin:testbed-beam", "--json"]);
    // The example's rounded fit (6 digits) against the built-in one.
    for key in ["modal_mass", "modal_stiffness", "natural_frequencies_hz"] {
        let (a, b) = (
            beam[key][0].as_f64().unwrap(),
            builtin[key][0].as_f64().unwrap(),
        );
        assert!((a / b - 1.0).abs() < 1e-5, "{key}: {a} vs {b}");
    }
    let chain = common::json(&[
        "modes",
        "--structure",
        &format!("{root}/examples/two_mode_chain.toml"),
        "--json",
    ]);
    let f = &chain["natural_frequencies_hz"];
    let ratio = f[1].as_f64().unwrap() / f[0].as_f64().unwrap();
    assert!((ratio - 3.06).abs() < 0.01, "{ratio}");
}

#[test]
fn two_filters_designed_in_turn_match_the_full_linear_closed_loop() {
    // --mode 1,2: one filter per mode; mode 1's check has mode 2's filter in place. At
    // 1e-7 N the structure is linear: mode 1's LPPF peak from rest is the maximum of the
    // full chain's receptance with both filters.
    let p = file("chain_two.toml", CHAIN);
    let out = std::env::temp_dir().join(format!("nppf-cli-two-filters-{}", std::process::id()));
    let v: Value = common::json(&[
        "design",
        "--structure",
        p.to_str().unwrap(),
        "--mode",
        "1,2",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    let f = |x: &Value| x.as_f64().unwrap();
    let modes = v["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 2);
    let filter = |s: &Value| {
        (
            39000.0,
            f(&s["lppf"]["omega_f_rad_s"]),
            f(&s["lppf"]["alpha"]),
        )
    };
    let (one, two) = (&modes[0], &modes[1]);
    assert_eq!(one["other_filters"][0], 2);
    assert_eq!(two["other_filters"][0], 1);
    // Mode 2 was tuned with mode 1's filter in place: to the closed-loop pole, a little
    // off the open structure's frequency.
    let (f2, t2) = (
        f(&two["natural_frequency_hz"]),
        f(&two["tuning_frequency_hz"]),
    );
    assert!(t2 != f2 && (t2 / f2 - 1.0).abs() < 1e-2, "{t2} vs {f2}");
    let w1 = f(&one["natural_frequency_hz"]) * std::f64::consts::TAU;
    let max = grid_max(w1, &[filter(one), filter(two)]);
    let got = f(&one["levels"][0]["lppf"]["max_receptance_m_per_n"]);
    assert!((got / max - 1.0).abs() < 1e-5, "{got} vs {max}");
    // Without mode 2's filter the peak is 2 % lower (measured 0.02273 against 0.02321):
    // mode 2's filter acts on mode 1 too, which is why the check keeps every filter.
    let single = grid_max(w1, &[filter(one)]);
    eprintln!("mode 1 LPPF peak: both filters {max}, mode 1 filter alone {single}, design {got}");
    assert!((single / max - 1.0).abs() > 1e-2, "{single} vs {max}");
    assert_eq!(one["closed_loop_stable"], Value::Bool(true));
    assert!(out.join("mode_2/summary.json").exists() && out.join("summary.json").exists());
    std::fs::remove_dir_all(&out).ok();
}
