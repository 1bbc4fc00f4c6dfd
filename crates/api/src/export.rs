//! `export`: the designed LPPF or NPPF (eq. 2-3, tuned by section 2 as the test bed
//! tunes it) as code for the rig: C99 (`nppf_controller.h`, `nppf_controller.c`), the
//! same design for `nppf-controller` (`nppf_controller.rs`) and `controller.json`
//! ([`nppf_controller::export`]).

use std::path::PathBuf;

use anyhow::bail;
use nppf_controller::export::{c_header, c_source, rust_source};
use nppf_controller::{Controller, Params};
use serde_json::{json, Value};

use crate::params::{BetaRule, ControllerArg};
use crate::progress::Progress;
use crate::testbed::BedRequest;
use crate::text::num;

/// The request of [`export()`]: the controller and its design, as `testbed` takes them.
#[derive(Debug, Clone, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(deny_unknown_fields, default)]
pub struct ExportRequest {
    /// The compensator to export: lppf or nppf.
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value = "nppf"))]
    pub controller: ControllerArg,
    /// TOML design file (plant, g1) instead of Table 1 (see `nppf tune`).
    #[cfg_attr(feature = "clap", arg(long, value_name = "FILE.toml"))]
    pub config: Option<PathBuf>,
    /// Feedback gain g1 (default: the design's, Table 1: 39000); the tuning is redone.
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub g1: Option<f64>,
    /// alpha = R * alpha_opt (eq. 14) [default: 1].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "R", allow_negative_numbers = true)
    )]
    pub alpha_ratio: Option<f64>,
    /// kappa = R * kappa_opt (eq. 4, 37) [default: 1]; NPPF only.
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "R", allow_negative_numbers = true)
    )]
    pub kappa_ratio: Option<f64>,
    /// Which beta_opt kappa_opt comes from [default: series]; NPPF only.
    #[cfg_attr(feature = "clap", arg(long, value_enum))]
    pub beta_rule: Option<BetaRule>,
    /// The loop rate the code runs at (Hz).
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "HZ",
            default_value_t = 10_000.0,
            allow_negative_numbers = true
        )
    )]
    pub sample_rate: f64,
}

impl Default for ExportRequest {
    fn default() -> Self {
        Self {
            controller: ControllerArg::Nppf,
            config: None,
            g1: None,
            alpha_ratio: None,
            kappa_ratio: None,
            beta_rule: None,
            sample_rate: 10_000.0,
        }
    }
}

/// What [`export()`] returns: the files to write (name, contents), the compensator they
/// implement and the warnings of the call.
pub struct ExportResult {
    pub files: Vec<(&'static str, String)>,
    pub controller: Controller,
    /// `controller.json`'s contents.
    pub json: Value,
    pub warnings: Vec<String>,
}

/// The compensator of `request` (tuned as `testbed` tunes it: eq. 11, 14 and 37 on the
/// design, or Table 1) discretised at the sample rate ([`nppf_controller::Controller`]),
/// and its code.
pub fn export(request: &ExportRequest, progress: &dyn Progress) -> crate::Result<ExportResult> {
    let (result, warnings) = crate::progress::run(progress, || {
        if request.controller == ControllerArg::None {
            bail!("--controller: none has nothing to export (lppf or nppf)");
        }
        let bed = BedRequest {
            controller: Some(request.controller),
            config: request.config.clone(),
            g1: request.g1,
            alpha_ratio: request.alpha_ratio,
            kappa_ratio: request.kappa_ratio,
            beta_rule: request.beta_rule,
            sample_rate: request.sample_rate,
            ..BedRequest::default()
        }
        .build()?;
        let params = bed.config().controller.params;
        let controller =
            Controller::new(params, request.sample_rate).map_err(|e| anyhow::anyhow!("{e}"))?;
        let (p, d, kd0) = controller.coefficients();
        let name = match request.controller {
            ControllerArg::Lppf => "lppf",
            _ => "nppf",
        };
        let json = json!({
            "controller": name,
            "sample_rate_hz": request.sample_rate,
            "g1_n_per_m": params.g1,
            "omega_f_rad_s": params.omega_f,
            "alpha": params.alpha,
            "kappa": params.kappa,
            "discrete": {
                "law": "z' = P z + d (e + e'), z = (u, u'), e = x - kappa u^3, F = g1 u",
                "p": p,
                "d": d,
                "kappa_d0": kd0,
            },
        });
        crate::json::ensure_finite([
            ("g1", params.g1),
            ("omega_f", params.omega_f),
            ("alpha", params.alpha),
            ("kappa", params.kappa),
        ])?;
        let text = serde_json::to_string_pretty(&json)? + "\n";
        Ok(ExportResult {
            files: vec![
                ("nppf_controller.h", c_header()),
                ("nppf_controller.c", c_source(&controller)),
                ("nppf_controller.rs", rust_source(&controller)),
                ("controller.json", text),
            ],
            controller,
            json,
            warnings: Vec::new(),
        })
    })?;
    Ok(ExportResult { warnings, ..result })
}

/// A controller read back from the `controller.json` that [`export()`] writes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExportedController {
    pub controller: ControllerArg,
    pub params: Params,
    pub sample_rate: f64,
}

/// Reads `controller.json` (as [`export()`] writes it): the parameters, checked as
/// [`Controller::new`] checks them, and its discrete coefficients checked against the
/// ones the parameters give (an edited parameter without its coefficients is refused).
pub fn read_controller_file(path: &std::path::Path) -> anyhow::Result<ExportedController> {
    let shown = path.display();
    let text = std::fs::read_to_string(path)
        .map_err(|e| anyhow::anyhow!("--controller-file: cannot read {shown}: {e}"))?;
    let json: Value = serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("--controller-file: {shown} is not JSON: {e}"))?;
    let number = |key: &str| {
        json[key].as_f64().ok_or_else(|| {
            anyhow::anyhow!("--controller-file: {shown}: {key}: a number is required")
        })
    };
    let controller = match json["controller"].as_str() {
        Some("lppf") => ControllerArg::Lppf,
        Some("nppf") => ControllerArg::Nppf,
        _ => bail!("--controller-file: {shown}: controller: must be \"lppf\" or \"nppf\""),
    };
    let params = Params {
        g1: number("g1_n_per_m")?,
        omega_f: number("omega_f_rad_s")?,
        alpha: number("alpha")?,
        kappa: number("kappa")?,
    };
    let sample_rate = number("sample_rate_hz")?;
    if controller == ControllerArg::Lppf && params.kappa != 0.0 {
        bail!(
            "--controller-file: {shown}: kappa: must be 0 for the lppf, got {}",
            num(params.kappa)
        );
    }
    let c = Controller::new(params, sample_rate)
        .map_err(|e| anyhow::anyhow!("--controller-file: {shown}: {e}"))?;
    let (p, d, kd0) = c.coefficients();
    let discrete = &json["discrete"];
    let written: Vec<f64> = ["p", "d"]
        .iter()
        .flat_map(|k| discrete[*k].as_array().into_iter().flatten())
        .filter_map(Value::as_f64)
        .chain(discrete["kappa_d0"].as_f64())
        .collect();
    let ours: Vec<f64> = p.iter().chain(&d).copied().chain([kd0]).collect();
    let same = written.len() == ours.len()
        && (written.iter().zip(&ours)).all(|(a, b)| (a - b).abs() <= 1e-12 * b.abs().max(1e-300));
    if !same {
        bail!(
            "--controller-file: {shown}: discrete: the coefficients do not match the parameters \
             (edited by hand? export the design again)"
        );
    }
    Ok(ExportedController {
        controller,
        params,
        sample_rate,
    })
}
