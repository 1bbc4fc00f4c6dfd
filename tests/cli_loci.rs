//! `nppf loci`: the isola's birth and merge for the LPPF and NPPF (section 2.4).

mod common;

#[test]
fn lppf_isola_merges_between_0_003_and_0_005_and_the_nppf_later() {
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k}: {v}"));
    let l = common::json(&["loci", "--controller", "lppf", "--g", "0.05", "--json"]);
    let merge_l = f(&l, "isola_merge_delta");
    assert!(merge_l > 0.003 && merge_l < 0.005, "{merge_l}");
    assert!(f(&l, "isola_birth_delta") < merge_l);
    // Birth and merge are the located extrema of delta on the continued loci.
    let critical = l["critical_points"].as_array().unwrap();
    for (key, kind) in [
        ("isola_birth_delta", "isola_birth"),
        ("isola_merge_delta", "merge"),
    ] {
        assert!(
            critical
                .iter()
                .any(|c| c["kind"] == kind && f(c, "delta") == f(&l, key)),
            "{kind}"
        );
    }
    let locus = l["fold_locus"].as_array().unwrap();
    assert!(
        !locus.is_empty()
            && locus
                .iter()
                .all(|p| p["omega"].is_f64() && p["delta"].is_f64() && p["amplitude"].is_f64())
    );
    let n = common::json(&["loci", "--controller", "nppf", "--json"]);
    assert!(f(&n, "isola_merge_delta") > merge_l + 0.001);
    // Its continued Neimark-Sacker loci pass through the points that `nppf frf` locates at
    // δ = 0.008.
    let frf = common::json(&["frf", "--delta", "0.008", "--omega", "0.6:2.4", "--json"]);
    let ns = n["neimark_sacker_locus"].as_array().unwrap();
    let located: Vec<f64> = frf["bifurcations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|b| b["kind"] == "neimark_sacker")
        .map(|b| f(b, "omega"))
        .collect();
    assert!(!located.is_empty());
    for w in located {
        let hit = ns.windows(2).any(|s| {
            let (a, b) = (&s[0], &s[1]);
            a["curve"] == b["curve"]
                && (f(a, "delta") - 0.008) * (f(b, "delta") - 0.008) <= 0.0
                && (f(a, "omega") - w).abs().max((f(b, "omega") - w).abs()) < 5e-3
        });
        assert!(hit, "NS at {w} not on the continued loci");
    }
}

/// The relative gap of the two highest peaks of `nppf frf` at this delta.
fn gap(delta: f64) -> f64 {
    let v = common::json(&[
        "frf",
        "--omega",
        "0.6:2.4",
        "--delta",
        &delta.to_string(),
        "--json",
    ]);
    let mut p: Vec<f64> = v["peaks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["amplitude"].as_f64().unwrap())
        .collect();
    p.sort_by(|a, b| b.total_cmp(a));
    (p[0] - p[1]) / p[1]
}

#[test]
fn the_equal_peak_bandwidth_is_where_frf_sees_the_peaks_part() {
    let v = common::json(&["loci", "--controller", "nppf", "--json"]);
    let bw = v["equal_peak_bandwidth"].as_f64().expect("a bandwidth");
    assert!(gap(bw - 1e-4) <= 0.02, "below the bandwidth");
    assert!(gap(bw + 1e-4) > 0.02, "above the bandwidth");
}

#[test]
fn in_beta_the_isola_splits_off_where_frf_all_sees_it_detach() {
    // At δ = 0.008 the NPPF of eq. (37) has merged with its isola; raising β detaches it.
    let v = common::json(&[
        "loci",
        "--controller",
        "nppf",
        "--parameter",
        "beta",
        "--delta",
        "0.008",
        "--json",
    ]);
    assert_eq!(v["parameter"], "beta");
    let split = v["critical_points"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["kind"] == "split")
        .and_then(|c| c["beta"].as_f64())
        .expect("a split in beta");
    // Above eq. (37)'s β: at δ = 0.008 that β has the isola merged.
    let eq37 = 2.0 * 0.05 - 9.0 / 16.0 * 0.05f64.powi(2);
    assert!(
        v.get("beta").is_none(),
        "the parameter's own value is not a fixed one"
    );
    assert!(split > eq37 && split < 0.2, "{split}");
    // The polynomial isola search of `frf --all` on either side of it.
    let branches = |beta: f64| {
        common::json(&[
            "frf",
            "--delta",
            "0.008",
            "--beta",
            &beta.to_string(),
            "--omega",
            "0.6:2.4",
            "--all",
            "--json",
        ])["branches"]
            .as_array()
            .unwrap()
            .len()
    };
    assert_eq!(branches(split - 0.01), 1, "merged below the split");
    assert_eq!(branches(split + 0.01), 2, "detached above it");
}

/// examples/two_dof_duffing.toml with both cubic coefficients multiplied by `s`.
fn scaled_example(s: f64, dir: &std::path::Path) -> String {
    let text = std::fs::read_to_string("examples/two_dof_duffing.toml").unwrap();
    let scaled = text
        .replace("k = 0.5", &format!("k = {}", 0.5 * s))
        .replace("k = 0.2", &format!("k = {}", 0.2 * s));
    assert_ne!(scaled, text);
    let path = dir.join(format!("scaled-{s}.toml"));
    std::fs::write(&path, scaled).unwrap();
    path.to_str().unwrap().to_owned()
}

#[test]
fn a_system_file_has_its_loci_in_the_nonlinear_scale() {
    let v = common::json(&[
        "loci",
        "--system",
        "examples/two_dof_duffing.toml",
        "--json",
    ]);
    assert_eq!(v["parameter"], "scale");
    assert!(v["fold_locus"].as_array().unwrap().len() > 100);
    let cusp = v["critical_points"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["kind"] == "cusp")
        .expect("the second mode's cusp");
    let (s_c, w_c) = (
        cusp["scale"].as_f64().unwrap(),
        cusp["omega"].as_f64().unwrap(),
    );
    // The frequency responses of the file with its cubic springs scaled: a pair of folds
    // near the cusp's frequency just above it, none just below.
    let dir = std::env::temp_dir().join(format!("nppf-loci-system-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let folds_near = |s: f64| {
        let file = scaled_example(s, &dir);
        common::json(&["frf", "--system", &file, "--json"])["bifurcations"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|b| b["kind"] == "fold" && (b["omega"].as_f64().unwrap() - w_c).abs() < 0.05)
            .count()
    };
    assert_eq!(folds_near(s_c * 1.02), 2, "above the cusp");
    assert_eq!(folds_near(s_c * 0.98), 0, "below the cusp");
    std::fs::remove_dir_all(&dir).ok();
}
