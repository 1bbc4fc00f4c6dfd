//! `nppf optimize`: the forcing-dependent beta is never worse than the fixed rules, and
//! the output says whether it is a minimum or the end of the range searched.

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
    assert!(f("peak") <= f("peak_series") && f("peak") <= f("peak_exact"));
    let range = v["beta_searched"].as_array().unwrap();
    assert!(f("beta") >= range[0].as_f64().unwrap() && f("beta") <= range[1].as_f64().unwrap());
    assert_eq!(v["at_bound"].as_bool(), Some(false));
    assert_eq!(v["at_range_end"].as_bool(), Some(false));
    assert!(f("omega_peak") > 0.6 && f("omega_peak") < 2.4);
    // The rules are those of eq. (37) and the closed-form root of (36).
    assert!((f("beta_series") - (0.1 - 9.0 / 16.0 * 0.0025)).abs() < 1e-12);
    let out = common::nppf(&["optimize", "--controller", "lppf"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("--controller"));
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
