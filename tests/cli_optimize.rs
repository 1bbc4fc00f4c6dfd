//! `nppf optimize`: the forcing-dependent beta is never worse than the fixed rules, it is
//! where the isola dies in beta (checked against `nppf loci`, an independent method), the
//! output says whether it is a minimum or the end of the range searched, and bad arguments
//! are refused with the program's own message before the search. `--objective from-rest`
//! gives another β at δ = 0.003, and both figures are printed for every β.

mod common;

#[test]
fn optimised_beta_is_no_worse_than_the_rules() {
    let v = common::json(&[
        "optimize",
        "--controller",
        "nppf",
        "--g",
        "0.05",
        "--delta",
        "0.003",
        "--harmonics",
        "3",
        "--json",
    ]);
    let f = |k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k} missing"));
    let range = v["beta_searched"].as_array().unwrap();
    assert!(f("beta") >= range[0].as_f64().unwrap() && f("beta") <= range[1].as_f64().unwrap());
    assert_eq!(v["at_bound"].as_bool(), Some(false));
    assert_eq!(v["at_range_end"].as_bool(), Some(false));
    assert!(f("omega_peak") > 0.6 && f("omega_peak") < 2.4);
    // The rules are those of eq. (37) and the closed-form root of (36).
    assert!((f("beta_series") - (0.1 - 9.0 / 16.0 * 0.0025)).abs() < 1e-12);
    // Eq. (37) leaves the isola at delta = 0.003 (max |y1| 23.6); the optimum removes it.
    assert!(
        f("peak_series") > 20.0 && f("peak") < 0.5 * f("peak_series"),
        "{v}"
    );
    // Both figures, the objective's being `peak`; the main branch's never above the worst.
    assert_eq!(v["objective"], "worst");
    assert_eq!(f("peak"), f("peak_worst"));
    assert_eq!(f("peak_series"), f("peak_series_worst"));
    assert_eq!(f("peak_exact"), f("peak_exact_worst"));
    for k in ["", "series_", "exact_"] {
        let (w, r) = (
            f(&format!("peak_{k}worst")),
            f(&format!("peak_{k}from_rest")),
        );
        assert!(r <= w && r > 5.0, "{k}: {r} vs {w}");
    }
    let out = common::nppf(&["optimize", "--controller", "lppf"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("--controller"));
}

/// At δ = 0.003 (H = 3) the main branch alone is best at a smaller β than the worst case:
/// there eq. (37)'s isola (above 20) is still there, while the main branch's peak is below
/// the worst-case optimum's. Each is no worse than the other at its own figure.
#[test]
fn the_from_rest_objective_gives_another_beta_at_delta_0_003() {
    let run = |objective: &str| {
        common::json(&[
            "optimize",
            "--objective",
            objective,
            "--harmonics",
            "3",
            "--json",
        ])
    };
    let (worst, rest) = (run("worst"), run("from-rest"));
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k} in {v}"));
    assert_eq!(f(&rest, "delta"), 0.003, "the default delta is frf's");
    assert_eq!(rest["objective"], "from-rest");
    assert_eq!(f(&rest, "peak"), f(&rest, "peak_from_rest"));
    assert_eq!(f(&rest, "peak_series"), f(&rest, "peak_series_from_rest"));
    assert!(f(&rest, "beta") < 0.9 * f(&worst, "beta"), "{rest} {worst}");
    assert!(f(&rest, "peak_worst") > 20.0 && f(&worst, "peak_worst") < 8.0);
    assert!(f(&worst, "peak_worst") <= f(&rest, "peak_worst"));
    assert!(f(&rest, "peak_from_rest") <= f(&worst, "peak_from_rest"));
    // The rules' figures do not depend on the objective.
    for k in ["peak_series_from_rest", "peak_exact_worst"] {
        assert!(
            (f(&rest, k) - f(&worst, k)).abs() < 1e-6 * f(&worst, k),
            "{k}"
        );
    }
}

/// At δ = 0.005 (H = 5) the optimal β is where the isola vanishes as β grows: the same β
/// as the isola's death on the fold locus continued in (Ω, β) by `nppf loci`.
#[test]
fn the_optimum_is_where_the_isola_dies_on_the_fold_locus() {
    let v = common::json(&["optimize", "--delta", "0.005", "--json"]);
    let beta = v["beta"].as_f64().unwrap();
    assert_eq!(v["at_bound"].as_bool(), Some(false), "{v}");
    let l = common::json(&[
        "loci",
        "--controller",
        "nppf",
        "--parameter",
        "beta",
        "--delta",
        "0.005",
        "--grid",
        "0.01:1",
        "--grid-points",
        "8",
        "--json",
    ]);
    let death = l["critical_points"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["kind"] == "isola_death")
        .and_then(|c| c["beta"].as_f64())
        .unwrap_or_else(|| panic!("no isola death in {l}"));
    assert!(
        (beta - death).abs() < 2e-3 * death,
        "optimize {beta} vs loci {death}"
    );
}

/// With the first resonance beyond the range (δ = 0.003 and Ω up to 0.9 only) the largest
/// response is at the range's end, and the output says so.
#[test]
fn a_peak_at_the_end_of_the_range_is_reported() {
    let v = common::json(&[
        "optimize",
        "--delta",
        "0.003",
        "--omega",
        "0.6:0.9",
        "--harmonics",
        "3",
        "--json",
    ]);
    assert_eq!(v["at_range_end"].as_bool(), Some(true), "{v}");
    assert_eq!(v["omega_peak"].as_f64(), Some(0.9), "{v}");
}

/// Negative values reach the program's own checks (not a parser error), and the checks of
/// `--delta-range` and `--deltas` come before the search: each refusal is immediate.
#[test]
fn bad_arguments_are_refused_before_the_search() {
    for (args, flag) in [
        (&["--delta", "-0.01"][..], "--delta: must be"),
        (&["--g", "-0.05"][..], "--g: must be"),
        (&["--zeta", "-0.01"][..], "--zeta: must be"),
        (&["--zeta", "1.5"][..], "--zeta: must be"),
        (&["--delta-range", "0.001"][..], "--delta-range"),
        (
            &["--delta-range", "0.001:0.005", "--deltas", "1"][..],
            "--deltas",
        ),
        (
            &["--deltas", "3"][..],
            "--deltas: has no effect without --delta-range",
        ),
        (&["--objective", "best"][..], "--objective"),
    ] {
        let t = std::time::Instant::now();
        let out = common::nppf(&[&["optimize"][..], args].concat());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && err.contains(flag),
            "{args:?}: {err}"
        );
        assert!(
            t.elapsed().as_secs_f64() < 1.0,
            "{args:?} refused after {:?}",
            t.elapsed()
        );
    }
}
