//! `nppf simulate` from the command line: the quasi-periodic response of Figure 5(c), and
//! stepped sweeps whose jumps fall where `nppf frf` (harmonic balance) puts the folds.

mod common;

use common::{json, nppf};
use serde_json::Value;

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

#[test]
fn figure_5c_is_quasi_periodic_and_its_neighbour_periodic() {
    let dir = std::env::temp_dir().join(format!("nppf-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("qp.csv");
    let qp = json(&[
        "simulate",
        "--delta",
        "0.008",
        "--omega",
        "1.16",
        "--json",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(qp["classification"], "quasi_periodic");
    let freqs: Vec<f64> = qp["frequencies"]
        .as_array()
        .unwrap()
        .iter()
        .map(f)
        .collect();
    // The forcing line and at least one line that is no multiple of Omega / k.
    assert!(freqs.iter().any(|w| (w - 1.16).abs() < 1e-3));
    assert!(freqs
        .iter()
        .any(|w| (1..=8)
            .all(|k| ((w * k as f64 / 1.16) - (w * k as f64 / 1.16).round()).abs() > 0.05)));
    for key in ["omega", "max_amplitude", "amplitude_h1"] {
        assert!(qp[key].is_f64(), "{key}");
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().next().unwrap(), "time,y1,y2");
    assert!(text.lines().count() > 1000);
    std::fs::remove_dir_all(&dir).ok();

    let periodic = json(&["simulate", "--delta", "0.008", "--omega", "0.9", "--json"]);
    assert_eq!(periodic["classification"], "periodic");
}

#[test]
fn a_quasi_periodic_response_is_not_called_unsettled() {
    // Figure 5(c)'s torus never settles to a fixed point of the section; it must not be
    // reported as a transient to lengthen.
    let out = nppf(&["simulate", "--delta", "0.008", "--omega", "1.16"]);
    assert!(out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stdout.contains("quasi_periodic (on its attractor"),
        "{stdout}"
    );
    assert!(!stderr.contains("warning"), "{stderr}");
    // Recorded at once from rest, the section still drifts: that is warned.
    let out = nppf(&[
        "simulate",
        "--delta",
        "0.008",
        "--omega",
        "1.16",
        "--max-transient",
        "0",
    ]);
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("still drifting"), "{stderr}");
}

/// Frequencies between which the response amplitude jumps by more than half its value.
fn jumps(sweep: &Value) -> Vec<(f64, f64)> {
    let pts: Vec<(f64, f64)> = sweep
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (f(&s["omega"]), f(&s["max_amplitude"])))
        .collect();
    pts.windows(2)
        .filter(|w| (w[1].1 - w[0].1).abs() > 0.5 * w[0].1.min(w[1].1))
        .map(|w| (w[0].0, w[1].0))
        .collect()
}

#[test]
fn stepped_sweeps_jump_at_the_harmonic_balance_folds() {
    // NPPF at g = 0.05, delta = 0.003 with beta = 4 beta_opt (eq. 37; Figure 4a): a pair of
    // folds.
    let frf = json(&["frf", "--beta-ratio", "4", "--json"]);
    let folds: Vec<f64> = frf["bifurcations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|b| b["kind"] == "fold")
        .map(|b| f(&b["omega"]))
        .collect();
    assert_eq!(folds.len(), 2);
    let (lo, hi) = (folds[0].min(folds[1]), folds[0].max(folds[1]));
    let step = 0.002;
    let up = jumps(&json(&[
        "simulate",
        "--beta-ratio",
        "4",
        "--sweep",
        "up",
        "--omega",
        "1.0:1.1",
        "--step",
        "0.002",
        "--json",
    ]));
    let down = jumps(&json(&[
        "simulate",
        "--beta-ratio",
        "4",
        "--sweep",
        "down",
        "--omega",
        "1.0:1.1",
        "--step",
        "0.002",
        "--json",
    ]));
    assert_eq!(up.len(), 1, "{up:?}");
    assert_eq!(down.len(), 1, "{down:?}");
    // The up-sweep falls off the upper fold, the down-sweep jumps up at the lower one.
    assert!(
        up[0].0 <= hi + 1e-9 && hi <= up[0].1 + 1e-9 && up[0].1 - up[0].0 <= step + 1e-9,
        "{up:?} vs {hi}"
    );
    assert!(
        down[0].1 <= lo + 1e-9 && lo <= down[0].0 + 1e-9,
        "{down:?} vs {lo}"
    );
}

#[test]
fn slow_continuous_sweep_envelope_reaches_the_harmonic_balance_peak() {
    // The linear LPPF loop with 1 % primary damping: harmonic balance gives the exact peak;
    // a slow sweep's envelope must approach it (its lag is first order in the rate).
    let frf = json(&["frf", "--controller", "lppf", "--delta", "0", "--json"]);
    let (peak, at) = frf["peaks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (f(&p["amplitude"]), f(&p["omega"])))
        .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
    let v = json(&[
        "simulate",
        "--controller",
        "lppf",
        "--delta",
        "0",
        "--rate",
        "0.00002",
        "--omega",
        "0.8:1.3",
        "--json",
    ]);
    let (env, env_at) = (f(&v["envelope_max"]), f(&v["envelope_max_omega"]));
    assert!((env - peak).abs() < 1e-3 * peak, "sweep {env} vs HB {peak}");
    assert!(
        (env_at - at).abs() < 2e-3,
        "sweep at {env_at} vs HB at {at}"
    );
    assert!(v["samples"].as_u64().unwrap() > 100_000);
}

#[test]
fn bad_simulate_input_is_refused() {
    for args in [
        vec!["simulate"],
        vec!["simulate", "--omega", "1:2"],
        vec!["simulate", "--omega", "-1"],
        vec!["simulate", "--omega", "x"],
        vec!["simulate", "--rate", "0", "--omega", "0.5:1"],
        vec!["simulate", "--sweep", "up", "--omega", "1:1"],
    ] {
        let out = nppf(&args);
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.contains("--omega") || err.contains("--rate"),
            "{args:?}: {err}"
        );
    }
}

/// Runs `nppf ARGS`, which must be refused with exit code 2 and one line on stderr that
/// starts with `error: FLAG` and contains each of `needles`.
fn refused(args: &[&str], flag: &str, needles: &[&str]) {
    let out = nppf(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    assert!(
        err.starts_with(&format!("error: {flag}")),
        "{args:?}: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err} lacks {n}");
    }
    assert!(!err.contains("NaN") && !err.contains("t_end"), "{err}");
    // Numbers short: no run of more than eight digits.
    assert!(
        !err.as_bytes()
            .windows(9)
            .any(|w| w.iter().all(u8::is_ascii_digit)),
        "{err}"
    );
    assert!(out.stdout.is_empty());
}

#[test]
fn meaningless_or_unbounded_simulations_are_refused_with_the_range() {
    // The PPF system's frequency scale sqrt(|M^-1 K|_inf) = sqrt(1 + g + ...) about 1.41;
    // --omega within 1e3 of it either way.
    for w in ["1e308", "1e-308", "1e-4", "3000"] {
        refused(
            &["simulate", "--omega", w],
            "--omega",
            &["must be from", "to 1414"],
        );
    }
    refused(
        &["simulate", "--sweep", "up", "--omega", "1e-9:1.1"],
        "--omega",
        &["must be from"],
    );
    refused(
        &[
            "simulate", "--sweep", "up", "--omega", "1.0:1.1", "--step", "1e308",
        ],
        "--step",
        &["at most the range's width 0.1"],
    );
    refused(
        &[
            "simulate", "--sweep", "up", "--omega", "1.0:1.1", "--step", "1e-6",
        ],
        "--step",
        &["frequencies", "integration steps", "use --step"],
    );
    refused(
        &["simulate", "--omega", "1.2", "--max-transient", "100000000"],
        "--max-transient",
        &["integration steps", "use --max-transient"],
    );
    // A sweep at 1e-9 over 0.1 lasts 1e8 time units (about 1.6e7 cycles): refused for its
    // length, naming --rate and the bound, not "diverged".
    refused(
        &["simulate", "--rate", "1e-9", "--omega", "1.0:1.1"],
        "--rate",
        &["lasts", "more than the limit", "use --rate"],
    );
    refused(
        &["simulate", "--rate", "10", "--omega", "1.0:1.1"],
        "--rate",
        &["at least 10 periods"],
    );
    refused(
        &["simulate", "--omega", "1.2", "--periods", "3"],
        "--periods",
        &["16"],
    );
    refused(
        &[
            "simulate", "--omega", "1.2", "--out", "x.csv", "--plot", "x.csv",
        ],
        "--plot",
        &["same file as --out"],
    );
}

#[test]
fn a_slow_continuous_sweep_within_the_bound_runs() {
    // dOmega/dt = 2e-5 over 1.0:1.01 lasts 500 time units: well within the bound; the
    // default step limit of the integrator is not what stops a long sweep any more.
    let v = common::json(&[
        "simulate", "--rate", "2e-5", "--omega", "1.0:1.01", "--json",
    ]);
    assert!(v["envelope_max"].as_f64().unwrap().is_finite());
}
