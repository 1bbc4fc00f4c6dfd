//! `nppf frf --all` on a system file: the general isola search (deflated Newton) reports
//! the LPPF isola, written out as a TOML file, as a further branch, matching the PPF
//! system's own polynomial search.

mod common;

use common::json;
use serde_json::Value;

/// The LPPF-controlled Duffing oscillator of `--controller lppf --delta 0.003` (g = 0.05,
/// μ = 1, α from eq. (14): 2α = 0.27735, ζ = 1 %) as a general system file (its
/// feedback coupling makes the stiffness non-symmetric).
const LPPF: &str = "\
allow_non_symmetric = true
mass = [[1.0, 0.0], [0.0, 1.0]]
damping = [[0.02, 0.0], [0.0, 0.2773500981126146]]
stiffness = [[1.0, -0.05], [-1.0, 1.0]]
force = [1.0, 0.0]

[[cubic]]
dof = 0
k = 0.003

[analysis]
omega = [0.6, 2.4]
";

/// (min Ω, max Ω, termination) of each branch.
fn extents(v: &Value) -> Vec<(f64, f64, bool, String)> {
    v["branches"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| {
            let om: Vec<f64> = b["points"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| p["omega"].as_f64().unwrap())
                .collect();
            (
                om.iter().copied().fold(f64::INFINITY, f64::min),
                om.iter().copied().fold(0.0, f64::max),
                b["isola"].as_bool().unwrap(),
                b["termination"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

#[test]
fn all_on_a_system_file_reports_the_isola_as_a_branch() {
    let dir = std::env::temp_dir().join(format!("nppf-frf-all-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("lppf.toml");
    std::fs::write(&file, LPPF).unwrap();
    let general = json(&["frf", "--system", file.to_str().unwrap(), "--all", "--json"]);
    let ppf = json(&[
        "frf",
        "--controller",
        "lppf",
        "--delta",
        "0.003",
        "--omega",
        "0.6:2.4",
        "--all",
        "--json",
    ]);
    let (g, p) = (extents(&general), extents(&ppf));
    assert_eq!(g.len(), 2, "{g:?}");
    assert_eq!(p.len(), 2, "{p:?}");
    assert!(!g[0].2 && g[0].3 == "completed");
    assert!(g[1].2 && g[1].3.starts_with("closed"), "{:?}", g[1]);
    // The same isola as the polynomial search (its extent against the one-term balance:
    // crates/engine/tests/deflation.rs).
    assert!((g[1].0 - p[1].0).abs() < 1e-3 && (g[1].1 - p[1].1).abs() < 1e-3);
    assert_eq!(general["branches"][1]["kind"], "isola");
    // Its folds are reported on branch 1, and the largest response is on it.
    let isola_folds = general["bifurcations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|b| b["branch"] == 1 && b["kind"] == "fold")
        .count();
    assert_eq!(isola_folds, 2);
    let max = general["maximum"]["amplitude"].as_f64().unwrap();
    assert!(max > 24.0 && max < 26.0, "{max}");

    // Without --all the file gives the main branch alone.
    let main_only = json(&["frf", "--system", file.to_str().unwrap(), "--json"]);
    assert_eq!(main_only["branches"].as_array().unwrap().len(), 1);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_help_names_both_search_methods() {
    let out = common::nppf(&["frf", "--help"]);
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(help.contains("one-term balance") && help.contains("deflated Newton"));
}
