//! `nppf frf` from the command line: JSON and CSV outputs for the PPF system and a general
//! system file, and one-line errors on bad input.

mod common;

use common::{json, nppf};
use serde_json::Value;

fn kinds(v: &Value, kind: &str) -> usize {
    v["bifurcations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|b| b["kind"] == kind)
        .count()
}

#[test]
fn json_has_branches_bifurcations_and_peaks() {
    let v = json(&["frf", "--json"]);
    let points = v["branches"][0]["points"].as_array().unwrap();
    assert!(points.len() > 20);
    for p in points {
        for key in ["omega", "amplitude", "amplitude_h1", "stable"] {
            assert!(!p[key].is_null(), "point.{key} missing");
        }
        assert!(p["amplitude"].as_f64().unwrap() >= p["amplitude_h1"].as_f64().unwrap() * 0.99);
    }
    // The default is the paper's Figure 4(b) NPPF: g = 0.05, δ = 0.003, β from eq. (37).
    let peaks = v["peaks"].as_array().unwrap();
    assert_eq!(peaks.len(), 2, "{peaks:?}");
    let (a, b) = (
        peaks[0]["amplitude"].as_f64().unwrap(),
        peaks[1]["amplitude"].as_f64().unwrap(),
    );
    assert!((a - b).abs() / a < 0.05);
    assert_eq!(v["bifurcations"].as_array().unwrap().len(), 0);

    let ns = json(&["frf", "--delta", "0.008", "--json"]);
    assert_eq!(kinds(&ns, "neimark_sacker"), 2);
    // Four times beta_opt of eq. (37) (Figure 4a).
    let folds = json(&["frf", "--beta-ratio", "4", "--json"]);
    assert_eq!(kinds(&folds, "fold"), 2);
    for b in folds["bifurcations"].as_array().unwrap() {
        assert!(b["omega"].as_f64().unwrap() > 0.6 && b["amplitude"].as_f64().unwrap() > 0.0);
    }
}

#[test]
fn csv_of_the_example_system_file() {
    let out = nppf(&[
        "frf",
        "--system",
        "examples/two_dof_duffing.toml",
        "--harmonics",
        "3",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Read by a strict CSV reader: the header is quoted, every field a number.
    let mut reader = csv::Reader::from_reader(&out.stdout[..]);
    assert_eq!(
        reader.headers().unwrap(),
        vec!["branch", "omega", "stable", "max_q0", "max_q1", "h1_q0", "h1_q1"]
    );
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("\"branch\",\"omega\","));
    let rows: Vec<Vec<f64>> = reader
        .records()
        .map(|r| r.unwrap().iter().map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 20);
    // The file's range [0.3, 2.5], start and end exactly.
    assert_eq!(rows[0][1], 0.3);
    assert_eq!(rows.last().unwrap()[1], 2.5);
    assert!(rows
        .iter()
        .all(|r| r.len() == 7 && (r[2] == 0.0 || r[2] == 1.0)));
    // Hardening springs: some points are unstable (between folds).
    assert!(rows.iter().any(|r| r[2] == 0.0));
}

#[test]
fn bad_input_gives_one_line_errors() {
    let dir = std::env::temp_dir().join(format!("nppf-frf-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "mass = [[1.0, 0.0], [0.0]]\ndamping = [[0.0]]\nstiffness = [[1.0]]\nforce = [1.0]\n",
    )
    .unwrap();
    let unknown = dir.join("unknown.toml");
    std::fs::write(
        &unknown,
        "mass = [[1.0]]\ndamping = [[0.0]]\nstiffness = [[1.0]]\nforce = [1.0]\nspring = 2\n",
    )
    .unwrap();
    let three = dir.join("three.toml");
    std::fs::write(
        &three,
        "mass = [[1.0]]\ndamping = [[0.1]]\nstiffness = [[1.0]]\nforce = [1.0]\n\n[analysis]\nomega = [0.5, 2, 3]\n",
    )
    .unwrap();
    let duplicate = dir.join("duplicate.toml");
    std::fs::write(
        &duplicate,
        "mass = [[1.0]]\ndamping = [[0.1]]\nstiffness = [[1.0]]\nforce = [1.0]\nmass = [[2.0]]\n",
    )
    .unwrap();
    let file = "examples/two_dof_duffing.toml";
    let cases: [(&[&str], &str); 23] = [
        (&["frf", "--omega", "1:1"], "--omega"),
        (&["frf", "--omega", "0.5"], "--omega"),
        (&["frf", "--g", "1.5"], "--g"),
        (&["frf", "--delta", "nan"], "--delta"),
        (&["frf", "--output-dof", "2"], "--output-dof"),
        (&["frf", "--system", "does-not-exist.toml"], "cannot read"),
        (&["frf", "--system", bad.to_str().unwrap()], "mass: row 1"),
        (
            &["frf", "--system", unknown.to_str().unwrap()],
            "unknown field",
        ),
        (
            &["frf", "--system", three.to_str().unwrap()],
            "analysis.omega: expected 2 values",
        ),
        // The duplicate key starts line 5.
        (
            &["frf", "--system", duplicate.to_str().unwrap()],
            "line 5, column 1",
        ),
        // The PPF flags have no meaning with a system file.
        (
            &["frf", "--system", file, "--g", "0.1"],
            "--g: has no effect with --system",
        ),
        (
            &[
                "frf",
                "--system",
                file,
                "--controller",
                "lppf",
                "--delta",
                "0",
            ],
            "--controller, --delta: have no effect with --system",
        ),
        (
            &["frf", "--system", file, "--beta-ratio", "2"],
            "--beta-ratio: has no effect",
        ),
        (
            &["simulate", "--system", file, "--zeta", "0", "--omega", "1"],
            "--zeta: has no effect",
        ),
        (
            &["frf", "--beta-ratio", "-1"],
            "--beta-ratio: must be non-negative",
        ),
        (
            &["frf", "--beta-ratio", "nan"],
            "--beta-ratio: must be a finite number",
        ),
        (
            &["frf", "--beta", "0.3", "--beta-ratio", "2"],
            "--beta-ratio",
        ),
        (
            &["frf", "--max-step", "1e-9"],
            "--max-step: must be from 1e-7",
        ),
        (&["frf", "--max-step", "2"], "--max-step"),
        (
            &["frf", "--harmonics", "0"],
            "--harmonics: must be from 1 to 64",
        ),
        (
            &["frf", "--harmonics", "65"],
            "--harmonics: must be from 1 to 64",
        ),
        (&["frf", "--g", "1e300"], "got 1.00000e300"),
        (&["frf", "--omega", "1e300:1e301"], "e300"),
    ];
    for (args, needle) in cases {
        let out = nppf(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} should fail");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"));
        // No number is written out in full: 1e300 is not 301 digits.
        let longest_digits = err
            .split(|c: char| !c.is_ascii_digit())
            .map(str::len)
            .max()
            .unwrap_or(0);
        assert!(longest_digits <= 16, "{args:?}: {err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Runs `nppf args`, expects success; returns stderr.
fn succeeds(args: &[&str]) -> String {
    let out = nppf(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{args:?}: {err}");
    err
}

#[test]
fn flags_the_controller_does_not_use_are_refused() {
    // Without a controller g, mu and alpha mean nothing: --g is refused (exit 2), named.
    let out = nppf(&[
        "frf",
        "--controller",
        "none",
        "--g",
        "5",
        "--omega",
        "0.5:0.6",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(
        err.trim(),
        "error: --g: has no effect with --controller none; drop it"
    );
    let v = json(&[
        "frf",
        "--controller",
        "none",
        "--omega",
        "0.5:0.6",
        "--json",
    ]);
    assert!(v["parameters"]["g"].is_null() && v["parameters"]["alpha"].is_null());
    assert_eq!(
        v["branches"][0]["points"][0]["amplitudes"]
            .as_array()
            .unwrap()
            .len(),
        1
    );
    // The LPPF has no beta.
    for (flags, named) in [
        (&["--beta", "0.3"][..], "--beta: has no effect"),
        (
            &["--beta-rule", "exact", "--beta-ratio", "2"][..],
            "--beta-rule, --beta-ratio: have no effect",
        ),
    ] {
        let args = [&["frf", "--controller", "lppf"][..], flags].concat();
        let out = nppf(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(
            err.starts_with(&format!("error: {named}")) && err.contains("with --controller lppf"),
            "{err}"
        );
    }
    // (0.5:0.6 is below the resonance: only the warning that it lies beyond the range.)
    let err = succeeds(&["frf", "--controller", "lppf", "--omega", "0.5:0.6"]);
    assert!(!err.contains("warning: --"), "{err}");
    let v = json(&[
        "frf",
        "--controller",
        "lppf",
        "--omega",
        "0.5:0.6",
        "--json",
    ]);
    assert_eq!(v["parameters"]["beta"].as_f64(), Some(0.0));
}

#[test]
fn beta_ratio_multiplies_the_rule() {
    let beta = |args: &[&str]| {
        let mut all = vec!["frf", "--omega", "0.5:0.6", "--json"];
        all.extend_from_slice(args);
        json(&all)["parameters"]["beta"].as_f64().unwrap()
    };
    let g: f64 = 0.05;
    // Eq. (37), and the root of eq. (36) in closed form (nppf::beta_opt_series docs).
    let series = 2.0 * g - 9.0 / 16.0 * g * g;
    let exact = g * (32.0 - g) * (16.0 + g) / (4.0 * (g * g + 2.0 * g + 64.0));
    assert!((beta(&[]) - series).abs() < 1e-15);
    assert!((beta(&["--beta-ratio", "4"]) - 4.0 * series).abs() < 1e-15);
    assert!((beta(&["--beta-ratio", "0.25", "--beta-rule", "exact"]) - exact / 4.0).abs() < 1e-14);
}

#[test]
fn maximum_reports_a_resonance_beyond_the_range() {
    // The detuned LPPF at delta = 0.005: its second resonance lies beyond Omega = 1.5, so the
    // largest response is at the range end, above every interior peak.
    let v = json(&["frf", "--controller", "lppf", "--delta", "0.005", "--json"]);
    let m = &v["maximum"];
    assert_eq!(m["at_range_end"], true);
    assert_eq!(m["omega"].as_f64().unwrap(), 1.5);
    let highest = v["peaks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["amplitude"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert!(m["amplitude"].as_f64().unwrap() > 2.0 * highest);
    // Said on stderr too, with a wider range to try ...
    let out = nppf(&["frf", "--controller", "lppf", "--delta", "0.005", "--json"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("resonance lies beyond the range") && err.contains("--omega 0.6:2.4"),
        "{err}"
    );
    // ... on which the resonance is inside: higher than the response at 1.5, and a peak.
    let wide = json(&[
        "frf",
        "--controller",
        "lppf",
        "--delta",
        "0.005",
        "--omega",
        "0.6:2.4",
        "--json",
    ]);
    let w = &wide["maximum"];
    assert_eq!(w["at_range_end"], false);
    assert!(w["omega"].as_f64().unwrap() > 1.5);
    assert!(w["amplitude"].as_f64().unwrap() > m["amplitude"].as_f64().unwrap());
    // The optimal NPPF's maximum is its higher peak, and no warning is given.
    let out = nppf(&["frf", "--json"]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("beyond the range"));
    let n: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(n["maximum"]["at_range_end"], false);
}

#[test]
fn all_finds_a_branch_that_leaves_the_range() {
    // The LPPF at delta = 0.008 on the default 0.6:1.5: the main branch climbs to the range's
    // end; the lower branch, stable from its fold at Omega = 1.184 to the range's end, with
    // the unstable branch above it, is found by --all as a detached branch, not an isola.
    let args = ["frf", "--controller", "lppf", "--delta", "0.008"];
    let v = json(&[&args[..], &["--all", "--json"]].concat());
    let branches = v["branches"].as_array().unwrap();
    assert_eq!(branches.len(), 2);
    assert_eq!(branches[0]["kind"], "main");
    let d = &branches[1];
    assert_eq!(d["kind"], "detached");
    assert_eq!(d["isola"], false);
    assert_eq!(d["complete"], true);
    assert!(d["termination"].as_str().unwrap().starts_with("open"));
    let fold = v["bifurcations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["branch"] == 1 && b["kind"] == "fold")
        .and_then(|b| b["omega"].as_f64())
        .expect("the fold on the detached branch");
    assert!((fold - 1.184).abs() < 1e-3, "{fold}");
    // On 0.6:2.4 the main branch turns back at its upper fold and runs along the same
    // branch: at the detached branch's frequencies it has a solution of the same amplitude
    // (to the interpolation between its points).
    let wide = json(&[&args[..], &["--omega", "0.6:2.4", "--json"]].concat());
    let wide_points: Vec<(f64, f64)> = wide["branches"][0]["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["omega"].as_f64().unwrap(),
                p["amplitude"].as_f64().unwrap(),
            )
        })
        .collect();
    let mut checked = 0;
    for p in d["points"].as_array().unwrap() {
        let (w, a) = (
            p["omega"].as_f64().unwrap(),
            p["amplitude"].as_f64().unwrap(),
        );
        if w < fold + 0.02 {
            continue;
        }
        let nearest = wide_points
            .windows(2)
            .filter(|s| (s[0].0 - w) * (s[1].0 - w) <= 0.0 && s[0].0 != s[1].0)
            .map(|s| {
                let f = (w - s[0].0) / (s[1].0 - s[0].0);
                (s[0].1 + f * (s[1].1 - s[0].1) - a).abs() / a
            })
            .fold(f64::INFINITY, f64::min);
        assert!(nearest < 0.02, "Omega = {w}, amplitude {a}: {nearest}");
        checked += 1;
    }
    assert!(checked > 20);
    // Without --all only the main branch.
    let main_only = json(&[&args[..], &["--json"]].concat());
    assert_eq!(main_only["branches"].as_array().unwrap().len(), 1);
}

#[test]
fn all_finds_the_lppf_isola() {
    // Section 2.4: at delta = 0.003 an isola coexists with the LPPF's main curve.
    let v = json(&[
        "frf",
        "--controller",
        "lppf",
        "--omega",
        "0.6:2.4",
        "--all",
        "--json",
    ]);
    let branches = v["branches"].as_array().unwrap();
    assert_eq!(branches.len(), 2);
    assert_eq!(branches[1]["isola"], true);
    assert_eq!(branches[1]["kind"], "isola");
    assert_eq!(branches[1]["complete"], true);
    let top = |b: &Value| {
        b["points"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["amplitude"].as_f64().unwrap())
            .fold(0.0, f64::max)
    };
    assert!(top(&branches[1]) > 2.0 * top(&branches[0]));
    assert!(v["bifurcations"]
        .as_array()
        .unwrap()
        .iter()
        .any(|b| b["branch"] == 1 && b["kind"] == "fold"));
    // On a system file --all searches by deflated Newton: tests/cli_frf_all.rs.
}

#[test]
fn the_truncation_estimate_is_the_error_of_the_maximum_and_is_warned_about() {
    // The Duffing oscillator at δ = 0.01 far up its backbone (Ω to 4). At H = 3 the
    // harmonics left out would carry 1.2e-3 of the response, warned about; the maximum
    // differs from H = 9's (a second, converged computation) by about that much, and at
    // H = 5 both fall to about 4e-5.
    let run = |h: &str| {
        let out = nppf(&[
            "frf",
            "--controller",
            "none",
            "--delta",
            "0.01",
            "--omega",
            "0.6:4",
            "--harmonics",
            h,
            "--json",
        ]);
        assert!(out.status.success());
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        let t = v["branches"][0]["truncation"].as_f64().unwrap();
        let max = v["maximum"]["amplitude"].as_f64().unwrap();
        (t, max, String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let (_, max9, err9) = run("9");
    for h in ["3", "5"] {
        let (t, max, err) = run(h);
        let error = ((max - max9) / max9).abs();
        assert!(
            error > t / 2.0 && error < 2.0 * t,
            "H = {h}: estimate {t}, error {error}"
        );
        assert_eq!(
            err.contains("harmonic truncation"),
            t > 1e-3,
            "H = {h}: {err}"
        );
    }
    assert!(run("3").2.contains(
        "warning: harmonic truncation: on branch 0 the harmonics above the 3 computed would carry about 0.00123811"
    ));
    assert!(!err9.contains("truncation"), "{err9}");
    // Below 3 harmonics there is nothing to extrapolate from: no estimate.
    let v = json(&["frf", "--harmonics", "2", "--json"]);
    assert!(v["branches"][0]["truncation"].is_null());
}
