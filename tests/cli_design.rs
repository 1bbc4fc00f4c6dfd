//! `nppf design`, the main job, on the built-in test bed.

mod common;

use num_complex::Complex64;
use serde_json::Value;

#[test]
fn design_of_the_test_bed() {
    let dir = std::env::temp_dir().join(format!("nppf-design-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Table 1's plant and gain, with a vanishing level (0.1 mN, delta ~ 1e-7) first.
    let config = dir.join("bed.toml");
    std::fs::write(
        &config,
        "[plant]\nm1 = 0.093\nk_t = 270.27\nk3 = 2e8\nzeta = 0.01\n[controller]\ng1 = 39000\n\
         [excitation]\nlevels = [0.0001, 0.004, 0.008, 0.012, 0.0165, 0.020, 0.023, 0.027]\n",
    )
    .unwrap();
    let out = common::nppf(&[
        "design",
        "--json",
        "--config",
        config.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let f = |x: &Value| x.as_f64().unwrap();
    let levels = v["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 8);

    // At 0.1 mN the system is linear to 1e-6: the LPPF's maximum is that of eq. (7) with
    // the primary's 1 % damping, max over a fine grid (Table 1: k_t = 270.27 N/m).
    let (g, a, zeta, k_t) = (f(&v["lppf"]["g"]), f(&v["lppf"]["alpha"]), 0.01, 270.27);
    let linear_max = (1..20000)
        .map(|i| {
            let s = Complex64::new(0.0, 0.5 + 2.0 * i as f64 / 20000.0);
            let c = s * s + 2.0 * a * s + 1.0;
            (c / ((s * s + 2.0 * zeta * s + 1.0) * c - g)).norm() / k_t
        })
        .fold(0.0, f64::max);
    let lppf0 = f(&levels[0]["lppf"]["max_receptance_m_per_n"]);
    assert!(
        (lppf0 - linear_max).abs() < 1e-5 * linear_max,
        "{lppf0} vs {linear_max}"
    );

    // Both controllers reduce the peak at every level up to 16.5 mN, and the NPPF keeps
    // its peaks equal to a higher level than the LPPF (the paper's finding).
    for lv in &levels[..5] {
        assert!(
            f(&lv["lppf"]["peak_reduction_db"]) > 5.0 && f(&lv["nppf"]["peak_reduction_db"]) > 5.0
        );
    }
    let lppf = f(&v["lppf"]["largest_equal_peak_force_n"]);
    let nppf = f(&v["nppf"]["largest_equal_peak_force_n"]);
    assert!(nppf > lppf, "NPPF {nppf} vs LPPF {lppf}");
    assert!(f(&v["lppf"]["stability_margin"]) > 0.0);

    // The reductions are 20 log10 of amplitude ratios: at 0.1 mN against the linear
    // closed forms (no control peaks at 1 / (2 zeta sqrt(1 - zeta^2)) / k_t).
    let none_linear = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt()) / k_t;
    let db = f(&levels[0]["lppf"]["peak_reduction_db"]);
    let expected = 20.0 * (none_linear / linear_max).log10();
    assert!((db - expected).abs() < 1e-3, "{db} dB vs {expected} dB");

    // The worst case agrees with `frf --all` at every level: the largest of the main
    // branch (any point) and of the stable points of every other branch.
    for lv in levels {
        for c in ["lppf", "nppf"] {
            let e = &lv[c];
            let worst = f(&e["worst_receptance_m_per_n"]);
            assert!(worst >= f(&e["max_receptance_m_per_n"]));
            assert!(f(&e["worst_reduction_db"]) <= f(&e["peak_reduction_db"]) + 1e-12);
            let beta = if c == "nppf" { f(&e["beta"]) } else { 0.0 };
            let args = [
                "frf".to_string(),
                "--all".into(),
                "--json".into(),
                "--controller".into(),
                c.into(),
                format!("--g={}", f(&v["lppf"]["g"])),
                format!("--delta={}", f(&lv["delta"])),
                format!("--alpha={}", f(&v["lppf"]["alpha"])),
                "--mu=1".into(),
                "--zeta=0.01".into(),
                "--omega=0.5:2.5".into(),
            ];
            let mut args: Vec<&str> = args.iter().map(String::as_str).collect();
            let beta_arg = format!("--beta={beta}");
            if c == "nppf" {
                args.push(&beta_arg);
            }
            let r = common::json(&args);
            let mut frf_worst = 0.0f64;
            for b in r["branches"].as_array().unwrap() {
                let main = f(&b["id"]) == 0.0;
                for p in b["points"].as_array().unwrap() {
                    if main || p["stable"].as_bool().unwrap_or(false) {
                        frf_worst = frf_worst.max(f(&p["amplitude"]) / k_t);
                    }
                }
            }
            assert!(
                (worst - frf_worst).abs() < 2e-2 * worst && worst >= frf_worst * (1.0 - 1e-9),
                "{c} at {} N: design {worst} vs frf --all {frf_worst}",
                f(&lv["force_n"])
            );
        }
    }
    // At 16.5 mN the LPPF's response from rest is 0.029 m/N, but a stable isola reaches
    // about 0.09 m/N (issue 11): worst case, isolas and no equal peaks say so.
    let l16 = &levels[4]["lppf"];
    assert!(f(&l16["worst_receptance_m_per_n"]) > 2.5 * f(&l16["max_receptance_m_per_n"]));
    let iso = &l16["isolas"].as_array().unwrap()[0];
    assert!(iso["stable"].as_bool().unwrap());
    let range = iso["frequency_range_hz"].as_array().unwrap();
    let wf = f(&l16["worst_frequency_hz"]);
    assert!(f(&range[0]) <= wf && wf <= f(&range[1]));
    assert!(!l16["equal_peaks"].as_bool().unwrap());
    for file in [
        "frf_lppf.svg",
        "frf_nppf.png",
        "frf_none.png",
        "frf.csv",
        "summary.json",
    ] {
        let meta = std::fs::metadata(dir.join("out").join(file))
            .unwrap_or_else(|_| panic!("{file} missing"));
        assert!(meta.len() > 1000, "{file} is too small");
    }
    std::fs::remove_dir_all(&dir).ok();
}
