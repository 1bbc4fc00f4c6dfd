//! `nppf frf` from the command line: JSON and CSV outputs for the PPF system and a general
//! system file, and one-line errors on bad input.

use assert_cmd::Command;
use serde_json::Value;

fn nppf(args: &[&str]) -> std::process::Output {
    Command::cargo_bin("nppf")
        .unwrap()
        .args(args)
        .output()
        .unwrap()
}

fn json(args: &[&str]) -> Value {
    let out = nppf(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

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
    let folds = json(&["frf", "--beta", "0.3944", "--json"]);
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
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "branch,omega,stable,max_q0,max_q1,h1_q0,h1_q1"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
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
    let cases: [(&[&str], &str); 8] = [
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
    ];
    for (args, needle) in cases {
        let out = nppf(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} should fail");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"));
    }
    std::fs::remove_dir_all(&dir).ok();
}
