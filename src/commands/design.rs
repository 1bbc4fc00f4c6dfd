//! `nppf design`, the main job: the tuned LPPF and NPPF for the built-in test bed (Table 1)
//! or a design file, and what each achieves at every excitation level, from rest and in
//! the worst case over coexisting responses (`nppf_ppf::performance`); a table or JSON,
//! plots and a CSV.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
use nppf_engine::hb::max_abs;
use nppf_plot::{Figure, Line, CYCLE};
use nppf_ppf::config;
use nppf_ppf::model::Setup;
use nppf_ppf::performance::{
    predict, BetaRule, Performance, Prediction, PredictionOptions, ResponseSummary, Summary,
};

use crate::commands::num;
use crate::figures::Cell;
use crate::output::{out, outln, warnln};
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
    /// The NPPF's beta: eq. (37), the root of eq. (36), the worst-case optimum at each
    /// level (a level-dependent controller) or one beta best over all levels.
    #[arg(long, value_enum, default_value_t = Beta::Series)]
    pub beta: Beta,
    /// Print summary.json on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// A structure file (beam or matrices with an actuator; `nppf modes`), or
    /// builtin:testbed-beam: tune on one of its modes and check on the whole structure.
    #[arg(long, value_name = "FILE", conflicts_with = "config")]
    pub structure: Option<PathBuf>,
    /// With --structure: the targeted mode, from 1, or several (`1,2`: one filter per
    /// mode, tuned in turn with the ones before in place, each checked with all).
    #[arg(long, value_name = "R[,R...]", requires = "structure")]
    pub mode: Option<String>,
}

/// `--beta`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Beta {
    Series,
    Exact,
    Optimal,
    Robust,
}

impl From<Beta> for BetaRule {
    fn from(b: Beta) -> Self {
        match b {
            Beta::Series => BetaRule::Series,
            Beta::Exact => BetaRule::Exact,
            Beta::Optimal => BetaRule::Optimal,
            Beta::Robust => BetaRule::Robust,
        }
    }
}

/// Runs `nppf design`.
pub fn run(args: &DesignArgs) -> Result<()> {
    if let Some(path) = &args.structure {
        return run_structure(args, path);
    }
    let performance = performance(args)?;
    finish(args, performance)
}

/// The prediction `nppf design` reports ([`predict`], with a progress bar): the setup of
/// `--config` or Table 1, checked, at the `--omega` range and `--beta` rule. The CLI and
/// the Python package call it.
pub fn performance(args: &DesignArgs) -> Result<Performance> {
    let setup = match &args.config {
        Some(path) => config::load(path)?,
        None => Setup::table1(),
    };
    if setup.plant.zeta <= 0.0 {
        // The uncontrolled reference is then unbounded at resonance (no reduction to
        // compute), and its harmonic balance singular wherever k Omega = 1, k <= H.
        bail!(
            "{}plant.zeta: design needs a damped primary (zeta > 0; Table 1 has 0.01): \
             undamped, the uncontrolled response is unbounded at its resonance and singular \
             at Omega = 1/k for each harmonic k, so no reduction can be computed; got {}",
            args.config
                .as_ref()
                .map_or(String::new(), |p| format!("{}: ", p.display())),
            num(setup.plant.zeta)
        );
    }
    let options = PredictionOptions {
        omega: super::system_args::parse_range("--omega", &args.omega)?,
        beta: args.beta.into(),
        ..Default::default()
    };
    let mut progress = Progress::bar("design");
    let performance = predict(&setup, &options, |f| progress.set_fraction(f))?;
    progress.finish();
    Ok(performance)
}

/// The summary's warning, the files and the printed output of `nppf design`.
fn finish(args: &DesignArgs, performance: Performance) -> Result<()> {
    let summary = performance.summary();
    if no_resonance(&summary) {
        warnln!(
            "warning: the analysed range holds no resonance (--omega {}: every response is \
             largest at an end of the range, so the reductions compare no peaks); the \
             resonance is near Omega = 1: widen --omega (the default is 0.5:2.5)",
            args.omega
        );
    }
    let json = super::finite::json_text(&summary)?;

    std::fs::create_dir_all(&args.out)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", args.out.display()))?;
    plot(&performance, &args.out)?;
    write_csv(&performance, &args.out.join("frf.csv"))?;
    super::write_file(&args.out.join("summary.json"), |w| writeln!(w, "{json}"))?;
    if args.json {
        outln!("{json}").map_err(super::finite::stdout_error)?;
    } else {
        out!("{}", table(&summary)).map_err(super::finite::stdout_error)?;
        outln!(
            "plots, frf.csv and summary.json written to {}",
            args.out.display()
        )
        .map_err(super::finite::stdout_error)?;
    }
    Ok(())
}

/// Every level's responses, controlled or not, largest at an end of the range: the range
/// holds no resonance.
fn no_resonance(s: &Summary) -> bool {
    s.levels
        .iter()
        .all(|l| l.none.at_range_end && l.lppf.at_range_end && l.nppf.at_range_end)
}

/// A reduction in dB to one decimal ("0.0", never "-0.0"), or "-" when the controlled
/// and uncontrolled maxima both lie at an end of the range (no peaks compared).
fn db(v: Option<f64>, compared: bool) -> String {
    match v {
        Some(v) if compared && v.is_finite() => {
            let s = format!("{v:.1}");
            if s == "-0.0" {
                "0.0".into()
            } else {
                s
            }
        }
        _ => "-".into(),
    }
}

/// The three predictions of a level with their names.
fn named(l: &nppf_ppf::performance::LevelPrediction) -> [(&'static str, &Prediction); 3] {
    [("none", &l.none), ("lppf", &l.lppf), ("nppf", &l.nppf)]
}

/// `max |y1|` of a coefficient vector of the PPF system.
fn y1(x: &[f64], harmonics: usize) -> f64 {
    max_abs(x, x.len() / (2 * harmonics + 1), harmonics, 0)
}

/// `frf_none`, `frf_lppf`, `frf_nppf` (SVG and PNG): every level's main branch, and its
/// detached branches thinner in the same colour; unstable parts dashed.
fn plot(perf: &Performance, out: &std::path::Path) -> Result<()> {
    let (m_per_n, hz) = perf.scales();
    let h = perf.options.harmonics;
    for (c, title) in [(0, "No control"), (1, "LPPF"), (2, "NPPF")] {
        let title = match (c, perf.options.beta) {
            (2, rule) => format!("{title} (beta: {}); dashed: unstable", rule.name()),
            _ => format!("{title}; dashed: unstable"),
        };
        let mut fig = Figure::new()
            .title(title)
            .x_label("f (Hz)")
            .y_label("max |x| / F (m/N)");
        let mut name = "";
        for (i, level) in perf.levels.iter().enumerate() {
            let (n, p) = named(level)[c];
            name = n;
            let colour = CYCLE[i % CYCLE.len()];
            let label = format!("F = {} mN", num(level.force * 1e3));
            let branches = std::iter::once(&p.main).chain(p.detached.iter().map(|d| &d.response));
            let mut labelled = [false; 2];
            for (j, r) in branches.enumerate() {
                let pts = r.points();
                let f: Vec<f64> = pts.iter().map(|q| q.omega * hz).collect();
                let y: Vec<f64> = pts.iter().map(|q| y1(&q.x, h) * m_per_n).collect();
                let stable: Vec<bool> = (0..pts.len())
                    .map(|k| r.stable(k).unwrap_or(true))
                    .collect();
                let line = Line::new(&f, &y)
                    .stability(&stable)
                    .colour(colour)
                    .width(if j == 0 { 1.5 } else { 1.0 });
                // One legend entry for the main branch, one per kind of detached branch.
                let closed = j > 0 && p.detached[j - 1].closed;
                fig.add(if j == 0 {
                    line.label(label.clone())
                } else if !std::mem::replace(&mut labelled[closed as usize], true) {
                    line.label(format!(
                        "{label}, {}",
                        if closed { "isola" } else { "detached" }
                    ))
                } else {
                    line
                });
            }
        }
        crate::plots::save(&fig, &out.join(format!("frf_{name}.svg")))?;
        crate::plots::save(&fig, &out.join(format!("frf_{name}.png")))?;
    }
    Ok(())
}

/// `frf.csv`: one row per point of every branch,
/// `controller,force_n,branch,frequency_hz,receptance_m_per_n,stable`, by the `csv` crate
/// (the controller's name quoted); a non-finite number is refused before it is written.
/// One point of `frf.csv`: controller, force (N), branch (0 the main one), frequency (Hz),
/// receptance (m/N), stable.
pub type FrfRow = (&'static str, f64, usize, f64, f64, bool);

/// The rows of `frf.csv`: every level's responses, controlled or not, branch by branch.
pub fn frf_rows(perf: &Performance) -> Vec<FrfRow> {
    let (m_per_n, hz) = perf.scales();
    let h = perf.options.harmonics;
    let mut rows = Vec::new();
    for level in &perf.levels {
        for (name, p) in named(level) {
            let branches = std::iter::once(&p.main).chain(p.detached.iter().map(|d| &d.response));
            for (b, r) in branches.enumerate() {
                for (j, q) in r.points().iter().enumerate() {
                    rows.push((
                        name,
                        level.force,
                        b,
                        q.omega * hz,
                        y1(&q.x, h) * m_per_n,
                        r.stable(j).unwrap_or(true),
                    ));
                }
            }
        }
    }
    rows
}

fn write_csv(perf: &Performance, path: &std::path::Path) -> Result<()> {
    let rows: Vec<Vec<Cell>> = frf_rows(perf)
        .into_iter()
        .map(|(name, force, b, f, x, stable)| {
            vec![
                Cell::Label(name.into()),
                Cell::Number(force),
                Cell::Number(b as f64),
                Cell::Number(f),
                Cell::Number(x),
                Cell::Flag(stable),
            ]
        })
        .collect();
    super::finite::write_csv(
        Some(path),
        &[
            "controller",
            "force_n",
            "branch",
            "frequency_hz",
            "receptance_m_per_n",
            "stable",
        ],
        &rows,
    )
}

/// The human-readable summary.
fn table(s: &Summary) -> String {
    let mut t = String::new();
    let (l, np) = (&s.lppf, &s.nppf);
    t.push_str(&format!(
        "LPPF: g = {}, mu = {}, alpha = {}, omega_f = {} rad/s; stability margin 1 - g/mu^2 = {}\n",
        num(l.g),
        num(l.mu),
        num(l.alpha),
        num(l.omega_f_rad_s),
        num(l.stability_margin)
    ));
    let beta = match np.beta_rule {
        BetaRule::Series => format!("beta = {} (eq. 37)", num(np.beta)),
        BetaRule::Exact => format!("beta = {} (root of eq. 36)", num(np.beta_exact)),
        BetaRule::Optimal => "beta optimised for the worst case at each level (column beta)".into(),
        BetaRule::Robust => format!(
            "beta = {}, the one best over all levels",
            num(s.levels[0].nppf.beta.unwrap_or(f64::NAN))
        ),
    };
    t.push_str(&format!(
        "NPPF: the same, with {beta}; eq. (37) {}, root of eq. (36) {}\n\n",
        num(np.beta),
        num(np.beta_exact)
    ));
    t.push_str(
        "receptance max |x|/F (m/N): from rest (main branch) and worst (any stable response, isolas included)\n",
    );
    t.push_str(&format!(
        "  {:<7} {:<8} {:<10} | {:<8} {:<8} {:<8} {:<8} {:<5} | {:<8} {:<8} {:<8} {:<8} {:<8} {:<5}\n",
        "F (mN)", "delta", "none", "LPPF", "dB", "worst", "dB", "equal", "beta", "NPPF", "dB", "worst", "dB", "equal"
    ));
    let cols = |r: &ResponseSummary, none_at_end: bool| {
        let compared = !(none_at_end && r.at_range_end);
        format!(
            "{:<8} {:<8} {:<8} {:<8} {:<5}",
            format!("{:.5}", r.max_receptance_m_per_n),
            db(r.peak_reduction_db, compared),
            format!(
                "{:.5}{}",
                r.worst_receptance_m_per_n,
                if r.worst_receptance_m_per_n > r.max_receptance_m_per_n * (1.0 + 1e-9) {
                    "!"
                } else {
                    ""
                }
            ),
            db(r.worst_reduction_db, compared),
            if r.equal_peaks { "yes" } else { "no" }
        )
    };
    for lv in &s.levels {
        let row = format!(
            "  {:<7} {:<8} {:<10} | {} | {:<8} {}",
            num(lv.force_n * 1e3),
            format!("{:.5}", lv.delta),
            format!(
                "{:.5}{}",
                lv.none.max_receptance_m_per_n,
                if lv.none.at_range_end { "+" } else { "" }
            ),
            cols(&lv.lppf, lv.none.at_range_end),
            format!("{:.4}", lv.nppf.beta.unwrap_or(f64::NAN)),
            cols(&lv.nppf, lv.none.at_range_end),
        );
        t.push_str(row.trim_end());
        t.push('\n');
    }
    let largest = |v: Option<f64>| v.map_or("none".into(), |x| format!("{} mN", num(x * 1e3)));
    t.push_str(&format!(
        "\nlargest level with equal peaks (within 5 %, no larger stable response elsewhere): LPPF {}, NPPF {}\n",
        largest(l.largest_equal_peak_force_n),
        largest(np.largest_equal_peak_force_n)
    ));
    let mut notes = Vec::new();
    for lv in &s.levels {
        for (name, r) in [("LPPF", &lv.lppf), ("NPPF", &lv.nppf)] {
            for iso in r.isolas.iter() {
                if let (Some(m), Some(f)) = (
                    iso.max_stable_receptance_m_per_n,
                    iso.max_stable_frequency_hz,
                ) {
                    notes.push(format!(
                        "  {name} at {} mN: a stable {} over {:.2}-{:.2} Hz reaching {:.5} m/N at {:.2} Hz\n",
                        num(lv.force_n * 1e3),
                        if iso.closed { "isola" } else { "detached branch" },
                        iso.frequency_range_hz[0],
                        iso.frequency_range_hz[1],
                        m,
                        f
                    ));
                }
            }
        }
    }
    if !notes.is_empty() {
        t.push_str("!: a stable response coexists above the one from rest; a disturbance can put the structure there:\n");
        for n in notes {
            t.push_str(&n);
        }
    }
    if s.levels
        .iter()
        .any(|l| l.none.at_range_end && (l.lppf.at_range_end || l.nppf.at_range_end))
    {
        t.push_str(
            "-: both maxima at an end of the range, no peak to compare (no reduction given)\n",
        );
    }
    if s.levels.iter().any(|l| l.none.at_range_end) {
        t.push_str(
            "+: the uncontrolled resonance lies beyond the range; its reduction is a lower bound\n",
        );
    }
    t
}

/// `nppf design --structure FILE --mode R`: the design on mode R and its check on the
/// whole structure (`nppf_structure::design`); the same plots, CSV and summary keys as
/// the single-mode design, the single-mode design's plots in `single_mode/`.
fn run_structure(args: &DesignArgs, path: &std::path::Path) -> Result<()> {
    let designs = structure_designs(args, path)?;
    let several = designs.len() > 1;
    let mut text = String::new();
    for d in &designs {
        let dir = if several {
            args.out.join(format!("mode_{}", d.summary.mode))
        } else {
            args.out.clone()
        };
        write_structure(d, &dir)?;
        text.push_str(&structure_table(d, path));
    }
    let json = structure_json(&designs)?;
    if several {
        super::write_file(&args.out.join("summary.json"), |w| writeln!(w, "{json}"))?;
    }
    if args.json {
        outln!("{json}").map_err(super::finite::stdout_error)?;
        return Ok(());
    }
    out!("{text}").map_err(super::finite::stdout_error)?;
    outln!(
        "plots, frf.csv and summary.json written to {}{} (the single-mode design's in single_mode/)",
        args.out.display(),
        if several { "/mode_R" } else { "" }
    )
    .map_err(super::finite::stdout_error)?;
    Ok(())
}

/// The designs of `nppf design --structure FILE --mode R[,S]`, one per mode of `--mode`
/// (default 1), at the `--omega` range and `--beta` rule. The CLI and the Python package
/// call it.
pub fn structure_designs(
    args: &DesignArgs,
    path: &std::path::Path,
) -> Result<Vec<nppf_structure::design::StructureDesign>> {
    use nppf_structure::design::{design_structure_modes, StructureOptions};
    let modes: Vec<usize> = match &args.mode {
        None => vec![1],
        Some(text) => text
            .split(',')
            .map(|m| {
                m.trim().parse::<usize>().map_err(|_| {
                    anyhow::anyhow!(
                        "--mode: expected mode numbers from 1, e.g. 1 or 1,2; got `{text}`"
                    )
                })
            })
            .collect::<Result<_>>()?,
    };
    let structure = super::modes::load_structure(path)?;
    let options = StructureOptions {
        prediction: PredictionOptions {
            omega: super::system_args::parse_range("--omega", &args.omega)?,
            beta: args.beta.into(),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut progress = Progress::bar("design");
    let designs =
        design_structure_modes(&structure, &modes, &options, |f| progress.set_fraction(f))
            .map_err(super::modes::structure_error)?;
    progress.finish();
    Ok(designs)
}

/// What `nppf design --structure ... --json` prints: one design's summary, or
/// `{"modes": [...]}` for several.
pub fn structure_json(designs: &[nppf_structure::design::StructureDesign]) -> Result<String> {
    match designs {
        [one] => super::finite::json_text(&one.summary),
        _ => {
            let summaries: Vec<_> = designs.iter().map(|d| &d.summary).collect();
            super::finite::json_text(&serde_json::json!({ "modes": summaries }))
        }
    }
}

/// One structure design's plots, CSV and summary in `dir` (the single-mode design's in
/// `dir/single_mode`).
fn write_structure(
    d: &nppf_structure::design::StructureDesign,
    dir: &std::path::Path,
) -> Result<()> {
    let json = super::finite::json_text(&d.summary)?;
    std::fs::create_dir_all(dir.join("single_mode"))
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", dir.display()))?;
    let perf = d.as_performance();
    plot(&perf, dir)?;
    write_csv(&perf, &dir.join("frf.csv"))?;
    plot(&d.sdof, &dir.join("single_mode"))?;
    write_csv(&d.sdof, &dir.join("single_mode").join("frf.csv"))?;
    super::write_file(&dir.join("summary.json"), |w| writeln!(w, "{json}"))
}

/// The human-readable summary of one structure design.
fn structure_table(d: &nppf_structure::design::StructureDesign, path: &std::path::Path) -> String {
    let s = &d.summary;
    let mut t = format!(
        "mode {} of {} ({} Hz, m = {} kg, k = {} N/m at the actuator, zeta = {}); model: modes {:?}{}\n",
        s.mode,
        path.display(),
        num(s.natural_frequency_hz),
        num(d.sdof.setup.plant.m1),
        num(d.sdof.setup.plant.k_t()),
        num(s.zeta),
        s.structure.modes_in_model,
        if s.structure.static_correction_hz.is_some() {
            " + static correction"
        } else {
            ""
        }
    );
    if !s.other_filters.is_empty() {
        t.push_str(&format!(
            "with the filters of modes {:?} in place; tuned to {} Hz\n",
            s.other_filters,
            num(s.tuning_frequency_hz)
        ));
    }
    t.push_str(&table(&s.as_summary()));
    t.push_str(&format!(
        "\nclosed loop: {}, smallest damping ratio {} (structure alone {}); unstable from g1 = {} (single-mode eq. 20: {})\n",
        if s.closed_loop_stable { "stable" } else { "UNSTABLE" },
        num(s.closed_loop.min_damping_ratio),
        num(s.closed_loop.open_loop_min_damping_ratio),
        s.closed_loop.g1_max.map_or("never".into(), num),
        num(s.closed_loop.g1_max_single_mode)
    ));
    if !s.spillover.is_empty() {
        t.push_str("spillover: peak receptance (m/N) of the other modes, reduction in dB (negative: amplified)\n");
        for sp in &s.spillover {
            for l in &sp.levels {
                t.push_str(&format!(
                    "  mode {} ({:.2} Hz) at {} mN: none {:.4e}, LPPF {:.4e} ({:.3} dB), NPPF {:.4e} ({:.3} dB)\n",
                    sp.mode,
                    sp.frequency_hz,
                    num(l.force_n * 1e3),
                    l.none.receptance_m_per_n,
                    l.lppf.receptance_m_per_n,
                    l.lppf_reduction_db,
                    l.nppf.receptance_m_per_n,
                    l.nppf_reduction_db
                ));
            }
        }
    }
    t.push_str(
        "single-mode design of the same mode (nppf design), from rest: none / LPPF / NPPF (m/N)\n",
    );
    for l in &s.single_mode.levels {
        t.push_str(&format!(
            "  {} mN: {:.5} / {:.5} / {:.5}\n",
            num(l.force_n * 1e3),
            l.none.max_receptance_m_per_n,
            l.lppf.max_receptance_m_per_n,
            l.nppf.max_receptance_m_per_n
        ));
    }
    t
}
