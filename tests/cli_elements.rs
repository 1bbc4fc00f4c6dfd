//! `nppf frf` on system files with the new nonlinear elements: the branch against a closed
//! form (a sticking Jenkins element is a spring) and against direct time integration of the
//! same file, and one-line errors naming the key.

mod common;

use common::{json, nppf};
use nppf_engine::time::{steady_state, SteadyStateOptions};

fn points(v: &serde_json::Value) -> Vec<(f64, f64)> {
    v["branches"][0]["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["omega"].as_f64().unwrap(),
                p["amplitude_h1"].as_f64().unwrap(),
            )
        })
        .collect()
}

fn temp_file(name: &str, text: &str) -> String {
    let dir = std::env::temp_dir().join(format!("nppf-cli-elements-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_owned()
}

#[test]
fn a_slipping_friction_joint_matches_time_integration() {
    let file = "examples/friction_joint.toml";
    let v = json(&["frf", "--system", file, "--json"]);
    let p = points(&v);
    assert!(p.len() > 20);
    assert_eq!(p[0].0, 0.6);
    assert_eq!(p.last().unwrap().0, 1.8, "the branch is complete");
    // The same file integrated in time (DOP853, the slider as an extra state) at three of
    // the branch's frequencies: the first-harmonic amplitudes agree to the HB truncation at
    // H = 7 (about 1e-4 for this kinked law).
    let loaded = nppf::system_file::load(std::path::Path::new(file)).unwrap();
    for &(omega, h1) in [p[0], p[p.len() / 2], *p.last().unwrap()].iter() {
        let s = steady_state(
            &loaded.system,
            omega,
            &[0.0, 0.0],
            &SteadyStateOptions::default(),
        )
        .unwrap();
        let ti = s.amplitude_h1[0];
        assert!(
            (h1 - ti).abs() < 1e-3 * ti,
            "Omega {omega}: HB {h1} vs time {ti}"
        );
    }
}

#[test]
fn a_sticking_jenkins_element_is_a_spring() {
    // Force 0.05 over [0.5, 1.15]: the amplitude stays below mu N / k = 0.1, the slider never
    // moves, and the response is that of q'' + 0.02 q' + 2 q = 0.05 cos(Omega t).
    let text = std::fs::read_to_string("examples/friction_joint.toml")
        .unwrap()
        .replace("force = [0.3]", "force = [0.05]")
        .replace("omega = [0.6, 1.8]", "omega = [0.5, 1.15]");
    let file = temp_file("stick.toml", &text);
    let p = points(&json(&["frf", "--system", &file, "--json"]));
    assert_eq!(p.last().unwrap().0, 1.15);
    for (omega, h1) in p {
        let exact = 0.05 / ((2.0 - omega * omega).powi(2) + (0.02 * omega).powi(2)).sqrt();
        assert!(exact < 0.1);
        assert!(
            (h1 - exact).abs() < 1e-9 * exact,
            "Omega {omega}: {h1} vs {exact}"
        );
    }
}

#[test]
fn every_element_kind_runs_from_the_example_file() {
    let out = nppf(&["frf", "--system", "examples/stops_and_actuator.toml"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert!(rows.len() > 50);
    assert!(rows
        .last()
        .unwrap()
        .split(',')
        .nth(1)
        .unwrap()
        .starts_with("2.5"));
}

#[test]
fn a_bad_element_is_refused_naming_its_key() {
    let text = std::fs::read_to_string("examples/friction_joint.toml")
        .unwrap()
        .replace("limit = 0.1", "limit = -0.1");
    let file = temp_file("bad.toml", &text);
    let out = nppf(&["frf", "--system", &file]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("jenkins[0].limit: must be a finite, positive number, got -0.1"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn a_gap_fold_at_contact_is_placed_at_the_contact_not_on_the_linear_branch() {
    // x'' + 0.02 x' + x + 2 (|x| - 1)+ sign x = 0.1 cos Ωt: the linear response reaches the
    // gap, |x| = 1, where (1 - Ω²)² + (0.02 Ω)² = 0.1², Ω = 1.04775 on the upper side; the
    // hardening branch turns back there, at the contact corner, a fold the corrector
    // cannot converge onto. It was reported at the neighbouring point, Ω = 1.0513 with
    // |x| = 0.932 (on the linear branch); now at the turning point between the two.
    let path = temp_file(
        "gap_fold.toml",
        "mass = [[1.0]]\ndamping = [[0.02]]\nstiffness = [[1.0]]\nforce = [0.1]\n\n\
         [[gap]]\ndof = 0\nk = 2.0\ngap = 1.0\n",
    );
    let v = json(&["frf", "--system", &path, "--omega", "0.6:1.6", "--json"]);
    let mut omega: f64 = 1.05;
    for _ in 0..50 {
        let r = 1.0 - omega * omega;
        let f = r * r + (0.02 * omega).powi(2) - 0.01;
        let df = -4.0 * omega * r + 2.0 * 0.0004 * omega;
        omega -= f / df;
    }
    let contact = v["bifurcations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|b| b["kind"] == "fold")
        .min_by(|a, b| {
            let d = |x: &serde_json::Value| (x["omega"].as_f64().unwrap() - omega).abs();
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    let (w, a) = (
        contact["omega"].as_f64().unwrap(),
        contact["amplitude"].as_f64().unwrap(),
    );
    assert!((w - omega).abs() < 2e-3, "fold at {w}, contact at {omega}");
    assert!(
        (a - 1.0).abs() < 0.02,
        "amplitude {a} at the fold, the gap is 1"
    );
}
