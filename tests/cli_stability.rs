//! `nppf frf --stability monodromy` against Hill's method on the paper's NPPF system (issue
//! 16): the same points, the same stability at every point away from a bifurcation, the same
//! bifurcations at the same frequencies; and the combinations it does not support refused.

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
    let hill = common::json(&FRF);
    let mut args = FRF.to_vec();
    args.extend(["--stability", "monodromy"]);
    let mono = common::json(&args);
    let points = |v: &serde_json::Value| v["branches"][0]["points"].as_array().unwrap().clone();
    let (ph, pm) = (points(&hill), points(&mono));
    assert_eq!(ph.len(), pm.len());
    let mut unstable = 0;
    for (a, b) in ph.iter().zip(&pm) {
        assert_eq!(a["omega"], b["omega"], "the continuation is the same");
        assert_eq!(a["stable"], b["stable"], "at Ω = {}", a["omega"]);
        unstable += usize::from(a["stable"] == false);
    }
    assert!(unstable > 0, "the test needs an unstable stretch");
    let bif = |v: &serde_json::Value| v["bifurcations"].as_array().unwrap().clone();
    let (bh, bm) = (bif(&hill), bif(&mono));
    assert!(!bh.is_empty());
    assert_eq!(bh.len(), bm.len(), "{bh:?} vs {bm:?}");
    for (a, b) in bh.iter().zip(&bm) {
        assert_eq!(a["kind"], b["kind"]);
        let (wa, wb) = (a["omega"].as_f64().unwrap(), b["omega"].as_f64().unwrap());
        assert!((wa - wb).abs() < 1e-6, "{wa} vs {wb}");
    }
}

#[test]
fn monodromy_is_refused_where_hill_s_method_is_used() {
    let mut args = FRF.to_vec();
    args.extend(["--stability", "monodromy", "--all"]);
    let out = common::nppf(&args);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--stability monodromy"), "{err}");
}
