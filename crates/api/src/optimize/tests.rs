use super::*;
use crate::Silent;

#[test]
fn without_nonlinearity_every_beta_gives_the_linear_peak_of_eq_8() {
    // delta = 0: beta acts on nothing, the response is the linear LPPF's (eq. 8 with
    // zeta = 0), whose maximum a fine grid finds; the rules are eq. (37) and (36)'s root.
    let g: f64 = 0.05;
    let request = OptimizeRequest {
        delta: 0.0,
        zeta: 0.0,
        harmonics: 1,
        omega: "0.6:1.5".into(),
        ..Default::default()
    };
    let r = optimize(&request, &Silent).unwrap();
    let linear = nppf_ppf::tuning::lppf::Lppf {
        mu: 1.0,
        alpha: (3.0 * g / (4.0 * (2.0 - g))).sqrt(),
        g,
    };
    let grid_max = (0..=90_000)
        .map(|i| linear.modulus(0.6 + 0.9 * i as f64 / 90_000.0))
        .fold(0.0, f64::max);
    for peak in [r.best.peak, r.best.at_rules[0], r.best.at_rules[1]] {
        assert!((peak / grid_max - 1.0).abs() < 1e-3, "{peak} vs {grid_max}");
    }
    // Eq. (15): the fixed points' height bounds the peak from below.
    assert!(grid_max >= (2.0 / g).sqrt() * (1.0 - 1e-6));
    assert!((r.rules[0] - (2.0 * g - 9.0 / 16.0 * g * g)).abs() < 1e-15);
    let exact = g * (32.0 - g) * (16.0 + g) / (4.0 * (g * g + 2.0 * g + 64.0));
    assert!((r.rules[1] - exact).abs() < 1e-12);
    let j = r.to_json();
    assert_eq!(j["objective"], "worst");
    assert_eq!(j["beta_series"], r.rules[0]);
    assert!(j.get("robust").is_none());
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
}

#[test]
fn refusals_name_the_flag() {
    for (request, key) in [
        (
            OptimizeRequest {
                g: 1.5,
                ..Default::default()
            },
            "g",
        ),
        (
            OptimizeRequest {
                deltas: Some(3),
                ..Default::default()
            },
            "deltas",
        ),
        (
            OptimizeRequest {
                delta_range: Some("0:0.01".into()),
                deltas: Some(1000),
                ..Default::default()
            },
            "deltas",
        ),
        (
            OptimizeRequest {
                objective: "best".into(),
                ..Default::default()
            },
            "objective",
        ),
    ] {
        let e = optimize(&request, &Silent).unwrap_err();
        assert_eq!(e.key(), Some(key), "{e}");
    }
    let r: OptimizeRequest =
        serde_json::from_value(serde_json::json!({"omega": [0.6, 2.0], "delta_range": [0, 0.01]}))
            .unwrap();
    assert_eq!(r.omega, "0.6:2.0");
    assert_eq!(r.delta_range.as_deref(), Some("0.0:0.01"));
}

#[cfg(feature = "clap")]
#[test]
fn the_default_is_what_clap_parses_from_no_flags() {
    let parsed: OptimizeRequest = crate::clap_parse::request(&[]).unwrap();
    assert_eq!(
        format!("{parsed:?}"),
        format!("{:?}", OptimizeRequest::default())
    );
}
