//! Branch points and branch switching on issue 22's 20-DOF chain (unit masses and
//! springs fixed at one end, Rayleigh 0.01 M + 0.01 K, 0.1 cos Ωt and a cubic 0.5 at the
//! free end): its symmetric response loses stability on about 0.0565-0.0625 (at H = 9;
//! 0.0575-0.0645 at H = 5) to a response with even harmonics, which is what time
//! integration from rest settles on.

mod common;

use common::json;
use serde_json::Value;

/// The chain's system file (dense matrices), in a folder of its own.
fn chain(name: &str) -> String {
    let n = 20;
    let matrix = |entry: &dyn Fn(usize, usize) -> f64| {
        let rows: Vec<String> = (0..n)
            .map(|i| {
                let r: Vec<String> = (0..n).map(|j| format!("{:?}", entry(i, j))).collect();
                format!("[{}]", r.join(", "))
            })
            .collect();
        rows.join(", ")
    };
    let stiffness = matrix(&|i, j| match i.abs_diff(j) {
        0 if i + 1 == n => 1.0,
        0 => 2.0,
        1 => -1.0,
        _ => 0.0,
    });
    let mass = matrix(&|i, j| if i == j { 1.0 } else { 0.0 });
    let mut force = vec!["0.0"; n];
    force[n - 1] = "0.1";
    let dir = std::env::temp_dir().join(format!("nppf-branch-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("chain.toml");
    std::fs::write(
        &path,
        format!(
            "mass = [{}]\nstiffness = [{}]\ndamping = {{ rayleigh = [0.01, 0.01] }}\n\
             force = [{}]\n\n[[cubic]]\ndof = {}\nk = 0.5\n\n[analysis]\nharmonics = 5\n\
             output_dof = {}\n",
            mass,
            stiffness,
            force.join(", "),
            n - 1,
            n - 1
        ),
    )
    .unwrap();
    path.to_string_lossy().into_owned()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

/// `|a − b| ≤ tolerance · |b|`.
fn close(a: f64, b: f64, tolerance: f64) {
    assert!((a - b).abs() <= tolerance * b.abs(), "{a} against {b}");
}

/// The amplitude of `branch` at Ω (linear between its points; the first crossing).
fn amplitude_at(branch: &Value, omega: f64) -> f64 {
    let points = branch["points"].as_array().unwrap();
    for w in points.windows(2) {
        let (a, b) = (f(&w[0]["omega"]), f(&w[1]["omega"]));
        if (a - omega) * (b - omega) <= 0.0 && a != b {
            let t = (omega - a) / (b - a);
            return f(&w[0]["amplitude"]) * (1.0 - t) + f(&w[1]["amplitude"]) * t;
        }
    }
    panic!("the branch does not reach Omega = {omega}");
}

/// The branch points of branch 0 and the crossing branches of `out`.
fn branch_points(out: &Value) -> Vec<f64> {
    (out["bifurcations"].as_array().unwrap().iter())
        .filter(|b| b["kind"] == "branch_point" && b["branch"] == 0)
        .map(|b| f(&b["omega"]))
        .collect()
}

fn crossing(out: &Value) -> Vec<&Value> {
    (out["branches"].as_array().unwrap().iter())
        .filter(|b| b["kind"] == "crossing")
        .collect()
}

#[test]
fn the_chains_branch_points_and_its_asymmetric_response_are_reported() {
    let file = chain("condensed");
    // Time integration from rest (independent of the balance): at 0.055, before the
    // branch point, the symmetric response; at 0.061, inside, another one, larger.
    let rest = |omega: &str| {
        let out = json(&["simulate", "--system", &file, "--omega", omega, "--json"]);
        assert_eq!(out["classification"], "periodic");
        f(&out["max_amplitude"])
    };
    let (before, inside) = (rest("0.055"), rest("0.061"));
    // H = 9: the balance within 0.1 % of time integration (H = 5 is 1.3 % off at 0.055).
    let out = json(&[
        "frf",
        "--system",
        &file,
        "--omega",
        "0.05:0.07",
        "--harmonics",
        "9",
        "--json",
    ]);
    assert_eq!(out["solver"], "condensed");
    let bps = branch_points(&out);
    assert_eq!(bps.len(), 2, "{}", out["bifurcations"]);
    assert!(bps[0] > 0.056 && bps[0] < 0.057, "{bps:?}");
    assert!(bps[1] > 0.062 && bps[1] < 0.063, "{bps:?}");
    let main = &out["branches"][0];
    // The main branch is the symmetric response, unstable between its branch points.
    close(amplitude_at(main, 0.055), before, 2e-3);
    for p in main["points"].as_array().unwrap() {
        let w = f(&p["omega"]);
        if w > bps[0] + 1e-4 && w < bps[1] - 1e-4 {
            assert_eq!(p["stable"], false, "{p}");
        }
    }
    let main_inside = amplitude_at(main, 0.061);
    assert!(main_inside < 0.96 * inside, "{main_inside} {inside}");
    // One crossing branch, from the first branch point to the second, stable, and the
    // response from rest at 0.061 on it.
    let crossing = crossing(&out);
    assert_eq!(crossing.len(), 1);
    let c = crossing[0];
    assert_eq!(c["crosses"]["branch"], 0);
    close(f(&c["crosses"]["omega"]), bps[0], 1e-12);
    assert!(
        c["termination"].as_str().unwrap().starts_with("joined"),
        "{c}"
    );
    assert_eq!(c["complete"], true);
    close(amplitude_at(c, 0.061), inside, 3e-3);
    let points = c["points"].as_array().unwrap();
    assert!(points.iter().skip(1).all(|p| p["stable"] == true), "{c}");
    // The largest response is on the reported branches.
    assert!(f(&out["maximum"]["amplitude"]) >= inside * 0.999);
}

#[test]
fn the_full_balance_finds_the_same_branch_points() {
    let file = chain("full");
    let full = json(&[
        "frf",
        "--system",
        &file,
        "--omega",
        "0.056:0.066",
        "--solver",
        "full",
        "--json",
    ]);
    let condensed = json(&["frf", "--system", &file, "--omega", "0.056:0.066", "--json"]);
    let (a, b) = (branch_points(&full), branch_points(&condensed));
    assert_eq!(a.len(), 2, "{}", full["bifurcations"]);
    assert_eq!(b.len(), 2, "{}", condensed["bifurcations"]);
    for (x, y) in a.iter().zip(&b) {
        close(*x, *y, 1e-6);
    }
    let (cf, cc) = (crossing(&full), crossing(&condensed));
    assert_eq!(cf.len(), 1);
    close(amplitude_at(cf[0], 0.061), amplitude_at(cc[0], 0.061), 1e-4);
}
