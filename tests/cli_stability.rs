//! `nppf frf`'s default stability (the monodromy matrix along the orbit) against
//! `--stability hill` on the paper's NPPF system (issue 16): the same points, the same
//! stability at every point away from a bifurcation, the same bifurcations at the same
//! frequencies, on the detached branches of `--all` too; and monodromy refused where the
//! system has no smooth variational equation.

mod common;

const FRF: [&str; 9] = [
    "frf",
    "--controller",
    "nppf",
    "--delta",
    "0.02",
    "--beta",
    "0.09859375",
    "--json",
    "--omega=0.6:1.5",
];

#[test]
fn monodromy_gives_hill_s_stability_and_bifurcations() {
    let mut args = FRF.to_vec();
    args.extend(["--stability", "hill"]);
    let hill = common::json(&args);
    let mono = common::json(&FRF);
    assert_eq!(same_stability(&hill, &mono), 1);
    assert_eq!(hill["branches"][0]["stability_method"], "hill");
    assert_eq!(mono["branches"][0]["stability_method"], "monodromy");
}

/// With `--all` at δ = 0.003 (the paper's NPPF, which has an isola): every branch agrees.
#[test]
fn the_detached_branches_agree_too() {
    let mut args = FRF.to_vec();
    args[4] = "0.003";
    args.push("--all");
    let mono = common::json(&args);
    args.extend(["--stability", "hill"]);
    let hill = common::json(&args);
    assert!(
        same_stability(&hill, &mono) >= 2,
        "the test needs a detached branch"
    );
}

/// Asserts that two `frf --json` outputs have the same branches and points, the same
/// stability at every point and the same bifurcations within 1e-6 in Ω; returns the number
/// of branches.
fn same_stability(hill: &serde_json::Value, mono: &serde_json::Value) -> usize {
    let branches = hill["branches"].as_array().unwrap();
    assert_eq!(branches.len(), mono["branches"].as_array().unwrap().len());
    let mut unstable = 0;
    for id in 0..branches.len() {
        let points =
            |v: &serde_json::Value| v["branches"][id]["points"].as_array().unwrap().clone();
        let (ph, pm) = (points(hill), points(mono));
        assert_eq!(ph.len(), pm.len());
        for (a, b) in ph.iter().zip(&pm) {
            assert_eq!(a["omega"], b["omega"], "the continuation is the same");
            assert_eq!(a["stable"], b["stable"], "at Ω = {}", a["omega"]);
            unstable += usize::from(a["stable"] == false);
        }
    }
    assert!(unstable > 0, "the test needs an unstable stretch");
    let bif = |v: &serde_json::Value| v["bifurcations"].as_array().unwrap().clone();
    let (bh, bm) = (bif(hill), bif(mono));
    assert!(!bh.is_empty());
    assert_eq!(bh.len(), bm.len(), "{bh:?} vs {bm:?}");
    for (a, b) in bh.iter().zip(&bm) {
        assert_eq!(a["kind"], b["kind"]);
        let (wa, wb) = (a["omega"].as_f64().unwrap(), b["omega"].as_f64().unwrap());
        assert!((wa - wb).abs() < 1e-6, "{wa} vs {wb}");
    }
    branches.len()
}

#[test]
fn monodromy_is_refused_with_a_hysteretic_element() {
    let out = common::nppf(&[
        "frf",
        "--system",
        "examples/friction_joint.toml",
        "--stability",
        "monodromy",
    ]);
    assert_ne!(out.status.code(), Some(0));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("hysteretic") && err.contains("Hill"), "{err}");
}
