//! What a design achieves on its plant (`nppf design`): the predicted frequency response
//! (section 2.4: H-harmonic balance, continuation, stability) at every excitation
//! level, for no control, the LPPF and the NPPF, and from it the two figures an engineer
//! needs:
//!
//! - **from rest**: the largest `max |y1|` on the main branch, the response continued from
//!   the low end of the range (what a slow sweep from rest follows, and what the paper
//!   tunes, eq. 7-37);
//! - **worst case**: the largest response on *any* branch found over the range: the main
//!   branch and the stable parts of every detached branch (isolas, [`crate::isola`]). A
//!   disturbance can throw the structure onto such a branch, so a design judged on the
//!   main branch alone overstates its reduction.
//!
//! Reductions are `20 log10` of the uncontrolled response over the controlled one
//! (amplitude ratios in dB). The NPPF's cubic coefficient β is chosen per [`BetaRule`]:
//! eq. (37), the root of eq. (36), the worst-case optimum at each level
//! ([`optimal_beta_search`]) or one β best over all levels ([`robust_beta_search`]).

use nppf_engine::frf::{frequency_response, peaks, FrequencyResponse, FrfOptions, Peak};
use nppf_engine::hb::{max_abs, HarmonicBalance};
use nppf_engine::isola::DetachedKind;
use std::sync::Mutex;

use nppf_engine::interrupt;
use rayon::prelude::*;
use serde::Serialize;

use crate::error::PpfError;
use crate::isola::detached;
use crate::model::{Normalised, Setup};
use crate::system::{normalised_system, Control};
use crate::tuning::design::{Design, Level};
use crate::tuning::forcing::{optimal_beta_search, robust_beta_search, Objective};

/// Two peaks count as equal within this relative difference.
pub const EQUAL_PEAKS: f64 = 0.05;

/// How the NPPF's β is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BetaRule {
    /// Eq. (37) as printed (the paper's design).
    #[default]
    Series,
    /// The root of eq. (36) (the corrected first-order balance).
    Exact,
    /// The β minimising the worst-case response at each level (a δ-dependent controller).
    Optimal,
    /// The one β minimising the largest worst-case response over all levels.
    Robust,
}

impl BetaRule {
    /// The rule's name as the CLI spells it.
    pub fn name(self) -> &'static str {
        match self {
            BetaRule::Series => "series",
            BetaRule::Exact => "exact",
            BetaRule::Optimal => "optimal",
            BetaRule::Robust => "robust",
        }
    }
}

/// Options of [`predict`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictionOptions {
    /// Harmonics of the balance (the paper's 5).
    pub harmonics: usize,
    /// Normalised frequency range `[min, max]` of Ω.
    pub omega: [f64; 2],
    /// The NPPF's β.
    pub beta: BetaRule,
    /// Probe frequencies of the search for detached branches ([`detached`]).
    pub probes: usize,
}

impl Default for PredictionOptions {
    fn default() -> Self {
        Self {
            harmonics: 5,
            omega: [0.5, 2.5],
            beta: BetaRule::Series,
            probes: 40,
        }
    }
}

impl PredictionOptions {
    fn frf(&self) -> FrfOptions {
        FrfOptions::over(self.harmonics, self.omega)
    }
}

/// A largest response: where (Ω) and how large (`max |y1|`, normalised).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremum {
    pub omega: f64,
    pub amplitude: f64,
}

impl Extremum {
    fn max(self, other: Extremum) -> Extremum {
        if other.amplitude > self.amplitude {
            other
        } else {
            self
        }
    }
}

/// A detached branch of a prediction: an isola, or a branch that leaves the range at its
/// ends, with its extent and largest stable response (the engine's raw branch is
/// `nppf_engine::isola::Detached`).
#[derive(Debug, Clone)]
pub struct DetachedBranch {
    pub response: FrequencyResponse,
    /// Its extent in Ω.
    pub omega_range: [f64; 2],
    /// Its largest stable response (over its stable points, its stable peaks, and its
    /// bifurcations beside a stable point); `None` when no part is stable.
    pub max_stable: Option<Extremum>,
    /// Closed on itself (an isola) rather than leaving the range.
    pub closed: bool,
}

/// The predicted response of one controller at one level.
#[derive(Debug, Clone)]
pub struct Prediction {
    pub control: Control,
    /// The normalised parameters (β as chosen by the rule for the NPPF, 0 otherwise).
    pub params: Normalised,
    /// The main branch.
    pub main: FrequencyResponse,
    /// Its refined peaks.
    pub peaks: Vec<Peak>,
    /// The largest response from rest: the main branch's largest peak, or a range end.
    pub from_rest: Extremum,
    /// `from_rest` is at an end of the range: the resonance lies beyond it.
    pub at_range_end: bool,
    /// Every detached branch found.
    pub detached: Vec<DetachedBranch>,
    /// The largest response over the main branch and the stable parts of `detached`.
    pub worst: Extremum,
}

impl Prediction {
    /// The design's criterion: the two highest peaks of the main branch within
    /// [`EQUAL_PEAKS`] of each other, and no larger response anywhere: neither on the main
    /// branch (range ends included) nor on a stable part of a detached branch.
    pub fn equal_peaks(&self) -> bool {
        let peaks: Vec<f64> = self.peaks.iter().map(|p| p.amplitude).collect();
        equal_peaks(&peaks, self.worst.amplitude)
    }
}

/// The two highest of `peaks` within [`EQUAL_PEAKS`] of each other, and `max` (the largest
/// response anywhere) not above them.
pub fn equal_peaks(peaks: &[f64], max: f64) -> bool {
    let mut v = peaks.to_vec();
    v.sort_by(|a, b| b.total_cmp(a));
    v.len() >= 2 && (v[0] - v[1]) / v[1] <= EQUAL_PEAKS && max <= v[0] * (1.0 + 1e-9)
}

/// The three predictions at one excitation level.
#[derive(Debug, Clone)]
pub struct LevelPrediction {
    /// F_d (N).
    pub force: f64,
    /// δ (eq. 4).
    pub delta: f64,
    pub none: Prediction,
    pub lppf: Prediction,
    pub nppf: Prediction,
}

/// The design and what it achieves at every level.
#[derive(Debug, Clone)]
pub struct Performance {
    pub setup: Setup,
    pub design: Design,
    pub options: PredictionOptions,
    pub levels: Vec<LevelPrediction>,
}

/// `max |y1|` of a coefficient vector of a PPF system (`dofs` = 1 without control).
fn y1(x: &[f64], harmonics: usize) -> f64 {
    max_abs(x, x.len() / (2 * harmonics + 1), harmonics, 0)
}

/// The main branch, its peaks and every detached branch of `p` under `control`.
pub fn predict_one(
    p: &Normalised,
    control: Control,
    options: &PredictionOptions,
) -> Result<Prediction, PpfError> {
    let frf = options.frf();
    let h = options.harmonics;
    let sys = normalised_system(p, control)?;
    let measure = |x: &[f64]| y1(x, h);
    let main = frequency_response(&sys, &frf, |_| {})?;
    let main_peaks = peaks(&sys, &frf, &main, measure)?;
    let from_rest = main
        .points()
        .iter()
        .map(|pt| Extremum {
            omega: pt.omega,
            amplitude: measure(&pt.x),
        })
        .chain(main_peaks.iter().map(|pk| Extremum {
            omega: pk.omega,
            amplitude: pk.amplitude,
        }))
        .fold(
            Extremum {
                omega: options.omega[0],
                amplitude: 0.0,
            },
            Extremum::max,
        );
    let at_range_end = options
        .omega
        .iter()
        .any(|&w| (w - from_rest.omega).abs() < 1e-12);
    let mut hb = HarmonicBalance::new(&sys, frf.hb)?;
    let mut worst = from_rest;
    let mut found = Vec::new();
    for branch in detached(p, control, &frf, &main, options.probes)? {
        let closed = branch.kind == DetachedKind::Isola;
        let response = branch.response;
        let stable = |i: usize| response.stable(i) == Some(true);
        let branch_peaks = peaks(&sys, &frf, &response, measure)?;
        let mut stable_peaks = Vec::new();
        for pk in &branch_peaks {
            if response.stability.floquet(&mut hb, &pk.x, pk.omega)?.stable {
                stable_peaks.push(pk);
            }
        }
        let max_stable = response
            .points()
            .iter()
            .enumerate()
            .filter(|(i, _)| stable(*i))
            .map(|(_, pt)| Extremum {
                omega: pt.omega,
                amplitude: measure(&pt.x),
            })
            .chain(stable_peaks.iter().map(|pk| Extremum {
                omega: pk.omega,
                amplitude: pk.amplitude,
            }))
            // A bifurcation beside a stable point bounds the stable part: an isola's
            // largest stable response is often at its fold.
            .chain(
                response
                    .bifurcations
                    .iter()
                    .filter(|b| stable(b.after_point) || stable(b.after_point + 1))
                    .map(|b| Extremum {
                        omega: b.omega,
                        amplitude: measure(&b.x),
                    }),
            )
            .reduce(Extremum::max);
        if let Some(m) = max_stable {
            worst = worst.max(m);
        }
        let omegas = response
            .points()
            .iter()
            .map(|pt| pt.omega)
            .chain(branch_peaks.iter().map(|pk| pk.omega))
            .chain(response.bifurcations.iter().map(|b| b.omega));
        let omega_range = [
            omegas.clone().fold(f64::INFINITY, f64::min),
            omegas.fold(f64::NEG_INFINITY, f64::max),
        ];
        found.push(DetachedBranch {
            response,
            omega_range,
            max_stable,
            closed,
        });
    }
    Ok(Prediction {
        control,
        params: *p,
        main,
        peaks: main_peaks,
        from_rest,
        at_range_end,
        detached: found,
        worst,
    })
}

/// The tuned design of `setup` (eq. 11, 14 and β per `options.beta`) and its predicted
/// responses at every excitation level, without control, with the LPPF and with the
/// NPPF. `progress` sees the fraction done.
pub fn predict(
    setup: &Setup,
    options: &PredictionOptions,
    progress: impl FnMut(f64) + Send,
) -> Result<Performance, PpfError> {
    if setup.excitation.levels.is_empty() {
        return Err(PpfError::Config(
            "excitation.levels: the design file needs at least one excitation level".into(),
        ));
    }
    let o = options.omega;
    if !(o[0].is_finite() && o[1].is_finite() && 0.0 < o[0] && o[0] < o[1]) {
        return Err(PpfError::Config(format!(
            "omega: the range must be MIN:MAX with 0 < MIN < MAX, got {}:{}",
            o[0], o[1]
        )));
    }
    let design = Design::from_setup(setup)?;
    let n = &design.normalised;
    let omega_1 = setup.plant.omega_1();
    let levels = design.excitation_levels.clone().unwrap_or_default();
    let params = |delta: f64, control: Control, beta: f64| Normalised {
        omega_1,
        mu: n.mu_opt,
        g: if control == Control::None { 0.0 } else { n.g },
        delta,
        beta: if control == Control::Nppf { beta } else { 0.0 },
        alpha: n.alpha_opt,
        zeta: setup.plant.zeta,
    };
    let frf = options.frf();
    let rules = [n.beta_opt_series, n.beta_opt_exact];
    let beta_max = 4.0 * rules[0].max(rules[1]);
    // Progress in units of one response: three per level, and about thirty for each
    // level's share of a β search. Slot 0 is the robust search, slots `1 + 4 i ..` level
    // `i`'s search and its three responses.
    const SEARCH: f64 = 30.0;
    let search = matches!(options.beta, BetaRule::Optimal | BetaRule::Robust);
    let total = levels.len() as f64 * if search { 3.0 + SEARCH } else { 3.0 };
    let tally = Tally::new(1 + 4 * levels.len(), total, progress);
    let robust = if options.beta == BetaRule::Robust {
        let deltas: Vec<f64> = levels.iter().map(|l| l.delta).collect();
        let share = SEARCH * levels.len() as f64;
        let r = robust_beta_search(
            &params(deltas[0], Control::Nppf, 0.0),
            &deltas,
            &frf,
            beta_max,
            &rules,
            Objective::Worst,
            |step| tally.set(0, step.fraction() * share),
        )?;
        Some(r.beta)
    } else {
        None
    };
    // Levels, and the three controls of a level, are independent: they run in parallel
    // and are collected in order, so the result is the serial one bit for bit.
    let level = |i: usize, level: &Level| -> Result<LevelPrediction, PpfError> {
        let slot = 1 + 4 * i;
        let beta = match options.beta {
            BetaRule::Series => rules[0],
            BetaRule::Exact => rules[1],
            BetaRule::Robust => robust.expect("searched above"),
            BetaRule::Optimal => {
                optimal_beta_search(
                    &params(level.delta, Control::Nppf, 0.0),
                    &frf,
                    beta_max,
                    &rules,
                    Objective::Worst,
                    |step| tally.set(slot, step.fraction() * SEARCH),
                )?
                .beta
            }
        };
        let one = |k: usize, control| {
            let r = predict_one(&params(level.delta, control, beta), control, options);
            tally.set(slot + k, 1.0);
            r
        };
        let token = interrupt::current();
        let one = |k, control| interrupt::within(&token, || one(k, control));
        let (none, (lppf, nppf)) = rayon::join(
            || one(1, Control::None),
            || rayon::join(|| one(2, Control::Lppf), || one(3, Control::Nppf)),
        );
        Ok(LevelPrediction {
            force: level.force,
            delta: level.delta,
            none: none?,
            lppf: lppf?,
            nppf: nppf?,
        })
    };
    let token = interrupt::current();
    let results: Vec<_> = levels
        .par_iter()
        .enumerate()
        .map(|(i, l)| interrupt::within(&token, || level(i, l)))
        .collect();
    let out = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    Ok(Performance {
        setup: setup.clone(),
        design,
        options: *options,
        levels: out,
    })
}

/// One progress callback shared by parallel tasks: each task sets the units it has done in
/// its own slot, and the callback sees the sum over `total`.
struct Tally<F> {
    state: Mutex<(Vec<f64>, F)>,
    total: f64,
}

impl<F: FnMut(f64)> Tally<F> {
    fn new(slots: usize, total: f64, progress: F) -> Self {
        Self {
            state: Mutex::new((vec![0.0; slots], progress)),
            total,
        }
    }

    fn set(&self, slot: usize, units: f64) {
        // A panic elsewhere poisons the lock; progress is cosmetic, so carry on.
        let mut state = self.state.lock().unwrap_or_else(|e| e.into_inner());
        state.0[slot] = units;
        let done: f64 = state.0.iter().sum();
        (state.1)(done / self.total);
    }
}

/// `20 log10(reference / value)`: the reduction in dB of an amplitude.
pub fn reduction_db(reference: f64, value: f64) -> f64 {
    20.0 * (reference / value).log10()
}

/// `summary.json` of `nppf design`: the tuned controllers and, per level, what each
/// achieves, in SI units (receptances `max |x| / F_d` in m/N, frequencies in Hz).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub lppf: LppfSummary,
    pub nppf: NppfSummary,
    pub zeta: f64,
    pub natural_frequency_hz: f64,
    pub omega_range: [f64; 2],
    pub harmonics: usize,
    pub levels: Vec<LevelSummary>,
}

/// The tuned LPPF (eq. 11, 14, 20) and the exact minimax.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LppfSummary {
    pub g: f64,
    pub mu: f64,
    pub alpha: f64,
    pub omega_f_rad_s: f64,
    /// The largest stable g1 (eq. 20 with μ = 1).
    pub g1_max: f64,
    /// `1 − g / g_max`.
    pub stability_margin: f64,
    pub minimax: MinimaxSummary,
    /// The largest level with equal peaks and no larger stable response elsewhere.
    pub largest_equal_peak_force_n: Option<f64>,
}

/// The exact minimax tuning of the LPPF.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MinimaxSummary {
    pub mu: f64,
    pub alpha: f64,
    pub peak: f64,
}

/// The NPPF: the LPPF's μ and α with a cubic term β.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NppfSummary {
    pub g: f64,
    pub mu: f64,
    pub alpha: f64,
    pub omega_f_rad_s: f64,
    /// How β was chosen (the per-level β is in each level's `nppf.beta`).
    pub beta_rule: BetaRule,
    /// Eq. (37).
    pub beta: f64,
    /// The root of eq. (36).
    pub beta_exact: f64,
    /// κ of eq. (3) from eq. (37) and from the root of (36) (eq. 4).
    pub kappa: f64,
    pub kappa_exact: f64,
    pub largest_equal_peak_force_n: Option<f64>,
}

/// One excitation level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LevelSummary {
    pub force_n: f64,
    pub delta: f64,
    pub none: ResponseSummary,
    pub lppf: ResponseSummary,
    pub nppf: ResponseSummary,
}

/// What one controller (or none) gives at one level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResponseSummary {
    /// The NPPF's β at this level (absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beta: Option<f64>,
    /// From rest: the main branch's largest response.
    pub max_receptance_m_per_n: f64,
    pub max_frequency_hz: f64,
    /// The largest response is at an end of the range (a resonance beyond it).
    pub at_range_end: bool,
    /// Against no control, from rest (absent for no control).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_reduction_db: Option<f64>,
    /// Worst case: the largest response over the main branch and every stable part of a
    /// detached branch.
    pub worst_receptance_m_per_n: f64,
    pub worst_frequency_hz: f64,
    /// Against no control's worst case (absent for no control).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub worst_reduction_db: Option<f64>,
    pub equal_peaks: bool,
    pub peaks: Vec<PointSummary>,
    pub bifurcations: Vec<BifurcationSummary>,
    pub isolas: Vec<IsolaSummary>,
}

/// A point of a response.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointSummary {
    pub frequency_hz: f64,
    pub receptance_m_per_n: f64,
}

/// A located bifurcation of the main branch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BifurcationSummary {
    pub kind: &'static str,
    pub frequency_hz: f64,
}

/// A detached branch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IsolaSummary {
    pub frequency_range_hz: [f64; 2],
    /// Its largest stable response (`None` when no part is stable).
    pub max_stable_receptance_m_per_n: Option<f64>,
    pub max_stable_frequency_hz: Option<f64>,
    pub stable: bool,
    /// Closed on itself within the range (an isola) rather than leaving it.
    pub closed: bool,
}

impl ResponseSummary {
    /// The summary of the prediction `p` against no control's `none`, in SI units
    /// (`m_per_n` per unit of normalised `|y1|`, `hz` per unit of Ω).
    pub fn of(p: &Prediction, none: &Prediction, m_per_n: f64, hz: f64) -> Self {
        let controlled = p.control != Control::None;
        ResponseSummary {
            beta: (p.control == Control::Nppf).then_some(p.params.beta),
            max_receptance_m_per_n: p.from_rest.amplitude * m_per_n,
            max_frequency_hz: p.from_rest.omega * hz,
            at_range_end: p.at_range_end,
            peak_reduction_db: controlled
                .then(|| reduction_db(none.from_rest.amplitude, p.from_rest.amplitude)),
            worst_receptance_m_per_n: p.worst.amplitude * m_per_n,
            worst_frequency_hz: p.worst.omega * hz,
            worst_reduction_db: controlled
                .then(|| reduction_db(none.worst.amplitude, p.worst.amplitude)),
            equal_peaks: p.equal_peaks(),
            peaks: p
                .peaks
                .iter()
                .map(|pk| PointSummary {
                    frequency_hz: pk.omega * hz,
                    receptance_m_per_n: pk.amplitude * m_per_n,
                })
                .collect(),
            bifurcations: p
                .main
                .bifurcations
                .iter()
                .map(|b| BifurcationSummary {
                    kind: b.kind.name(),
                    frequency_hz: b.omega * hz,
                })
                .collect(),
            isolas: p
                .detached
                .iter()
                .map(|d| IsolaSummary {
                    frequency_range_hz: [d.omega_range[0] * hz, d.omega_range[1] * hz],
                    max_stable_receptance_m_per_n: d.max_stable.map(|m| m.amplitude * m_per_n),
                    max_stable_frequency_hz: d.max_stable.map(|m| m.omega * hz),
                    stable: d.max_stable.is_some(),
                    closed: d.closed,
                })
                .collect(),
        }
    }
}

impl Performance {
    /// `1 / k_t` (m/N per unit of normalised `|y1|`) and `ω1 / 2π` (Hz per unit of Ω).
    pub fn scales(&self) -> (f64, f64) {
        (
            1.0 / self.setup.plant.k_t(),
            self.setup.plant.omega_1() / std::f64::consts::TAU,
        )
    }

    /// The largest level whose prediction by `pick` has equal peaks.
    fn largest_equal(&self, pick: impl Fn(&LevelPrediction) -> &Prediction) -> Option<f64> {
        self.levels
            .iter()
            .filter(|l| pick(l).equal_peaks())
            .map(|l| l.force)
            .reduce(f64::max)
    }

    /// The summary in SI units.
    pub fn summary(&self) -> Summary {
        let (m_per_n, hz) = self.scales();
        let n = &self.design.normalised;
        let dim = self
            .design
            .dimensional
            .as_ref()
            .expect("a design from a setup has a plant");
        let k_t = self.setup.plant.k_t();
        let response =
            |p: &Prediction, none: &Prediction| ResponseSummary::of(p, none, m_per_n, hz);
        Summary {
            lppf: LppfSummary {
                g: n.g,
                mu: n.mu_opt,
                alpha: n.alpha_opt,
                omega_f_rad_s: dim.omega_f,
                g1_max: n.g_max * k_t * dim.omega_1 * dim.omega_1,
                stability_margin: 1.0 - n.g / n.g_max,
                minimax: MinimaxSummary {
                    mu: n.minimax.mu,
                    alpha: n.minimax.alpha,
                    peak: n.minimax.peak,
                },
                largest_equal_peak_force_n: self.largest_equal(|l| &l.lppf),
            },
            nppf: NppfSummary {
                g: n.g,
                mu: n.mu_opt,
                alpha: n.alpha_opt,
                omega_f_rad_s: dim.omega_f,
                beta_rule: self.options.beta,
                beta: n.beta_opt_series,
                beta_exact: n.beta_opt_exact,
                kappa: dim.kappa_series,
                kappa_exact: dim.kappa_exact,
                largest_equal_peak_force_n: self.largest_equal(|l| &l.nppf),
            },
            zeta: self.setup.plant.zeta,
            natural_frequency_hz: hz,
            omega_range: self.options.omega,
            harmonics: self.options.harmonics,
            levels: self
                .levels
                .iter()
                .map(|l| LevelSummary {
                    force_n: l.force,
                    delta: l.delta,
                    none: response(&l.none, &l.none),
                    lppf: response(&l.lppf, &l.none),
                    nppf: response(&l.nppf, &l.none),
                })
                .collect(),
        }
    }
}
