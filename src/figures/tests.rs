//! The figures' data (not their pixels) against what the paper, the README or the report
//! states, each checked by an independent computation: closed forms of eq. (8)-(15), and
//! time integration (DOP853) started on the harmonic-balance solutions. Each test runs
//! the function that writes the panel and reads its CSV back with the `csv` crate.

use std::path::{Path, PathBuf};

use nppf_engine::bifurcation::BifurcationKind;
use nppf_engine::hb::{cos_slot, sin_slot};
use nppf_engine::time::{steady_state, Classification, SteadyStateOptions};
use nppf_ppf::isola::isolas;
use nppf_ppf::system::{normalised_system, Control};

use super::{options, paper_params, solve, Output};

/// A fresh folder for one test's panels.
fn scratch(name: &str) -> Output {
    let dir: PathBuf =
        std::env::temp_dir().join(format!("nppf-figures-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    Output { dir }
}

/// A figure's CSV: the header and the rows, every row as wide as the header.
struct Table {
    header: Vec<String>,
    rows: Vec<csv::StringRecord>,
}

impl Table {
    fn read(path: &Path) -> Table {
        let mut r = csv::Reader::from_path(path).unwrap();
        let header = r.headers().unwrap().iter().map(String::from).collect();
        let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
        Table { header, rows }
    }
    fn column(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header))
    }
    /// The value of a numeric column; `None` for an empty field.
    fn number(&self, row: &csv::StringRecord, name: &str) -> Option<f64> {
        let field = &row[self.column(name)];
        (!field.is_empty()).then(|| {
            let v: f64 = field
                .parse()
                .unwrap_or_else(|_| panic!("{name}: {field:?} is not a number"));
            assert!(v.is_finite(), "{name}: {v}");
            v
        })
    }
    /// `(x, y)` of the rows whose label column `curve` is `label` and whose `key` column
    /// (if any) is `value`, in file order; rows with an empty x or y are left out.
    fn curve(&self, label: &str, key: Option<(&str, f64)>, x: &str, y: &str) -> Vec<(f64, f64)> {
        let c = self.column("curve");
        self.rows
            .iter()
            .filter(|r| &r[c] == label)
            .filter(|r| key.map_or(true, |(k, v)| self.number(r, k) == Some(v)))
            .filter_map(|r| Some((self.number(r, x)?, self.number(r, y)?)))
            .collect()
    }
}

/// The local maxima of `y` along a curve in file (continuation) order.
fn maxima(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    points
        .windows(3)
        .filter(|w| w[1].1 > w[0].1 && w[1].1 >= w[2].1)
        .map(|w| w[1])
        .collect()
}

/// `[q, q']` at `t = 0` of a harmonic-balance solution `x` (H harmonics, n DOFs).
fn state_at_zero(x: &[f64], n: usize, h: usize, omega: f64) -> Vec<f64> {
    let q = (0..n).map(|d| (0..=h).map(|k| x[cos_slot(k) * n + d]).sum::<f64>());
    let v = (0..n).map(|d| {
        omega
            * (1..=h)
                .map(|k| k as f64 * x[sin_slot(k) * n + d])
                .sum::<f64>()
    });
    q.chain(v).collect()
}

/// max |y1| of the steady state reached by time integration from `state` at `omega`.
fn integrated(
    control: Control,
    delta: f64,
    beta: f64,
    omega: f64,
    state: &[f64],
) -> (f64, Classification) {
    let sys = normalised_system(&paper_params(delta, beta), control).unwrap();
    let r = steady_state(
        &sys,
        omega,
        state,
        &SteadyStateOptions {
            keep_time_series: false,
            ..Default::default()
        },
    )
    .unwrap();
    (r.max_abs[0], r.classification)
}

#[test]
fn figure_2_curves_cross_at_the_closed_form_fixed_points() {
    // |y1| is independent of α where the α = 0 and α = ∞ limits of eq. (8) agree:
    // |μ² − Ω²| / |(1 − Ω²)(μ² − Ω²) − g| = 1 / |1 − Ω²| with opposite signs, i.e.
    // 2 (1 − Ω²)(μ² − Ω²) = g; for μ = 1, g = 0.2: Ω² = 1 ∓ sqrt(0.1).
    let out = scratch("fig02");
    let mut section = super::fig02::run(&out).unwrap();
    let t = Table::read(&out.path("fig02.csv"));
    assert_eq!(t.header, ["curve", "alpha_ratio", "omega", "y1"]);
    let fixed = [(1.0 - 0.1f64.sqrt()).sqrt(), (1.0 + 0.1f64.sqrt()).sqrt()];
    let labels = [
        "α/α_opt = 0",
        "α/α_opt = 1/4",
        "α/α_opt = 1",
        "α/α_opt = 4",
        "α/α_opt = ∞",
    ];
    for w in fixed {
        // Linear interpolation on the 0.0005 grid, at each curve.
        let at: Vec<f64> = labels
            .iter()
            .map(|l| {
                let c = t.curve(l, None, "omega", "y1");
                let i = c.iter().position(|p| p.0 > w).unwrap();
                let ((x0, y0), (x1, y1)) = (c[i - 1], c[i]);
                y0 + (y1 - y0) * (w - x0) / (x1 - x0)
            })
            .collect();
        let (lo, hi) = at
            .iter()
            .fold((f64::MAX, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        assert!((hi - lo) / lo < 2e-3, "Ω = {w}: {at:?}");
    }
    // The α = ∞ curve has no α and is unbounded at Ω = 1: empty fields, not "inf".
    let c = t.column("curve");
    let locked: Vec<_> = t.rows.iter().filter(|r| &r[c] == "α/α_opt = ∞").collect();
    assert!(locked.iter().all(|r| t.number(r, "alpha_ratio").is_none()));
    let empty: Vec<f64> = locked
        .iter()
        .filter(|r| t.number(r, "y1").is_none())
        .map(|r| t.number(r, "omega").unwrap())
        .collect();
    assert_eq!(empty, [1.0]);
    // Softening (the paper): |y1(0)| = μ² / (μ² − g) = 1.25 with the controller.
    let first = t.curve("α/α_opt = 1", None, "omega", "y1")[0];
    let w = first.0;
    assert!((super::fig02::modulus(1.0, 0.0, 0.2, 0.0) - 1.25).abs() < 1e-12);
    assert!(first.1 > 1.0 / (1.0 - w * w) - 1e-9);
    section.files.clear();
    std::fs::remove_dir_all(&out.dir).ok();
}

#[test]
fn figure_3_peaks_follow_the_bound_of_eq_15() {
    // Eq. (15): with the fixed-point design the peaks are about sqrt(2/g); they fall as g
    // grows. The fixed-point approximation is within 1 % at g = 0.01 and 0.05.
    let out = scratch("fig03");
    super::fig03::run(&out).unwrap();
    let t = Table::read(&out.path("fig03.csv"));
    let g_col = t.column("g");
    let peak = |g: f64| {
        t.rows
            .iter()
            .filter(|r| r[g_col].parse::<f64>().unwrap() == g)
            .filter_map(|r| t.number(r, "y1"))
            .fold(0.0, f64::max)
    };
    for g in [0.01, 0.05] {
        let bound = (2.0f64 / g).sqrt();
        assert!(
            (peak(g) / bound - 1.0).abs() < 1e-2,
            "g = {g}: {} vs {bound}",
            peak(g)
        );
    }
    assert!(peak(0.01) > peak(0.05) && peak(0.05) > peak(0.5));
    std::fs::remove_dir_all(&out.dir).ok();
}

#[test]
fn figure_4b_peaks_agree_with_time_integration() {
    // The paper: at δ = 0.003 the LPPF is detuned (the second peak much higher), the NPPF
    // keeps its two peaks approximately equal. Each main peak of the CSV is checked by
    // integrating the equations from rest at its frequency.
    let out = scratch("fig04b");
    super::fig04::run_b(&out).unwrap();
    let t = Table::read(&out.path("fig04b.csv"));
    assert_eq!(t.header, ["curve", "beta", "omega", "max_y1", "stable"]);
    let lppf = maxima(&t.curve("LPPF", None, "omega", "max_y1"));
    let nppf = maxima(&t.curve("NPPF, β from eq. (37)", None, "omega", "max_y1"));
    assert_eq!((lppf.len(), nppf.len()), (2, 2), "{lppf:?} {nppf:?}");
    assert!(lppf[1].1 > 1.5 * lppf[0].1, "{lppf:?}");
    assert!((nppf[1].1 / nppf[0].1 - 1.0).abs() < 0.05, "{nppf:?}");
    for (control, beta, peaks) in [
        (Control::Lppf, 0.0, &lppf[..1]),
        (Control::Nppf, 1.0, &nppf[..]),
    ] {
        for &(w, y) in peaks {
            let (m, c) = integrated(control, 0.003, beta, w, &[0.0; 4]);
            assert_eq!(c, Classification::Periodic);
            assert!((m / y - 1.0).abs() < 5e-3, "{control:?} at {w}: {m} vs {y}");
        }
    }
    std::fs::remove_dir_all(&out.dir).ok();
}

#[test]
fn figure_5a_lppf_isola_at_delta_0_003_is_real() {
    // The report: at δ = 0.003 an isola over Ω ≈ 1.194…1.546, |y1| up to 24.85 (born at
    // δ = 0.002523, merged by 0.003118). Its highest stable point, integrated in time from
    // the harmonic-balance state, stays there; from the same state beyond the fold the
    // response falls to the low branch.
    let out = scratch("fig05a");
    super::fig05::run_a(&out).unwrap();
    let t = Table::read(&out.path("fig05a.csv"));
    let isola = t.curve("isola", Some(("delta", 0.003)), "omega", "max_y1");
    assert!(!isola.is_empty());
    let (lo, hi, top) = isola
        .iter()
        .fold((f64::MAX, 0.0f64, 0.0f64), |(a, b, c), p| {
            (a.min(p.0), b.max(p.0), c.max(p.1))
        });
    assert!(
        (lo - 1.194).abs() < 5e-3 && (hi - 1.546).abs() < 5e-3,
        "{lo}…{hi}"
    );
    assert!((top - 24.85).abs() < 0.05, "{top}");
    for delta in [0.0001, 0.0008, 0.005, 0.008] {
        assert!(t
            .curve("isola", Some(("delta", delta)), "omega", "max_y1")
            .is_empty());
    }

    let p = paper_params(0.003, 0.0);
    let main = solve(&p, Control::Lppf, [0.6, 2.4]).unwrap();
    let found = isolas(&p, Control::Lppf, &options([0.6, 2.4]), &main.response, 60).unwrap();
    assert_eq!(found.len(), 1);
    let iso = &found[0];
    let best = (0..iso.points().len())
        .filter(|&i| iso.stable(i) == Some(true) && iso.points()[i].omega < hi - 0.03)
        .max_by(|&a, &b| {
            main.y1(&iso.points()[a].x)
                .total_cmp(&main.y1(&iso.points()[b].x))
        })
        .unwrap();
    let q = &iso.points()[best];
    let y = main.y1(&q.x);
    let state = state_at_zero(&q.x, 2, 5, q.omega);
    let (m, c) = integrated(Control::Lppf, 0.003, 0.0, q.omega, &state);
    assert_eq!(c, Classification::Periodic);
    assert!((m / y - 1.0).abs() < 5e-3, "Ω = {}: {m} vs {y}", q.omega);
    assert!(y > 20.0);
    let (m, _) = integrated(Control::Lppf, 0.003, 0.0, hi + 0.05, &state);
    assert!(m < 5.0, "{m}");
    // Merged by δ = 0.0032 (the loci put the merge at 0.003118): no isola left, the
    // main branch itself climbs to the large response.
    let p = paper_params(0.0032, 0.0);
    let main = solve(&p, Control::Lppf, [0.6, 2.4]).unwrap();
    assert!(
        isolas(&p, Control::Lppf, &options([0.6, 2.4]), &main.response, 60)
            .unwrap()
            .is_empty()
    );
    assert!(main.max().1 > 20.0, "{:?}", main.max());
    std::fs::remove_dir_all(&out.dir).ok();
}

#[test]
fn figure_5b_neimark_sacker_pair_bounds_the_quasi_periodic_responses() {
    // The paper: at δ = 0.008 a pair of Neimark-Sacker bifurcations bounds a branch of
    // quasi-periodic solutions. Time integration from the harmonic-balance state is
    // periodic just outside the pair and quasi-periodic inside; the CSV's quasi-periodic
    // maxima (a stepped sweep) lie between the pair.
    let r = solve(&paper_params(0.008, 1.0), Control::Nppf, [0.6, 2.4]).unwrap();
    let ns: Vec<f64> = r
        .response
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::NeimarkSacker)
        .map(|b| b.omega)
        .collect();
    assert_eq!(ns.len(), 2, "{ns:?}");
    let (a, b) = (ns[0].min(ns[1]), ns[0].max(ns[1]));
    // The README's Figure 5(b) pair: Ω ≈ 1.14 and 1.35.
    assert!(
        (a - 1.14).abs() < 0.01 && (b - 1.35).abs() < 0.02,
        "{a} {b}"
    );
    let pts = r.response.points();
    let near = |w: f64, stable: bool| {
        (0..pts.len())
            .filter(|&i| r.response.stable(i) == Some(stable))
            .min_by(|&i, &j| {
                (pts[i].omega - w)
                    .abs()
                    .total_cmp(&(pts[j].omega - w).abs())
            })
            .unwrap()
    };
    for (w, stable, expect) in [
        (a - 0.03, true, Classification::Periodic),
        // Just inside the pair (Figure 5(c)'s Ω = 1.16): the torus. Deeper inside, the
        // unstable state may fall onto a coexisting periodic branch instead.
        (a + 0.02, false, Classification::QuasiPeriodic),
        (b + 0.03, true, Classification::Periodic),
    ] {
        let q = &pts[near(w, stable)];
        let state = state_at_zero(&q.x, 2, 5, q.omega);
        let (_, c) = integrated(Control::Nppf, 0.008, 1.0, q.omega, &state);
        assert_eq!(c, expect, "Ω = {}", q.omega);
    }

    let out = scratch("fig05b");
    super::fig05::run_b(&out).unwrap();
    let t = Table::read(&out.path("fig05b.csv"));
    assert_eq!(t.header, ["curve", "delta", "omega", "max_y1", "stable"]);
    let qp = t.curve(
        "quasi-periodic (time integration)",
        Some(("delta", 0.008)),
        "omega",
        "max_y1",
    );
    assert!(qp.len() >= 3, "{qp:?}");
    assert!(
        qp.iter().all(|p| p.0 > a - 0.01 && p.0 < b + 0.01),
        "{qp:?} outside {a}…{b}"
    );
    // The main branch at every δ of the figure, numbers only in the numeric columns.
    for delta in [0.0001, 0.0008, 0.003, 0.005, 0.008] {
        assert!(!t
            .curve("main branch", Some(("delta", delta)), "omega", "max_y1")
            .is_empty());
    }
    std::fs::remove_dir_all(&out.dir).ok();
}

#[test]
fn beyond_the_isola_dies_at_the_optimal_beta() {
    // The README: above δ ≈ 0.004 the β that minimises the largest response is where the
    // isola dies, which the loci in β locate to four digits. Two methods at δ = 0.005: the
    // fold loci continued in (Ω, β) (`beyond_beta_regimes`) and the direct search over β
    // with every isola followed (`beyond_peak_vs_delta`).
    use nppf_engine::frf::FrfOptions;
    use nppf_ppf::loci::{loci, CriticalKind, Parameter};
    use nppf_ppf::tuning::forcing::{optimal_beta_search, Objective};
    use nppf_ppf::tuning::nppf::{beta_opt_exact, beta_opt_series};
    let p = paper_params(0.005, 1.0);
    let grid: Vec<f64> = (0..16).map(|i| 2.2 * i as f64 / 15.0).collect();
    let l = loci(
        &p,
        Control::Nppf,
        &options([0.6, 2.4]),
        Parameter::Beta,
        &grid,
    )
    .unwrap();
    let death = l
        .critical
        .iter()
        .find(|c| c.kind == CriticalKind::IsolaDeath)
        .map(|c| c.point.parameter)
        .expect("an isola death");
    let opts = FrfOptions {
        skip_stability: true,
        ..options([0.6, 2.4])
    };
    let (series, exact) = (beta_opt_series(0.05), beta_opt_exact(0.05).unwrap());
    let found = optimal_beta_search(
        &p,
        &opts,
        4.0 * exact,
        &[series, exact],
        Objective::Worst,
        |_| {},
    )
    .unwrap();
    assert!(
        (found.beta / death - 1.0).abs() < 2e-3,
        "optimum {} vs death {death}",
        found.beta
    );
    // The README: 6.39 × eq. (37) at δ = 0.005.
    assert!(
        (found.beta / series - 6.39).abs() < 0.01,
        "{}",
        found.beta / series
    );
}
