//! `nppf optimize`: the forcing-dependent beta is never worse than the fixed rules.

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
    assert!(f("peak") <= f("peak_series") + 1e-12 && f("peak") <= f("peak_exact") + 1e-12);
    let range = v["beta_searched"].as_array().unwrap();
    assert!(f("beta") >= range[0].as_f64().unwrap() && f("beta") <= range[1].as_f64().unwrap());
    // The rules are those of eq. (37) and the closed-form root of (36).
    assert!((f("beta_series") - (0.1 - 9.0 / 16.0 * 0.0025)).abs() < 1e-12);
    let out = common::nppf(&["optimize", "--controller", "lppf"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("--controller"));
}
