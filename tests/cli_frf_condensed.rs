//! `nppf frf --system` with Matrix Market matrices and the condensed balance: the same
//! answers as `--solver full`, any DOF as output, and one-line errors naming the key, the
//! file and the line.

mod common;

use common::{json, nppf};
use serde_json::Value;

/// A fixed-free chain of `n` unit masses (ω₁ = 1) written as Matrix Market files with a
/// system file beside them; returns the system file's path.
fn rod(dir: &std::path::Path, n: usize, force: f64) -> String {
    let s = (std::f64::consts::PI / (2.0 * (2 * n + 1) as f64)).sin();
    let k = 1.0 / (4.0 * s * s);
    let mut stiff = String::from("%%MatrixMarket matrix coordinate real symmetric\n");
    stiff.push_str(&format!("{n} {n} {}\n", 2 * n - 1));
    for i in 0..n {
        stiff.push_str(&format!(
            "{} {} {:e}\n",
            i + 1,
            i + 1,
            if i == 0 { k } else { 2.0 * k }
        ));
        if i + 1 < n {
            stiff.push_str(&format!("{} {} {:e}\n", i + 2, i + 1, -k));
        }
    }
    let mut mass = format!("%%MatrixMarket matrix coordinate real general\n{n} {n} {n}\n");
    for i in 0..n {
        mass.push_str(&format!("{} {} 1\n", i + 1, i + 1));
    }
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("k.mtx"), stiff).unwrap();
    std::fs::write(dir.join("m.mtx"), mass).unwrap();
    let mut f = vec!["0.0".to_string(); n];
    f[0] = format!("{force:?}");
    let toml = format!(
        "mass = \"m.mtx\"\nstiffness = \"k.mtx\"\ndamping = {{ rayleigh = [0.02, 0.01] }}\n\
         force = [{}]\n\n[[cubic]]\ndof = 0\nk = 1.0\n",
        f.join(", ")
    );
    let path = dir.join("rod.toml");
    std::fs::write(&path, toml).unwrap();
    path.display().to_string()
}

fn peaks(v: &Value) -> Vec<(f64, f64)> {
    v["peaks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["omega"].as_f64().unwrap(),
                p["amplitude"].as_f64().unwrap(),
            )
        })
        .collect()
}

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("nppf-cli-condensed-{}-{name}", std::process::id()))
}

#[test]
fn condensed_and_full_agree_on_a_rod_from_matrix_market_files() {
    let dir = temp("rod");
    let file = rod(&dir, 6, 0.1);
    for dof in ["0", "4"] {
        let c = json(&["frf", "--system", &file, "--json", "--output-dof", dof]);
        assert_eq!(c["solver"], "condensed");
        let f = json(&[
            "frf",
            "--system",
            &file,
            "--json",
            "--solver",
            "full",
            "--output-dof",
            dof,
        ]);
        assert!(f.get("solver").is_none());
        let (pc, pf) = (peaks(&c), peaks(&f));
        assert_eq!(pc.len(), pf.len(), "DOF {dof}: {pc:?} {pf:?}");
        assert!(!pc.is_empty());
        for (a, b) in pc.iter().zip(&pf) {
            assert!(
                (a.0 - b.0).abs() < 1e-6 && ((a.1 - b.1) / b.1).abs() < 1e-6,
                "{a:?} {b:?}"
            );
        }
        // Stability on the Craig-Bampton model, with its error estimate.
        assert_eq!(c["stability_computed"], true);
        assert_eq!(c["stability_method"]["method"], "hill_craig_bampton");
        assert!(
            c["stability_method"]["exponent_error_estimate"]
                .as_f64()
                .unwrap()
                < 1e-3
        );
        let stable = |v: &Value| {
            v["branches"][0]["points"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|p| p["stable"] == false)
                .count()
        };
        assert_eq!(stable(&c) > 0, stable(&f) > 0);
    }
    // --plot draws the condensed response.
    let svg = dir.join("rod.svg");
    let out = nppf(&[
        "frf",
        "--system",
        &file,
        "--plot",
        &svg.display().to_string(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("<svg") && text.contains("max |q₀|"),
        "{}",
        &text[..200.min(text.len())]
    );
    let csv = nppf(&["frf", "--system", &file]);
    assert!(csv.status.success());
    let text = String::from_utf8(csv.stdout).unwrap();
    assert!(
        text.starts_with("\"branch\",\"omega\",\"stable\",\"max_q0\",\"max_q1\","),
        "{}",
        &text[..80]
    );
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn bad_matrix_market_files_name_the_key_the_file_and_the_line() {
    let dir = temp("bad");
    let file = rod(&dir, 4, 0.1);
    let err = |stiff: &str, toml_edit: Option<(&str, &str)>| {
        std::fs::write(dir.join("k.mtx"), stiff).unwrap();
        if let Some((a, b)) = toml_edit {
            let t = std::fs::read_to_string(&file).unwrap().replace(a, b);
            std::fs::write(dir.join("edited.toml"), t).unwrap();
        }
        let path = if toml_edit.is_some() {
            dir.join("edited.toml").display().to_string()
        } else {
            file.clone()
        };
        let out = nppf(&["frf", "--system", &path, "--solver", "condensed"]);
        assert!(!out.status.success());
        String::from_utf8(out.stderr).unwrap()
    };
    let h = "%%MatrixMarket matrix coordinate real symmetric\n4 4 4\n";
    let e = err(&format!("{h}1 1 1\n2 2 nan\n3 3 1\n4 4 1\n"), None);
    assert!(
        e.contains("stiffness: k.mtx: line 4: value `nan` is not finite"),
        "{e}"
    );
    let e = err(&format!("{h}1 1 1\n2 2 1\n3 3 1\n"), None);
    assert!(
        e.contains("stiffness: k.mtx: 3 entries, but the size line (line 2) declares 4"),
        "{e}"
    );
    let e = err(
        "%%MatrixMarket matrix coordinate real general\n3 3 1\n1 1 1\n",
        None,
    );
    assert!(
        e.contains("stiffness: the matrix is 3 x 3, but mass is 4 x 4"),
        "{e}"
    );
    let good = format!("{h}1 1 2\n2 2 2\n3 3 2\n4 4 2\n");
    let e = err(&good, Some(("\"m.mtx\"", "\"missing.mtx\"")));
    assert!(
        e.contains("mass: cannot read the Matrix Market file missing.mtx"),
        "{e}"
    );
    let e = err(
        &good,
        Some(("{ rayleigh = [0.02, 0.01] }", "{ rayleigh = [0.02] }")),
    );
    assert!(e.contains("damping.rayleigh: expected [a, b]"), "{e}");
    let e = err(
        &good,
        Some(("{ rayleigh = [0.02, 0.01] }", "{ modal = [0.01, 0.02] }")),
    );
    assert!(
        e.contains("damping.modal: modal: expected one damping ratio or one per mode (4), got 2"),
        "{e}"
    );
    // Modal damping with one ratio for every mode runs.
    std::fs::write(dir.join("k.mtx"), &good).unwrap();
    let t = std::fs::read_to_string(&file)
        .unwrap()
        .replace("{ rayleigh = [0.02, 0.01] }", "{ modal = 0.02 }");
    std::fs::write(dir.join("modal.toml"), t).unwrap();
    let v = json(&[
        "frf",
        "--system",
        &dir.join("modal.toml").display().to_string(),
        "--json",
        "--solver",
        "condensed",
    ]);
    assert_eq!(v["branches"][0]["complete"], true);
    std::fs::remove_dir_all(dir).ok();
}
