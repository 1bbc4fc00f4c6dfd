//! `nppf` from the command line: the JSON keys of `tune` (also at tiny gains), and
//! one-line errors without panics on bad input.

mod common;

use common::{json, nppf};
use serde_json::Value;

const NORMALISED_KEYS: [&str; 12] = [
    "g",
    "mu_opt",
    "alpha_1",
    "alpha_2",
    "alpha_opt",
    "fixed_points",
    "peak_bound",
    "g_max",
    "beta_opt_series",
    "beta_opt_exact",
    "minimax",
    "fixed_point_peak",
];

fn check_normalised(n: &Value) {
    for key in NORMALISED_KEYS {
        assert!(!n[key].is_null(), "normalised.{key} missing");
    }
    for key in ["mu", "alpha", "peak"] {
        assert!(n["minimax"][key].is_f64(), "minimax.{key} missing");
    }
    assert_eq!(n["fixed_points"].as_array().unwrap().len(), 2);
    let g = n["g"].as_f64().unwrap();
    let alpha_opt = (3.0 * g / (4.0 * (2.0 - g))).sqrt();
    assert!((n["alpha_opt"].as_f64().unwrap() - alpha_opt).abs() < 1e-12);
    assert!((n["peak_bound"].as_f64().unwrap() - (2.0 / g).sqrt()).abs() < 1e-12);
    let minimax = n["minimax"]["peak"].as_f64().unwrap();
    assert!(minimax <= n["fixed_point_peak"].as_f64().unwrap());
}

#[test]
fn tune_json_for_the_test_bed_has_every_key() {
    let v = json(&["tune", "--json"]);
    check_normalised(&v["normalised"]);
    let d = &v["dimensional"];
    for key in ["omega_1", "omega_f", "alpha", "kappa_series", "kappa_exact"] {
        assert!(d[key].is_f64(), "dimensional.{key} missing");
    }
    assert!((d["omega_1"].as_f64().unwrap() - (270.27f64 / 0.093).sqrt()).abs() < 1e-9);
    let levels = v["excitation_levels"].as_array().unwrap();
    assert_eq!(levels.len(), 7);
    for l in levels {
        let (f, delta) = (l["force"].as_f64().unwrap(), l["delta"].as_f64().unwrap());
        assert!((delta - 2e8 * f * f / 270.27f64.powi(3)).abs() < 1e-15);
    }
    assert_eq!(v["table1_printed"]["alpha_opt"].as_f64(), Some(0.1391));
}

#[test]
fn tune_json_with_a_gain_alone_has_null_dimensional_parts() {
    let v = json(&["tune", "--g", "0.5", "--json"]);
    check_normalised(&v["normalised"]);
    assert_eq!(v["normalised"]["g"].as_f64(), Some(0.5));
    for key in ["dimensional", "excitation_levels", "table1_printed"] {
        assert!(
            v.get(key).is_some_and(Value::is_null),
            "{key} should be null"
        );
    }
}

#[test]
fn tune_table_shows_table1_beside_the_computed_values() {
    let out = nppf(&["tune"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("Table 1") && text.contains("0.1391") && text.contains("1.82830e15"));
    // kappa with its unit: eq. (3) gives u_a the unit of x s^2, so kappa u_a^3 is in m.
    assert!(text.contains("kappa (1/(m^2 s^6))"), "{text}");
}

#[test]
fn too_large_a_gain_names_the_largest_allowed() {
    // g = g1 / (k_t omega_1^2) < 1 with omega_1^2 = k_t / m1: g1 < k_t^2 / m1.
    let limit = 270.27f64.powi(2) / 0.093;
    let path = write_config("big-gain.toml", &CONFIG.replace("g1 = 39000", "g1 = 3.9e6"));
    let out = nppf(&["tune", "--config", &path]);
    let err = String::from_utf8_lossy(&out.stderr);
    let shown: f64 = err
        .split("below k_t omega_1^2 = ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no limit in {err}"));
    assert!((shown / limit - 1.0).abs() < 1e-6, "{shown} vs {limit}");
}

fn write_config(name: &str, text: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::write(&path, text).unwrap();
    path.to_string_lossy().into_owned()
}

const CONFIG: &str = "[plant]\nm1 = 0.093\nk_t = 270.27\nk3 = 2e8\n\n[controller]\ng1 = 39000\n\n[excitation]\nlevels = [0.004]\n";

#[test]
fn tune_reads_a_config_file() {
    let path = write_config("good.toml", CONFIG);
    let v = json(&["tune", "--config", &path, "--json"]);
    check_normalised(&v["normalised"]);
    assert_eq!(v["excitation_levels"].as_array().unwrap().len(), 1);
    assert!(v["table1_printed"].is_null());
}

/// Runs `nppf args`, expects failure with one line on stderr containing `needle`.
fn fails_with(args: &[&str], needle: &str) {
    let out = nppf(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: not one line: {err}"
    );
    assert!(
        err.contains(needle),
        "{args:?}: {err} does not mention {needle}"
    );
    assert!(out.stdout.is_empty());
}

#[test]
fn tune_works_at_tiny_gains() {
    for g in ["1e-6", "1e-13", "1e-20"] {
        let v = json(&["tune", "--g", g, "--json"]);
        let n = &v["normalised"];
        check_normalised(n);
        let g: f64 = g.parse().unwrap();
        // beta -> 2 g as g -> 0 (the root of eq. 36 is 2 g - 9/256 g^3 + ...).
        let beta = n["beta_opt_exact"].as_f64().unwrap();
        assert!((beta / g - 2.0).abs() < 1e-9, "g {g}: {beta}");
        // The minimax peak tends to eq. (15), sqrt(2/g), as the fixed-point design does.
        let peak = n["minimax"]["peak"].as_f64().unwrap();
        assert!(
            (peak / (2.0 / g).sqrt() - 1.0).abs() < 1e-5,
            "g {g}: {peak}"
        );
    }
}

#[test]
fn bad_gains_are_one_line_errors() {
    for g in ["1.5", "1", "0", "-0.2", "NaN", "inf"] {
        fails_with(&["tune", "--g", g, "--json"], "g: must be");
    }
    fails_with(&["tune", "--g", "strong"], "--g");
}

#[test]
fn bad_config_files_are_one_line_errors() {
    let cases = [
        ("malformed.toml", "[plant\nm1 = 1\n", "line 1"),
        (
            "unknown.toml",
            &CONFIG.replace("k3 = 2e8", "k3 = 2e8\nk4 = 1"),
            "k4",
        ),
        (
            "mass.toml",
            &CONFIG.replace("m1 = 0.093", "m1 = 0"),
            "plant.m1",
        ),
        (
            "nan.toml",
            &CONFIG.replace("k_t = 270.27", "k_t = nan"),
            "plant.k_t",
        ),
        (
            "gain.toml",
            &CONFIG.replace("g1 = 39000", "g1 = 3.9e6"),
            "controller.g1",
        ),
        ("missing.toml", &CONFIG.replace("k3 = 2e8\n", ""), "k3"),
    ];
    for (name, text, needle) in cases {
        let path = write_config(name, text);
        fails_with(&["tune", "--config", &path], needle);
    }
    fails_with(&["tune", "--config", "/nonexistent/nppf.toml"], "nppf.toml");
}

/// A negative count is refused as a value of its flag (it used to read as an unknown
/// argument `-1`), exit 2 (issue 22).
#[test]
fn a_negative_count_is_refused_naming_its_flag() {
    for (args, flag) in [
        (&["frf", "--harmonics", "-1"][..], "--harmonics"),
        (&["frf", "--output-dof", "-1"], "--output-dof"),
        (
            &["simulate", "--omega", "1", "--periods", "-3"],
            "--periods",
        ),
        (&["optimize", "--deltas", "-2"], "--deltas"),
        (&["loci", "--grid-points", "-1"], "--grid-points"),
        (
            &[
                "design",
                "--structure",
                "builtin:testbed-beam",
                "--mode",
                "-1",
            ],
            "--mode",
        ),
    ] {
        let out = nppf(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(flag) && !err.contains("unexpected argument"),
            "{args:?}: {err}"
        );
    }
}
