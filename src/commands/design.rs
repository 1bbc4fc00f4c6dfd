//! `nppf design`, the main job: for the built-in test bed (Table 1) or a design file, the
//! tuned LPPF and NPPF (eq. 11, 14, 37 and the exact minimax), their predicted frequency
//! responses at every excitation level by harmonic balance (section 2.4) beside the
//! uncontrolled Duffing oscillator, the peak reduction each controller gives, the largest
//! level at which each keeps its two peaks within 5 % of each other, and plots.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;
use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::{frequency_response, peaks, FrequencyResponse, FrfOptions, Peak};
use nppf_engine::hb::{max_abs, HbOptions};
use nppf_plot::{Figure, Line, CYCLE};
use nppf_ppf::config;
use nppf_ppf::model::{Normalised, Setup};
use nppf_ppf::system::{normalised_system, Control};
use nppf_ppf::tuning::design::Design;
use serde_json::{json, Value};

use crate::progress::Progress;

/// Arguments of `nppf design`.
#[derive(Args, Debug)]
pub struct DesignArgs {
    /// Design input (plant, actuator gain g1, excitation levels); default: Table 1.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Output folder for the plots, CSV and summary.json.
    #[arg(long, value_name = "DIR", default_value = "design")]
    pub out: PathBuf,
    /// Normalised frequency range MIN:MAX of the predicted responses.
    #[arg(
        long,
        value_name = "MIN:MAX",
        default_value = "0.5:2.5",
        allow_hyphen_values = true
    )]
    pub omega: String,
    /// Print summary.json on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Two peaks count as equal within this relative difference.
const EQUAL_PEAKS: f64 = 0.05;

/// One predicted response: the controller, the level and the numbers drawn from it.
struct Prediction {
    control: Control,
    force: f64,
    delta: f64,
    response: FrequencyResponse,
    peaks: Vec<Peak>,
    /// Largest `|y1|` over the range (a peak, or a range end when the resonance lies
    /// beyond it) and its Ω.
    max: (f64, f64),
}

impl Prediction {
    fn equal_peaks(&self) -> bool {
        equal_peaks(
            &self.peaks.iter().map(|p| p.amplitude).collect::<Vec<_>>(),
            self.max.1,
        )
    }
}

/// The design's criterion: the two highest interior peaks within [`EQUAL_PEAKS`] of each
/// other, and no larger response anywhere in the range (`max`, range ends included).
pub fn equal_peaks(peaks: &[f64], max: f64) -> bool {
    let mut v = peaks.to_vec();
    v.sort_by(|a, b| b.total_cmp(a));
    v.len() >= 2 && (v[0] - v[1]) / v[1] <= EQUAL_PEAKS && max <= v[0] * (1.0 + 1e-9)
}

/// Harmonics of every prediction (the paper's 5).
const HARMONICS: usize = 5;

/// `max |y1|` of a coefficient vector of the PPF system.
fn y1(x: &[f64]) -> f64 {
    max_abs(x, x.len() / (2 * HARMONICS + 1), HARMONICS, 0)
}

fn name(c: Control) -> &'static str {
    match c {
        Control::None => "none",
        Control::Lppf => "lppf",
        Control::Nppf => "nppf",
    }
}

fn predict(p: &Normalised, control: Control, range: [f64; 2], force: f64) -> Result<Prediction> {
    let sys = normalised_system(p, control)?;
    let options = FrfOptions {
        hb: HbOptions {
            harmonics: HARMONICS,
            time_samples: None,
        },
        continuation: ContinuationOptions {
            omega_start: range[0],
            omega_end: range[1],
            ..Default::default()
        },
        skip_stability: false,
    };
    let response = frequency_response(&sys, &options, |_| {})?;
    let peaks = peaks(&sys, &options, &response, y1)?;
    let max = response
        .points()
        .iter()
        .map(|pt| (pt.omega, y1(&pt.x)))
        .chain(peaks.iter().map(|pk| (pk.omega, pk.amplitude)))
        .fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    Ok(Prediction {
        control,
        force,
        delta: p.delta,
        response,
        peaks,
        max,
    })
}

/// Runs `nppf design`.
pub fn run(args: &DesignArgs) -> Result<()> {
    let setup = match &args.config {
        Some(path) => config::load(path)?,
        None => Setup::table1(),
    };
    if setup.excitation.levels.is_empty() {
        bail!("excitation.levels: the design file needs at least one excitation level");
    }
    let range = super::system_args::parse_range("--omega", &args.omega)?;
    if range[0] > range[1] {
        bail!(
            "--omega: give the range as MIN:MAX with MIN < MAX, got {}",
            args.omega
        );
    }
    let design = Design::from_setup(&setup)?;
    let n = &design.normalised;
    let dim = design.dimensional.as_ref().expect("a setup has a plant");
    let levels = design.excitation_levels.clone().unwrap_or_default();
    let params = |delta: f64, control: Control| Normalised {
        omega_1: dim.omega_1,
        mu: n.mu_opt,
        g: if control == Control::None { 0.0 } else { n.g },
        delta,
        beta: if control == Control::Nppf {
            n.beta_opt_series
        } else {
            0.0
        },
        alpha: n.alpha_opt,
        zeta: setup.plant.zeta,
    };
    let mut progress = Progress::bar("design");
    let controls = [Control::None, Control::Lppf, Control::Nppf];
    let mut predictions = Vec::new();
    for (i, level) in levels.iter().enumerate() {
        for control in controls {
            predictions.push(predict(
                &params(level.delta, control),
                control,
                range,
                level.force,
            )?);
        }
        progress.set_fraction((i + 1) as f64 / levels.len() as f64);
    }
    progress.finish();

    std::fs::create_dir_all(&args.out)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", args.out.display()))?;
    let k_t = setup.plant.k_t();
    let hz = dim.omega_1 / std::f64::consts::TAU;
    for control in controls {
        let mut fig = Figure::new().x_label("f (Hz)").y_label("max |x| / F (m/N)");
        for (i, p) in predictions
            .iter()
            .filter(|p| p.control == control)
            .enumerate()
        {
            let pts = p.response.points();
            let f: Vec<f64> = pts.iter().map(|q| q.omega * hz).collect();
            let y: Vec<f64> = pts.iter().map(|q| y1(&q.x) / k_t).collect();
            let stable: Vec<bool> = (0..pts.len())
                .map(|j| p.response.stable(j).unwrap_or(true))
                .collect();
            fig.add(
                Line::new(&f, &y)
                    .stability(&stable)
                    .colour(CYCLE[i % CYCLE.len()])
                    .label(format!("F = {} mN", p.force * 1e3)),
            );
        }
        crate::plots::save(&fig, &args.out.join(format!("frf_{}.svg", name(control))))?;
        crate::plots::save(&fig, &args.out.join(format!("frf_{}.png", name(control))))?;
    }
    super::write_file(&args.out.join("frf.csv"), |w| {
        writeln!(
            w,
            "controller,force_n,frequency_hz,receptance_m_per_n,stable"
        )?;
        for p in &predictions {
            for (j, q) in p.response.points().iter().enumerate() {
                let stable = p.response.stable(j).map_or(1, |s| s as u8);
                writeln!(
                    w,
                    "{},{},{:.6},{:.8e},{stable}",
                    name(p.control),
                    p.force,
                    q.omega * hz,
                    y1(&q.x) / k_t
                )?;
            }
        }
        Ok(())
    })?;

    let summary = summary(&design, &predictions, range, k_t, hz, setup.plant.zeta);
    std::fs::write(
        args.out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )
    .map_err(|e| anyhow::anyhow!("cannot write summary.json: {e}"))?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print!("{}", table(&summary));
        println!(
            "plots, frf.csv and summary.json written to {}",
            args.out.display()
        );
    }
    Ok(())
}

fn summary(
    d: &Design,
    predictions: &[Prediction],
    range: [f64; 2],
    k_t: f64,
    hz: f64,
    zeta: f64,
) -> Value {
    let n = &d.normalised;
    let dim = d.dimensional.as_ref().expect("a setup has a plant");
    let per_level: Vec<Value> = predictions
        .chunks(3)
        .map(|c| {
            let none = c[0].max.1;
            let entry = |p: &Prediction| {
                json!({
                    "max_receptance_m_per_n": p.max.1 / k_t,
                    "max_frequency_hz": p.max.0 * hz,
                    "peak_reduction_db": 20.0 * (none / p.max.1).log10(),
                    "equal_peaks": p.equal_peaks(),
                    "peaks": p.peaks.iter().map(|pk| json!({"frequency_hz": pk.omega * hz, "receptance_m_per_n": pk.amplitude / k_t})).collect::<Vec<_>>(),
                    "bifurcations": p.response.bifurcations.iter().map(|b| json!({"kind": b.kind.name(), "frequency_hz": b.omega * hz})).collect::<Vec<_>>(),
                })
            };
            json!({
                "force_n": c[0].force,
                "delta": c[0].delta,
                "none": { "max_receptance_m_per_n": none / k_t, "max_frequency_hz": c[0].max.0 * hz,
                          "at_range_end": (c[0].max.0 - range[1]).abs() < 1e-9 },
                "lppf": entry(&c[1]),
                "nppf": entry(&c[2]),
            })
        })
        .collect();
    let largest = |control: Control| {
        predictions
            .iter()
            .filter(|p| p.control == control && p.equal_peaks())
            .map(|p| p.force)
            .fold(None, |m: Option<f64>, f| Some(m.map_or(f, |m| m.max(f))))
    };
    json!({
        "lppf": {
            "g": n.g, "mu": n.mu_opt, "alpha": n.alpha_opt,
            "omega_f_rad_s": dim.omega_f, "g1_max": n.g_max * k_t * dim.omega_1 * dim.omega_1,
            "stability_margin": 1.0 - n.g / n.g_max,
            "minimax": { "mu": n.minimax.mu, "alpha": n.minimax.alpha, "peak": n.minimax.peak },
            "largest_equal_peak_force_n": largest(Control::Lppf),
        },
        "nppf": {
            "g": n.g, "mu": n.mu_opt, "alpha": n.alpha_opt, "beta": n.beta_opt_series, "beta_exact": n.beta_opt_exact,
            "kappa": dim.kappa_series, "kappa_exact": dim.kappa_exact,
            "largest_equal_peak_force_n": largest(Control::Nppf),
        },
        "zeta": zeta,
        "natural_frequency_hz": hz,
        "omega_range": range,
        "levels": per_level,
    })
}

fn table(s: &Value) -> String {
    let f = |v: &Value| v.as_f64().unwrap_or(f64::NAN);
    let mut t = String::new();
    let (l, np) = (&s["lppf"], &s["nppf"]);
    t.push_str(&format!(
        "LPPF: g = {:.5}, mu = {}, alpha = {:.5}, omega_f = {:.4} rad/s; stability margin 1 - g/mu^2 = {:.3}\n",
        f(&l["g"]), f(&l["mu"]), f(&l["alpha"]), f(&l["omega_f_rad_s"]), f(&l["stability_margin"])
    ));
    t.push_str(&format!(
        "NPPF: the same, with beta = {:.5} (eq. 37; root of eq. 36: {:.5}), kappa = {:.4e}\n\n",
        f(&np["beta"]),
        f(&np["beta_exact"]),
        f(&np["kappa"])
    ));
    t.push_str("  F (mN)   delta     none max (m/N)   LPPF max (m/N)  reduction  equal   NPPF max (m/N)  reduction  equal\n");
    for lv in s["levels"].as_array().into_iter().flatten() {
        let yn = |v: &Value| {
            if v.as_bool().unwrap_or(false) {
                "yes"
            } else {
                "no"
            }
        };
        t.push_str(&format!(
            "  {:<8} {:<9.5} {:<16} {:<15.5} {:<5.1} dB  {:<7} {:<15.5} {:<5.1} dB  {}\n",
            f(&lv["force_n"]) * 1e3,
            f(&lv["delta"]),
            format!(
                "{:.5}{}",
                f(&lv["none"]["max_receptance_m_per_n"]),
                if lv["none"]["at_range_end"].as_bool().unwrap_or(false) {
                    "+"
                } else {
                    ""
                }
            ),
            f(&lv["lppf"]["max_receptance_m_per_n"]),
            f(&lv["lppf"]["peak_reduction_db"]),
            yn(&lv["lppf"]["equal_peaks"]),
            f(&lv["nppf"]["max_receptance_m_per_n"]),
            f(&lv["nppf"]["peak_reduction_db"]),
            yn(&lv["nppf"]["equal_peaks"]),
        ));
    }
    let largest = |v: &Value| {
        v.as_f64()
            .map_or("none".into(), |x| format!("{} mN", x * 1e3))
    };
    t.push_str(&format!(
        "\nlargest level with equal peaks (within 5 %): LPPF {}, NPPF {}\n",
        largest(&l["largest_equal_peak_force_n"]),
        largest(&np["largest_equal_peak_force_n"])
    ));
    if t.contains("+ ") {
        t.push_str("(+: the uncontrolled resonance lies beyond the range; its reduction is a lower bound)\n");
    }
    t
}
