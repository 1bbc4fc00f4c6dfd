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

/// The number of isolas `nppf frf --all` finds by deflated Newton (H = 5, independent of
/// the one-term polynomial and of the loci) for the NPPF (g = 0.05, μ = 1, α from eq. 14,
/// ζ = 1 %) at this δ and β, written out as a system file, over Ω = 1.6 to 1.85 (its
/// stiffness is circulatory, the feedback -g y2 in the first row: hence the opt-in).
fn isolas_by_deflation(delta: f64, beta: f64, dir: &std::path::Path) -> usize {
    let file = dir.join(format!("nppf-{beta}.toml"));
    std::fs::write(
        &file,
        format!(
            "allow_non_symmetric = true\n\
             mass = [[1.0, 0.0], [0.0, 1.0]]\n\
             damping = [[0.02, 0.0], [0.0, 0.2773500981126146]]\n\
             stiffness = [[1.0, -0.05], [-1.0, 1.0]]\n\
             force = [1.0, 0.0]\n\
             [[cubic]]\ndof = 0\nk = {delta}\n\
             [[cubic]]\ndof = 1\nk = {}\n\
             [analysis]\nomega = [1.6, 1.85]\n",
            delta * beta
        ),
    )
    .unwrap();
    common::json(&["frf", "--system", file.to_str().unwrap(), "--all", "--json"])["branches"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|b| b["kind"] == "isola")
        .count()
}

#[test]
fn in_beta_the_default_grid_reaches_the_isola_s_death() {
    // At δ = 0.005 the isola splits off the main branch as β grows and dies near β = 0.63,
    // beyond the default grid's end (0.4), which is widened until the isola is gone.
    let args = [
        "loci",
        "--controller",
        "nppf",
        "--parameter",
        "beta",
        "--delta",
        "0.005",
    ];
    let out = common::nppf(&[&args[..], &["--json"]].concat());
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("widened"));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let death = v["isola_death_beta"].as_f64().expect("a death in beta");
    let split = v["isola_split_beta"].as_f64().expect("a split in beta");
    assert!(v["isola_birth_beta"].is_null() && v["isola_merge_beta"].is_null());
    assert_eq!(v["isola_at_grid_end"], false);
    assert!(v["grid"][1].as_f64().unwrap() > death);
    assert!(
        split < death && death > 0.4 && death < 1.0,
        "{split}, {death}"
    );
    assert!(v["critical_points"]
        .as_array()
        .unwrap()
        .iter()
        .any(|c| c["kind"] == "isola_death" && c["beta"].as_f64() == Some(death)));
    // Deflated Newton, a second method: the isola on one side, not on the other (the
    // polynomial search of `frf --all` on 0.6:2.4 loses it earlier, between β = 0.55 and
    // 0.6).
    let dir = std::env::temp_dir().join(format!("nppf-loci-death-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    assert_eq!(
        isolas_by_deflation(0.005, 0.97 * death, &dir),
        1,
        "below the death"
    );
    assert_eq!(
        isolas_by_deflation(0.005, 1.03 * death, &dir),
        0,
        "above the death"
    );
    std::fs::remove_dir_all(&dir).ok();
    // A grid given on the command line is kept, and the isola's end said to lie beyond.
    let out = common::nppf(&[&args[..], &["--grid", "0.01:0.4", "--json"]].concat());
    assert!(String::from_utf8_lossy(&out.stderr).contains("lies beyond"));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["isola_at_grid_end"], true);
    assert!(v["isola_death_beta"].is_null());
    assert_eq!(v["grid"][1].as_f64(), Some(0.4));
}

#[test]
fn the_text_names_the_controller_and_the_help_only_its_own_flags() {
    let out = common::nppf(&["loci", "--controller", "nppf", "--grid-points", "4"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.starts_with("NPPF, g = 0.05"), "{text}");
    let help = String::from_utf8_lossy(&common::nppf(&["loci", "--help"]).stdout).to_string();
    assert!(
        !help.contains("--mu") && !help.contains("--alpha"),
        "{help}"
    );
    // The defaults that differ from `frf`'s say why.
    assert!(help.contains("section 2.4") && help.contains("0.6:1.5"));
}
