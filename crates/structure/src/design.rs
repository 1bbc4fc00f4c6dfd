//! The paper's design on one mode of a structure, checked on the whole structure
//! (`nppf design --structure FILE --mode R`).
//!
//! 1. **Tuning** on mode R's modal parameters at the actuator ([`crate::modes`]):
//!    `m1 = m_R`, `k_t = k_R`, `ζ = ζ_R`, the structure's `k3`, the gain `g1` (or
//!    `g1 = g k_R ω_R²` for a target g), then eq. (11), (14), (37)/(36) exactly as
//!    `nppf design` does (`nppf_ppf::tuning::design::Design`). With a separate sensor the
//!    loop gain on mode R is `g1 (cᵀφ_R)/(bᵀφ_R)`, and that is what is tuned.
//! 2. **The single-mode prediction** (`nppf_ppf::performance::predict`), kept beside the
//!    structure's for comparison; its β per level is the NPPF's on the structure too
//!    (for the `optimal` and `robust` rules, the β found on the single-mode model).
//! 3. **The check on the whole structure** ([`crate::closed_loop`]): at every level,
//!    without control, with the LPPF and with the NPPF, the main branch over the
//!    normalised range (Ω in units of ω_R) with its stability, its peaks, and every
//!    detached branch found from the one-term solutions of the single-mode model lifted
//!    onto the structure (the other modes start at rest, Newton brings them in) at the
//!    probe frequencies, so the worst case is over the main branch and every stable
//!    part of a detached branch, as for the single-mode design.
//! 4. **Spillover**: for every other mode up to `max_frequency_hz`, the main branch over
//!    `[f_j / 1.2, 1.2 f_j]`, its largest response from rest with and without control
//!    (no detached-branch search there: the other modes' motion is small and close to
//!    linear at these levels).
//! 5. **Closed-loop stability**: the poles of the linearised loop (the NPPF's
//!    linearisation is the LPPF's), their smallest damping ratio, and the gain `g1` at
//!    which the loop on the structure becomes unstable (for a collocated loop,
//!    `ω_f² / (bᵀ K⁻¹ b)`, below eq. (20)'s single-mode `ω_f² k_R`: the other modes'
//!    static flexibility takes part of the margin).

use nppf_engine::frf::{frequency_response, peaks, FrfOptions};
use nppf_engine::hb::{max_abs, HarmonicBalance};
use nppf_engine::interrupt;
use nppf_engine::isola::{detached_from, DetachedKind};
use nppf_engine::system::MechanicalSystem;
use nppf_ppf::model::{ControllerGain, Excitation, Normalised, Plant, Setup};
use nppf_ppf::one_term::{all_solutions, to_coefficients};
use nppf_ppf::performance::{
    equal_peaks, predict, reduction_db, BetaRule, DetachedBranch, Extremum, LevelSummary,
    LppfSummary, MinimaxSummary, NppfSummary, Performance, PointSummary, Prediction,
    PredictionOptions, ResponseSummary, Summary,
};
use nppf_ppf::system::Control;
use nppf_ppf::tuning::design::Design;
use rayon::prelude::*;
use serde::Serialize;

use crate::closed_loop::{LinearLoop, LoopController, ModalModel, Pole};
use crate::error::StructureError;
use crate::structure::{Gain, Structure};

/// Newton iterations refining a lifted one-term solution on the structure.
const REFINE_ITERATIONS: usize = 40;

/// Half-width factor of each spillover window: `[f_j / SPILLOVER_WINDOW, f_j × it]`.
pub const SPILLOVER_WINDOW: f64 = 1.2;

/// Options of [`design_structure`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StructureOptions {
    /// The targeted mode R, from 1.
    pub mode: usize,
    /// Harmonics, normalised range (Ω in units of ω_R), β rule, probes.
    pub prediction: PredictionOptions,
    /// The top of the spillover range (Hz); `None`: 1.2 × the frequency of mode
    /// `max(3, R + 2)` (or of the last mode).
    pub max_frequency_hz: Option<f64>,
    /// Modes up to this factor times the highest frequency analysed are kept in the
    /// modal model (with the static correction for the rest).
    pub model_factor: f64,
    /// Whether the static correction is added ([`crate::closed_loop`]).
    pub static_correction: bool,
}

impl Default for StructureOptions {
    fn default() -> Self {
        Self {
            mode: 1,
            prediction: PredictionOptions::default(),
            max_frequency_hz: None,
            model_factor: 3.0,
            static_correction: true,
        }
    }
}

/// One controller's response at one level on the structure: the main branch (with its
/// detached branches) around mode R.
#[derive(Debug, Clone)]
pub struct StructureLevel {
    pub force: f64,
    pub delta: f64,
    pub none: Prediction,
    pub lppf: Prediction,
    pub nppf: Prediction,
}

/// The design and its check (module docs); `summary` is what is written out.
#[derive(Debug, Clone)]
pub struct StructureDesign {
    pub summary: StructureSummary,
    pub model: ModalModel,
    pub levels: Vec<StructureLevel>,
    /// The single-mode prediction of the same design.
    pub sdof: Performance,
    pub options: StructureOptions,
    /// The gain g1 of the filter acting on the structure (the file's, or from its g).
    pub g1: f64,
}

/// `summary.json` of `nppf design --structure`: the keys of `nppf design`'s summary
/// (controllers, per-level responses at the actuator, SI units) for the structure, and
/// the structure's own: modal data, closed-loop stability, spillover, and the
/// single-mode design's summary beside it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StructureSummary {
    /// The targeted mode, from 1.
    pub mode: usize,
    pub lppf: LppfSummary,
    pub nppf: NppfSummary,
    /// ζ_R of the targeted mode.
    pub zeta: f64,
    /// f_R (Hz).
    pub natural_frequency_hz: f64,
    pub omega_range: [f64; 2],
    pub harmonics: usize,
    /// Responses at the actuator around mode R, on the whole structure.
    pub levels: Vec<LevelSummary>,
    /// Every pole of the linearised loop with the LPPF (and so the NPPF) in the open
    /// left half-plane.
    pub closed_loop_stable: bool,
    pub closed_loop: ClosedLoopSummary,
    pub spillover: Vec<SpilloverSummary>,
    pub structure: StructureInfo,
    /// The same design predicted on the single-mode model (`nppf design`'s summary).
    pub single_mode: Summary,
    /// The frequency (Hz) mode R was tuned to: f_R, or with filters already in place
    /// (several target modes) the closed-loop pole's.
    pub tuning_frequency_hz: f64,
    /// The modes (from 1) of the other filters in place in the check.
    pub other_filters: Vec<usize>,
}

/// The structure and its reduced model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StructureInfo {
    pub dofs: usize,
    pub collocated: bool,
    /// Every mode's natural frequency (Hz).
    pub natural_frequencies_hz: Vec<f64>,
    /// Modal mass and stiffness of each mode at the actuator (`None` at a node).
    pub modal_mass: Vec<Option<f64>>,
    pub modal_stiffness: Vec<Option<f64>>,
    pub damping_ratios: Vec<f64>,
    /// `cᵀ K⁻¹ b` (m/N).
    pub static_flexibility_m_per_n: Option<f64>,
    /// The modes of the modal model, from 1.
    pub modes_in_model: Vec<usize>,
    /// The static correction's pseudo-frequency (Hz), when it is in the model.
    pub static_correction_hz: Option<f64>,
}

/// The linearised closed loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClosedLoopSummary {
    pub min_damping_ratio: f64,
    pub poles: Vec<Pole>,
    /// The structure alone: smallest damping ratio.
    pub open_loop_min_damping_ratio: f64,
    /// The gain at which the loop on the structure becomes unstable.
    pub g1_max: Option<f64>,
    /// Eq. (20)'s single-mode limit `ω_f² k_R` (collocated), for comparison.
    pub g1_max_single_mode: f64,
}

/// One other mode's peak with and without control.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpilloverSummary {
    /// From 1.
    pub mode: usize,
    pub frequency_hz: f64,
    pub levels: Vec<SpilloverLevel>,
}

/// A spillover mode at one level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpilloverLevel {
    pub force_n: f64,
    pub none: PointSummary,
    pub lppf: PointSummary,
    pub nppf: PointSummary,
    /// `20 log10(none / controlled)` (negative: the controller amplifies the mode).
    pub lppf_reduction_db: f64,
    pub nppf_reduction_db: f64,
}

/// `max |y1|` (DOF 0, the actuator displacement) of a coefficient vector.
fn y1(x: &[f64], harmonics: usize) -> f64 {
    max_abs(x, x.len() / (2 * harmonics + 1), harmonics, 0)
}

fn frf_options(options: &PredictionOptions, omega: [f64; 2], skip_stability: bool) -> FrfOptions {
    FrfOptions {
        skip_stability,
        ..FrfOptions::over(options.harmonics, omega)
    }
}

/// The largest response from rest of a main branch: its points and refined peaks.
fn from_rest(
    sys: &MechanicalSystem,
    frf: &FrfOptions,
    main: &nppf_engine::frf::FrequencyResponse,
    h: usize,
) -> Result<(Vec<nppf_engine::frf::Peak>, Extremum), StructureError> {
    let measure = |x: &[f64]| y1(x, h);
    let pk = peaks(sys, frf, main, measure)?;
    let best = main
        .points()
        .iter()
        .map(|pt| Extremum {
            omega: pt.omega,
            amplitude: measure(&pt.x),
        })
        .chain(pk.iter().map(|p| Extremum {
            omega: p.omega,
            amplitude: p.amplitude,
        }))
        .fold(
            Extremum {
                omega: frf.continuation.omega_start,
                amplitude: 0.0,
            },
            |a, b| if b.amplitude > a.amplitude { b } else { a },
        );
    Ok((pk, best))
}

/// The response of `sys` (the structure under `control`) around mode R: main branch,
/// peaks and detached branches from the lifted one-term solutions of `sdof` (the
/// single-mode model of the same level and controller, its filter state put on DOF
/// `filter_dof`, the other DOFs at rest); the same reading as
/// `nppf_ppf::performance::predict_one` for the single-mode model.
fn predict_on_structure(
    sys: &MechanicalSystem,
    filter_dof: usize,
    sdof: &Normalised,
    control: Control,
    options: &PredictionOptions,
) -> Result<Prediction, StructureError> {
    let frf = frf_options(options, options.omega, false);
    let h = options.harmonics;
    let n = sys.dofs();
    let measure = |x: &[f64]| y1(x, h);
    let main = frequency_response(sys, &frf, |_| {})?;
    let (main_peaks, best) = from_rest(sys, &frf, &main, h)?;
    let at_range_end = options
        .omega
        .iter()
        .any(|&w| (w - best.omega).abs() < 1e-12);
    let ns = if control == Control::None { 1 } else { 2 };
    let branches = detached_from(sys, &frf, &main, options.probes, |corrector, omega, _| {
        Ok(all_solutions(sdof, control, omega)
            .into_iter()
            .filter_map(|(a, b)| {
                let small = to_coefficients(a, b, control, h);
                let mut x = vec![0.0; n * (2 * h + 1)];
                for c in 0..2 * h + 1 {
                    x[c * n] = small[c * ns];
                    if ns == 2 {
                        x[c * n + filter_dof] = small[c * ns + 1];
                    }
                }
                corrector
                    .solve_fixed_omega(&mut x, omega, REFINE_ITERATIONS)
                    .is_ok()
                    .then_some(x)
            })
            .collect())
    })?;
    let mut hb = HarmonicBalance::new(sys, frf.hb)?;
    let mut worst = best;
    let mut found = Vec::new();
    for branch in branches {
        let closed = branch.kind == DetachedKind::Isola;
        let response = branch.response;
        let stable = |i: usize| response.stable(i) == Some(true);
        let branch_peaks = peaks(sys, &frf, &response, measure)?;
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
            .reduce(|a, b| if b.amplitude > a.amplitude { b } else { a });
        if let Some(m) = max_stable {
            if m.amplitude > worst.amplitude {
                worst = m;
            }
        }
        let omegas: Vec<f64> = response
            .points()
            .iter()
            .map(|pt| pt.omega)
            .chain(branch_peaks.iter().map(|pk| pk.omega))
            .chain(response.bifurcations.iter().map(|b| b.omega))
            .collect();
        let omega_range = [
            omegas.iter().copied().fold(f64::INFINITY, f64::min),
            omegas.iter().copied().fold(f64::NEG_INFINITY, f64::max),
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
        params: *sdof,
        main,
        peaks: main_peaks,
        from_rest: best,
        at_range_end,
        detached: found,
        worst,
    })
}

/// The design of `structure` for `options.mode` and its check on the whole structure
/// (module docs). `progress` sees the fraction done.
pub fn design_structure(
    structure: &Structure,
    options: &StructureOptions,
    progress: impl FnMut(f64) + Send,
) -> Result<StructureDesign, StructureError> {
    design_structure_with(structure, options, &[], &[], progress)
}

/// A filter designed for one mode, in its LPPF and NPPF forms (the NPPF's κ from the
/// β rule's eq. 37 or root of eq. 36).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Filter {
    /// The mode it is tuned to, from 1.
    pub mode: usize,
    pub lppf: LoopController,
    pub nppf: LoopController,
}

/// [`design_structure`] with filters for other modes: `tuned_with` in place while mode R
/// is identified and tuned, `others` in place (LPPF beside the LPPF, NPPF beside the
/// NPPF) in every check.
pub fn design_structure_with(
    structure: &Structure,
    options: &StructureOptions,
    tuned_with: &[Filter],
    others: &[Filter],
    mut progress: impl FnMut(f64) + Send,
) -> Result<StructureDesign, StructureError> {
    let nm = structure.modes.len();
    if options.mode == 0 || options.mode > nm {
        return Err(StructureError::invalid(format!(
            "mode: must be from 1 to {nm} (the structure's modes), got {}",
            options.mode
        )));
    }
    if structure.levels.is_empty() {
        return Err(StructureError::invalid(
            "excitation.levels: the structure file needs at least one excitation level",
        ));
    }
    if !(options.model_factor.is_finite() && options.model_factor >= 1.0) {
        return Err(StructureError::invalid(format!(
            "model_factor: must be at least 1, got {}",
            options.model_factor
        )));
    }
    let r = options.mode - 1;
    if structure.modes.has_rigid_body_mode() {
        return Err(StructureError::invalid(
            "stiffness: the structure has a rigid-body mode (a singular stiffness): the design needs a supported structure",
        ));
    }
    if !(structure.modes.omega[r] > 0.0) {
        return Err(StructureError::invalid(format!(
            "mode: mode {} is a rigid-body mode (zero frequency): nothing to tune",
            options.mode
        )));
    }
    let at = structure.at_actuator(r);
    let Some(k_r) = at.modal_stiffness else {
        return Err(StructureError::invalid(format!(
            "mode: mode {} has a node at the actuator: it cannot be controlled from there",
            options.mode
        )));
    };
    let ratio = structure.at_sensor(r).participation / at.participation;
    if !(ratio > 0.0 && ratio.is_finite()) {
        return Err(StructureError::invalid(format!(
            "sensor: mode {} moves the sensor {} the actuator: a positive position feedback needs them in phase",
            options.mode,
            if ratio == 0.0 { "not at all (a node), unlike" } else { "in antiphase with" }
        )));
    }
    let omega_r = structure.modes.omega[r];
    let zeta = structure.modes.damping_ratio(r, &structure.damping);
    if !(zeta > 0.0) {
        return Err(StructureError::invalid(format!(
            "damping: design needs a damped mode {} (zeta > 0; the test bed has 0.01), got {zeta}: \
             undamped, the uncontrolled response is unbounded at its resonance",
            options.mode
        )));
    }
    // Frequencies analysed: the main range and the spillover modes.
    let f = structure.natural_frequencies_hz();
    let f_max = match options.max_frequency_hz {
        Some(v) if v.is_finite() && v > 0.0 => v,
        Some(v) => {
            return Err(StructureError::invalid(format!(
                "max_frequency_hz: must be a finite positive number, got {v}"
            )))
        }
        None => SPILLOVER_WINDOW * f[(r + 1).max(2).min(nm - 1)],
    };
    let spill: Vec<usize> = (0..nm)
        .filter(|&j| j != r && f[j] <= f_max && f[j] > 0.0)
        .collect();
    let top = (options.prediction.omega[1] * omega_r)
        .max(f_max * std::f64::consts::TAU * SPILLOVER_WINDOW);
    let model = ModalModel::new(
        structure,
        r,
        options.model_factor * top,
        options.static_correction,
    )?;

    // With filters already in place (several target modes, designed in turn), mode R is
    // identified on the structure with them: its frequency is the closed-loop pole's, its
    // modal stiffness at the actuator the structure's (they hardly change it).
    let in_place: Vec<LoopController> = tuned_with.iter().map(|f| f.lppf).collect();
    let omega_tune = if in_place.is_empty() {
        omega_r
    } else {
        let poles = model.linear_loop(&in_place)?.poles;
        std::f64::consts::TAU
            * poles
                .iter()
                .map(|p| p.frequency_hz)
                .min_by(|x, y| {
                    let d = |v: f64| (v * std::f64::consts::TAU / omega_r).ln().abs();
                    d(*x).total_cmp(&d(*y))
                })
                .unwrap_or(omega_r / std::f64::consts::TAU)
    };
    let m_r = k_r / (omega_tune * omega_tune);
    // The loop gain on mode R is g1 × ratio; that is what eq. (4) normalises.
    let (g1, g1_tuned) = match structure.gain {
        None => {
            return Err(StructureError::invalid(
                "controller: missing; a design needs [controller] with g1 or g",
            ))
        }
        Some(Gain::G1(g1)) => (g1, g1 * ratio),
        Some(Gain::G(g)) => {
            let t = g * k_r * omega_tune * omega_tune;
            (t / ratio, t)
        }
    };
    let setup = Setup {
        plant: Plant::new(m_r, k_r, 0.0, structure.k3, zeta)?,
        controller: ControllerGain { g1: g1_tuned },
        excitation: Excitation::new(structure.levels.clone())?,
    };
    let design = Design::from_setup(&setup)?;
    let nd = &design.normalised;
    let dim = design
        .dimensional
        .clone()
        .expect("a design from a setup has a plant");

    let levels = design.excitation_levels.clone().unwrap_or_default();
    let total = (levels.len() * (3 + 3 * spill.len())) as f64 + 3.0 * levels.len() as f64;
    let mut done = 0.0;
    // The single-mode prediction first: its β per level is the NPPF's.
    let sdof = predict(&setup, &options.prediction, |x| {
        progress(x * 3.0 * levels.len() as f64 / total)
    })?;
    done += 3.0 * levels.len() as f64;
    let tally = std::sync::Mutex::new((done, progress));
    let step = || {
        let mut t = tally.lock().unwrap_or_else(|e| e.into_inner());
        t.0 += 1.0;
        let fraction = t.0 / total;
        (t.1)(fraction);
    };
    let controller = |control: Control, beta: f64| -> Vec<LoopController> {
        if control == Control::None {
            return Vec::new();
        }
        let own = LoopController {
            g1,
            omega_f: dim.omega_f,
            alpha: nd.alpha_opt,
            kappa: if control == Control::Nppf {
                setup.plant.kappa(beta)
            } else {
                0.0
            },
        };
        std::iter::once(own)
            .chain(others.iter().map(|f| {
                if control == Control::Nppf {
                    f.nppf
                } else {
                    f.lppf
                }
            }))
            .collect()
    };
    // The linear loop first: a controller that destabilises it has no response to
    // predict, so no reduction is reported (the loop's poles say why).
    let lin_ctl = controller(Control::Lppf, 0.0);
    let closed: LinearLoop = model.linear_loop(&lin_ctl)?;
    let open = model.linear_loop(&[])?;
    let g1_max = model.g1_limit(&lin_ctl)?;
    if !closed.stable {
        use nppf_engine::text::num;
        let worst = closed
            .poles
            .iter()
            .min_by(|a, b| a.damping_ratio.total_cmp(&b.damping_ratio));
        return Err(StructureError::Unstable(format!(
            "mode {}: the closed loop is unstable with the LPPF designed on it (g1 = {} N/m: \
             a pole at {} Hz with the damping ratio {}), so no response or reduction is \
             reported; {}",
            options.mode,
            num(g1),
            worst.map_or("-".into(), |p| num(p.frequency_hz)),
            worst.map_or("-".into(), |p| num(p.damping_ratio)),
            match g1_max {
                Some(m) if m > 0.0 => format!(
                    "it is stable below g1 = {} N/m: give a smaller controller.g1 or g",
                    num(m)
                ),
                _ => "it is unstable at any gain of this filter (another mode's spillover): \
                      choose another mode or move the sensor"
                    .into(),
            }
        )));
    }
    let m_per_n = model.receptance_scale();
    let hz = model.hz_scale();
    // The levels are independent: in parallel (rayon), each level's responses in order,
    // so the results are bit-identical to one thread's.
    let token = interrupt::current();
    let per_level = levels
        .par_iter()
        .enumerate()
        .map(|(li, level)| {
            interrupt::within(&token, || -> Result<_, StructureError> {
                let beta = sdof.levels[li].nppf.params.beta;
                let run = |control: Control| -> Result<Prediction, StructureError> {
                    let params = Normalised {
                        omega_1: omega_r,
                        mu: dim.omega_f / omega_r,
                        g: if control == Control::None { 0.0 } else { nd.g },
                        delta: level.delta,
                        beta: if control == Control::Nppf { beta } else { 0.0 },
                        alpha: nd.alpha_opt,
                        zeta,
                    };
                    let sys =
                        model.system(structure.k3, level.force, &controller(control, beta))?;
                    let p = predict_on_structure(
                        &sys,
                        model.structure_dofs(),
                        &params,
                        control,
                        &options.prediction,
                    );
                    step();
                    p
                };
                let predicted = StructureLevel {
                    force: level.force,
                    delta: level.delta,
                    none: run(Control::None)?,
                    lppf: run(Control::Lppf)?,
                    nppf: run(Control::Nppf)?,
                };
                let mut spills = Vec::with_capacity(spill.len());
                for &j in &spill {
                    let wj = structure.modes.omega[j] / omega_r;
                    let window = [wj / SPILLOVER_WINDOW, wj * SPILLOVER_WINDOW];
                    let frf = frf_options(&options.prediction, window, true);
                    let peak = |control: Control| -> Result<PointSummary, StructureError> {
                        let sys =
                            model.system(structure.k3, level.force, &controller(control, beta))?;
                        let main = frequency_response(&sys, &frf, |_| {})?;
                        let (_, best) = from_rest(&sys, &frf, &main, options.prediction.harmonics)?;
                        step();
                        Ok(PointSummary {
                            frequency_hz: best.omega * hz,
                            receptance_m_per_n: best.amplitude * m_per_n,
                        })
                    };
                    let (none, lppf, nppf) = (
                        peak(Control::None)?,
                        peak(Control::Lppf)?,
                        peak(Control::Nppf)?,
                    );
                    spills.push(SpilloverLevel {
                        force_n: level.force,
                        lppf_reduction_db: reduction_db(
                            none.receptance_m_per_n,
                            lppf.receptance_m_per_n,
                        ),
                        nppf_reduction_db: reduction_db(
                            none.receptance_m_per_n,
                            nppf.receptance_m_per_n,
                        ),
                        none,
                        lppf,
                        nppf,
                    });
                }
                Ok((predicted, spills))
            })
        })
        .collect::<Vec<_>>();
    let mut out = Vec::with_capacity(levels.len());
    let mut spill_levels: Vec<Vec<SpilloverLevel>> = vec![Vec::new(); spill.len()];
    for result in per_level {
        let (predicted, spills) = result?;
        out.push(predicted);
        for (si, s) in spills.into_iter().enumerate() {
            spill_levels[si].push(s);
        }
    }

    let largest = |pick: fn(&StructureLevel) -> &Prediction| {
        out.iter()
            .filter(|l| {
                let p = pick(l);
                let pk: Vec<f64> = p.peaks.iter().map(|x| x.amplitude).collect();
                equal_peaks(&pk, p.worst.amplitude)
            })
            .map(|l| l.force)
            .reduce(f64::max)
    };
    let summary = StructureSummary {
        mode: options.mode,
        lppf: LppfSummary {
            g: nd.g,
            mu: nd.mu_opt,
            alpha: nd.alpha_opt,
            omega_f_rad_s: dim.omega_f,
            // Finite conventions for the shared summary keys: stable at every gain tried
            // (2⁴⁰ g1): that bound and a margin of 1; unstable at any gain of this
            // filter (another destabilises the loop): 0 and −1 (closed_loop.g1_max says
            // which).
            g1_max: g1_max.unwrap_or(g1 * 2f64.powi(40)),
            stability_margin: match g1_max {
                None => 1.0,
                Some(m) if m > 0.0 => 1.0 - g1 / m,
                Some(_) => -1.0,
            },
            minimax: MinimaxSummary {
                mu: nd.minimax.mu,
                alpha: nd.minimax.alpha,
                peak: nd.minimax.peak,
            },
            largest_equal_peak_force_n: largest(|l| &l.lppf),
        },
        nppf: NppfSummary {
            g: nd.g,
            mu: nd.mu_opt,
            alpha: nd.alpha_opt,
            omega_f_rad_s: dim.omega_f,
            beta_rule: options.prediction.beta,
            beta: nd.beta_opt_series,
            beta_exact: nd.beta_opt_exact,
            kappa: dim.kappa_series,
            kappa_exact: dim.kappa_exact,
            largest_equal_peak_force_n: largest(|l| &l.nppf),
        },
        zeta,
        natural_frequency_hz: hz,
        omega_range: options.prediction.omega,
        harmonics: options.prediction.harmonics,
        levels: out
            .iter()
            .map(|l| LevelSummary {
                force_n: l.force,
                delta: l.delta,
                none: ResponseSummary::of(&l.none, &l.none, m_per_n, hz),
                lppf: ResponseSummary::of(&l.lppf, &l.none, m_per_n, hz),
                nppf: ResponseSummary::of(&l.nppf, &l.none, m_per_n, hz),
            })
            .collect(),
        closed_loop_stable: closed.stable,
        closed_loop: ClosedLoopSummary {
            min_damping_ratio: closed.min_damping_ratio,
            poles: closed.poles.clone(),
            open_loop_min_damping_ratio: open.min_damping_ratio,
            g1_max,
            g1_max_single_mode: dim.omega_f * dim.omega_f * k_r / ratio,
        },
        spillover: spill
            .iter()
            .zip(spill_levels)
            .map(|(&j, levels)| SpilloverSummary {
                mode: j + 1,
                frequency_hz: f[j],
                levels,
            })
            .collect(),
        structure: StructureInfo {
            dofs: structure.dofs(),
            collocated: structure.collocated(),
            natural_frequencies_hz: f.clone(),
            modal_mass: (0..nm)
                .map(|j| structure.at_actuator(j).modal_mass)
                .collect(),
            modal_stiffness: (0..nm)
                .map(|j| structure.at_actuator(j).modal_stiffness)
                .collect(),
            damping_ratios: structure.modes.damping_ratios(&structure.damping),
            static_flexibility_m_per_n: structure.static_flexibility(),
            modes_in_model: model.kept.iter().map(|j| j + 1).collect(),
            static_correction_hz: model.correction_omega.map(|w| w / std::f64::consts::TAU),
        },
        single_mode: sdof.summary(),
        tuning_frequency_hz: omega_tune / std::f64::consts::TAU,
        other_filters: others.iter().map(|f| f.mode).collect(),
    };
    Ok(StructureDesign {
        summary,
        model,
        levels: out,
        sdof,
        options: *options,
        g1,
    })
}

impl StructureDesign {
    /// The structure's responses in the container of the single-mode design
    /// ([`Performance`]: the same plots and CSV apply). Its scales are the structure's:
    /// `1 / k_R` and `ω_R / 2π`, since the setup is mode R's plant.
    pub fn as_performance(&self) -> Performance {
        Performance {
            setup: self.sdof.setup.clone(),
            design: self.sdof.design.clone(),
            options: self.options.prediction,
            levels: self
                .levels
                .iter()
                .map(|l| nppf_ppf::performance::LevelPrediction {
                    force: l.force,
                    delta: l.delta,
                    none: l.none.clone(),
                    lppf: l.lppf.clone(),
                    nppf: l.nppf.clone(),
                })
                .collect(),
        }
    }
}

impl StructureSummary {
    /// The keys `nppf design` reports, as its [`Summary`], for the structure.
    pub fn as_summary(&self) -> Summary {
        Summary {
            lppf: self.lppf.clone(),
            nppf: self.nppf.clone(),
            zeta: self.zeta,
            natural_frequency_hz: self.natural_frequency_hz,
            omega_range: self.omega_range,
            harmonics: self.harmonics,
            levels: self.levels.clone(),
        }
    }
}

/// Several target modes (`--mode 1,2`): one filter per mode, tuned in the order given,
/// each on the structure with the filters before it in place ([`design_structure_with`]'s
/// `tuned_with`); then every target's check on the whole structure with all the filters
/// in place. β follows `options.prediction.beta`, which must be `series` or `exact`
/// here (a level-dependent β has no single filter to leave in place).
pub fn design_structure_modes(
    structure: &Structure,
    modes: &[usize],
    options: &StructureOptions,
    mut progress: impl FnMut(f64) + Send,
) -> Result<Vec<StructureDesign>, StructureError> {
    if modes.is_empty() {
        return Err(StructureError::invalid("mode: give at least one mode"));
    }
    for (i, m) in modes.iter().enumerate() {
        if modes[..i].contains(m) {
            return Err(StructureError::invalid(format!(
                "mode: mode {m} is given twice"
            )));
        }
    }
    let with = |mode: usize| StructureOptions { mode, ..*options };
    if modes.len() == 1 {
        return Ok(vec![design_structure(
            structure,
            &with(modes[0]),
            progress,
        )?]);
    }
    let series = match options.prediction.beta {
        BetaRule::Series => true,
        BetaRule::Exact => false,
        other => {
            return Err(StructureError::invalid(format!(
                "beta: `{}` gives a level-dependent filter; with several modes use series or exact",
                other.name()
            )))
        }
    };
    // The tuning of each filter in turn: cheap (no response is computed).
    let mut filters: Vec<Filter> = Vec::with_capacity(modes.len());
    for &m in modes {
        let t = tune_filter(structure, &with(m), &filters, series)?;
        filters.push(t);
    }
    let n = modes.len() as f64;
    let mut out = Vec::with_capacity(modes.len());
    for (k, &m) in modes.iter().enumerate() {
        let others: Vec<Filter> = filters
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != k)
            .map(|(_, f)| *f)
            .collect();
        out.push(design_structure_with(
            structure,
            &with(m),
            &filters[..k],
            &others,
            |x| progress((k as f64 + x) / n),
        )?);
    }
    Ok(out)
}

/// The filter of mode `options.mode` tuned with `in_place` in place (the tuning part of
/// [`design_structure_with`], no response computed).
fn tune_filter(
    structure: &Structure,
    options: &StructureOptions,
    in_place: &[Filter],
    series: bool,
) -> Result<Filter, StructureError> {
    // The tuning read back from a design run on one level with one harmonic, one probe
    // and no spillover: a fraction of a second.
    let quick = StructureOptions {
        prediction: PredictionOptions {
            harmonics: 1,
            probes: 1,
            ..options.prediction
        },
        max_frequency_hz: Some(f64::MIN_POSITIVE),
        ..*options
    };
    let mut light = structure.clone();
    light.levels.truncate(1);
    let d = design_structure_with(&light, &quick, in_place, &[], |_| {})?;
    let s = &d.summary;
    let lppf = LoopController {
        g1: d.g1,
        omega_f: s.lppf.omega_f_rad_s,
        alpha: s.lppf.alpha,
        kappa: 0.0,
    };
    Ok(Filter {
        mode: options.mode,
        lppf,
        nppf: LoopController {
            kappa: if series {
                s.nppf.kappa
            } else {
                s.nppf.kappa_exact
            },
            ..lppf
        },
    })
}
