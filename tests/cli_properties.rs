//! The command line under random numeric flags (finite, extreme and non-finite values):
//! never a panic, never a non-finite number in an output; either exit 0 with finite output
//! or a refusal (exit 2) or failure (exit 1) in one line on stderr.

mod common;

use proptest::prelude::*;
use serde_json::Value;

/// A flag's value: ordinary, extreme or not a number.
fn value(typical: std::ops::Range<f64>) -> impl Strategy<Value = String> {
    prop_oneof![
        6 => typical.prop_map(|v| format!("{v}")),
        1 => prop::sample::select(vec![
            "0", "-0", "-1", "1e308", "-1e308", "1e-308", "5e-324", "NaN", "inf", "-inf", "1e400",
            "abc", "",
        ])
        .prop_map(String::from),
    ]
}

/// Every number in `v` (JSON has no NaN or infinity: serde_json writes them as `null`),
/// with the paths of the `null`s outside `nullable`.
fn nulls(v: &Value, path: &str, nullable: &[&str], out: &mut Vec<String>) {
    match v {
        Value::Null if !nullable.iter().any(|k| path.ends_with(k)) => out.push(path.into()),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| nulls(x, &format!("{path}[{i}]"), nullable, out)),
        Value::Object(o) => o
            .iter()
            .for_each(|(k, x)| nulls(x, &format!("{path}.{k}"), nullable, out)),
        _ => {}
    }
}

/// Runs `nppf args`: exit 0 with JSON free of unexpected nulls, or exit 1/2 with one line.
fn check(args: &[String], nullable: &[&str]) -> Result<(), TestCaseError> {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = common::nppf(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    match out.status.code() {
        Some(0) => {
            let v: Value = serde_json::from_slice(&out.stdout)
                .map_err(|e| TestCaseError::fail(format!("{args:?}: not JSON: {e}")))?;
            let mut found = Vec::new();
            nulls(&v, "", nullable, &mut found);
            prop_assert!(found.is_empty(), "{args:?}: non-finite values at {found:?}");
        }
        Some(1 | 2) => {
            let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("error")).collect();
            prop_assert_eq!(errors.len(), 1, "{:?}: {}", args, err);
            prop_assert!(!out.stdout.starts_with(b"{"), "{args:?}: JSON and an error");
        }
        code => prop_assert!(false, "{args:?}: exit {code:?}: {err}"),
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn tune(g in value(1e-6..0.99)) {
        check(
            &["tune".into(), "--json".into(), format!("--g={g}")],
            &["dimensional", "excitation_levels", "table1_printed"],
        )?;
    }

    #[test]
    fn frf(
        controller in prop::sample::select(vec!["none", "lppf", "nppf"]),
        g in value(0.001..0.5),
        delta in value(0.0..0.01),
        zeta in value(0.001..0.1),
        lo in value(0.5..1.0),
        width in 0.05..0.5f64,
        harmonics in 1..4usize,
    ) {
        let mut args = vec![
            "frf".into(), "--json".into(), format!("--controller={controller}"),
            format!("--delta={delta}"), format!("--zeta={zeta}"),
            format!("--harmonics={harmonics}"),
        ];
        if controller != "none" {
            args.push(format!("--g={g}"));
        }
        let hi = lo.parse::<f64>().map_or("2".to_string(), |l| format!("{}", l + width));
        args.push(format!("--omega={lo}:{hi}"));
        // Without a controller its parameters are null (not applicable), and below three
        // harmonics the truncation estimate.
        check(&args, &["parameters.g", "parameters.mu", "parameters.alpha", "parameters.beta", "truncation", "crosses"])?;
    }

    #[test]
    fn simulate(omega in value(0.5..1.5), delta in value(0.0..0.01)) {
        check(
            &[
                "simulate".into(), "--json".into(), "--controller=lppf".into(),
                format!("--omega={omega}"), format!("--delta={delta}"), "--periods=16".into(),
            ],
            &["subharmonic_order"],
        )?;
    }
}
