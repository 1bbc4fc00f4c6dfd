//! DOP853: the explicit Runge–Kutta method of order 8 of Dormand and Prince with embedded
//! error estimators of orders 5 and 3, step-size control and a continuous extension of
//! order 7.
//!
//! Source of the method, the coefficients and the controller: E. Hairer, S. P. Nørsett,
//! G. Wanner, *Solving Ordinary Differential Equations I: Nonstiff Problems*, 2nd ed.,
//! Springer 1993, section II.10 (DOP853, its error estimate and dense output) and
//! section II.4 (starting step size, step-size control); the coefficients, to 30 digits,
//! are the ones the authors published with their Fortran code DOP853. This is an
//! independent implementation; its tests check the coefficients against the quadrature
//! conditions and the observed order of convergence.

// The coefficients keep all the digits of their source.
#![allow(clippy::excessive_precision)]

use super::OdeSystem;
use crate::EngineError;

/// Nodes `c_i` of the 16 stages (stages 13–16 are used by the error estimate's FSAL
/// evaluation and by the continuous extension).
const C: [f64; 16] = [
    0.0,
    0.526001519587677318785587544488e-1,
    0.789002279381515978178381316732e-1,
    0.118350341907227396726757197510,
    0.281649658092772603273242802490,
    0.333333333333333333333333333333,
    0.25,
    0.307692307692307692307692307692,
    0.651282051282051282051282051282,
    0.6,
    0.857142857142857142857142857142,
    1.0,
    1.0,
    0.1,
    0.2,
    0.777777777777777777777777777778,
];

/// Non-zero entries `(j, a_ij)` of the Runge–Kutta matrix, row `i` per stage (0-based).
const A: [&[(usize, f64)]; 16] = [
    &[],
    &[(0, 5.26001519587677318785587544488e-2)],
    &[
        (0, 1.97250569845378994544595329183e-2),
        (1, 5.91751709536136983633785987549e-2),
    ],
    &[
        (0, 2.95875854768068491816892993775e-2),
        (2, 8.87627564304205475450678981324e-2),
    ],
    &[
        (0, 2.41365134159266685502369798665e-1),
        (2, -8.84549479328286085344864962717e-1),
        (3, 9.24834003261792003115737966543e-1),
    ],
    &[
        (0, 3.7037037037037037037037037037e-2),
        (3, 1.70828608729473871279604482173e-1),
        (4, 1.25467687566822425016691814123e-1),
    ],
    &[
        (0, 3.7109375e-2),
        (3, 1.70252211019544039314978060272e-1),
        (4, 6.02165389804559606850219397283e-2),
        (5, -1.7578125e-2),
    ],
    &[
        (0, 3.70920001185047927108779319836e-2),
        (3, 1.70383925712239993810214054705e-1),
        (4, 1.07262030446373284651809199168e-1),
        (5, -1.53194377486244017527936158236e-2),
        (6, 8.27378916381402288758473766002e-3),
    ],
    &[
        (0, 6.24110958716075717114429577812e-1),
        (3, -3.36089262944694129406857109825),
        (4, -8.68219346841726006818189891453e-1),
        (5, 2.75920996994467083049415600797e1),
        (6, 2.01540675504778934086186788979e1),
        (7, -4.34898841810699588477366255144e1),
    ],
    &[
        (0, 4.77662536438264365890433908527e-1),
        (3, -2.48811461997166764192642586468),
        (4, -5.90290826836842996371446475743e-1),
        (5, 2.12300514481811942347288949897e1),
        (6, 1.52792336328824235832596922938e1),
        (7, -3.32882109689848629194453265587e1),
        (8, -2.03312017085086261358222928593e-2),
    ],
    &[
        (0, -9.3714243008598732571704021658e-1),
        (3, 5.18637242884406370830023853209),
        (4, 1.09143734899672957818500254654),
        (5, -8.14978701074692612513997267357),
        (6, -1.85200656599969598641566180701e1),
        (7, 2.27394870993505042818970056734e1),
        (8, 2.49360555267965238987089396762),
        (9, -3.0467644718982195003823669022),
    ],
    &[
        (0, 2.27331014751653820792359768449),
        (3, -1.05344954667372501984066689879e1),
        (4, -2.00087205822486249909675718444),
        (5, -1.79589318631187989172765950534e1),
        (6, 2.79488845294199600508499808837e1),
        (7, -2.85899827713502369474065508674),
        (8, -8.87285693353062954433549289258),
        (9, 1.23605671757943030647266201528e1),
        (10, 6.43392746015763530355970484046e-1),
    ],
    // Stage 13 is f(t + h, y_{n+1}), the first stage of the next step (FSAL).
    &[
        (0, 5.42937341165687622380535766363e-2),
        (5, 4.45031289275240888144113950566),
        (6, 1.89151789931450038304281599044),
        (7, -5.8012039600105847814672114227),
        (8, 3.1116436695781989440891606237e-1),
        (9, -1.52160949662516078556178806805e-1),
        (10, 2.01365400804030348374776537501e-1),
        (11, 4.47106157277725905176885569043e-2),
    ],
    &[
        (0, 5.61675022830479523392909219681e-2),
        (6, 2.53500210216624811088794765333e-1),
        (7, -2.46239037470802489917441475441e-1),
        (8, -1.24191423263816360469010140626e-1),
        (9, 1.5329179827876569731206322685e-1),
        (10, 8.20105229563468988491666602057e-3),
        (11, 7.56789766054569976138603589584e-3),
        (12, -8.298e-3),
    ],
    &[
        (0, 3.18346481635021405060768473261e-2),
        (5, 2.83009096723667755288322961402e-2),
        (6, 5.35419883074385676223797384372e-2),
        (7, -5.49237485713909884646569340306e-2),
        (10, -1.08347328697249322858509316994e-4),
        (11, 3.82571090835658412954920192323e-4),
        (12, -3.40465008687404560802977114492e-4),
        (13, 1.41312443674632500278074618366e-1),
    ],
    &[
        (0, -4.28896301583791923408573538692e-1),
        (5, -4.69762141536116384314449447206),
        (6, 7.68342119606259904184240953878),
        (7, 4.06898981839711007970213554331),
        (8, 3.56727187455281109270669543021e-1),
        (12, -1.39902416515901462129418009734e-3),
        (13, 2.9475147891527723389556272149),
        (14, -9.15095847217987001081870187138),
    ],
];

/// Weights `b_i` of the 8th-order solution (the same as row 13 of `A`).
const B: &[(usize, f64)] = A[12];

/// Weights `b_i − b̂_i` of the 5th-order error estimator.
const ER5: [(usize, f64); 8] = [
    (0, 0.1312004499419488073250102996e-1),
    (5, -0.1225156446376204440720569753e1),
    (6, -0.4957589496572501915214079952),
    (7, 0.1664377182454986536961530415e1),
    (8, -0.3503288487499736816886487290),
    (9, 0.3341791187130174790297318841),
    (10, 0.8192320648511571246570742613e-1),
    (11, -0.2235530786388629525884427845e-1),
];

/// Weights of the 3rd-order solution used by the second error estimator.
const BHH: [(usize, f64); 3] = [
    (0, 0.244094488188976377952755905512),
    (8, 0.733846688281611857341361741547),
    (11, 0.220588235294117647058823529412e-1),
];

/// Coefficients of the four highest terms of the continuous extension, over stages
/// 1, 6–16 (0-based 0, 5–15).
const D: [[(usize, f64); 12]; 4] = [
    [
        (0, -0.84289382761090128651353491142e1),
        (5, 0.56671495351937776962531783590),
        (6, -0.30689499459498916912797304727e1),
        (7, 0.23846676565120698287728149680e1),
        (8, 0.21170345824450282767155149946e1),
        (9, -0.87139158377797299206789907490),
        (10, 0.22404374302607882758541771650e1),
        (11, 0.63157877876946881815570249290),
        (12, -0.88990336451333310820698117400e-1),
        (13, 0.18148505520854727256656404962e2),
        (14, -0.91946323924783554000451984436e1),
        (15, -0.44360363875948939664310572000e1),
    ],
    [
        (0, 0.10427508642579134603413151009e2),
        (5, 0.24228349177525818288430175319e3),
        (6, 0.16520045171727028198505394887e3),
        (7, -0.37454675472269020279518312152e3),
        (8, -0.22113666853125306036270938578e2),
        (9, 0.77334326684722638389603898808e1),
        (10, -0.30674084731089398182061213626e2),
        (11, -0.93321305264302278729567221706e1),
        (12, 0.15697238121770843886131091075e2),
        (13, -0.31139403219565177677282850411e2),
        (14, -0.93529243588444783865713862664e1),
        (15, 0.35816841486394083752465898540e2),
    ],
    [
        (0, 0.19985053242002433820987653617e2),
        (5, -0.38703730874935176555105901742e3),
        (6, -0.18917813819516756882830838328e3),
        (7, 0.52780815920542364900561016686e3),
        (8, -0.11573902539959630126141871134e2),
        (9, 0.68812326946963000169666922661e1),
        (10, -0.10006050966910838403183860980e1),
        (11, 0.77771377980534432092869265740),
        (12, -0.27782057523535084065932004339e1),
        (13, -0.60196695231264120758267380846e2),
        (14, 0.84320405506677161018159903784e2),
        (15, 0.11992291136182789328035130030e2),
    ],
    [
        (0, -0.25693933462703749003312586129e2),
        (5, -0.15418974869023643374053993627e3),
        (6, -0.23152937917604549567536039109e3),
        (7, 0.35763911791061412378285349910e3),
        (8, 0.93405324183624310003907691704e2),
        (9, -0.37458323136451633156875139351e2),
        (10, 0.10409964950896230045147246184e3),
        (11, 0.29840293426660503123344363579e2),
        (12, -0.43533456590011143754432175058e2),
        (13, 0.96324553959188282948394950600e2),
        (14, -0.39177261675615439165231486172e2),
        (15, -0.14972683625798562581422125276e3),
    ],
];

/// Options of [`Dop853`]. The error of a step is measured component-wise against
/// `atol + rtol · max(|y_n|, |y_{n+1}|)` in the root-mean-square norm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dop853Options {
    /// Relative tolerance, non-negative.
    pub rtol: f64,
    /// Absolute tolerance, positive.
    pub atol: f64,
    /// First step size; `None` picks it by the starting-step heuristic of HNW II.4.
    pub initial_step: Option<f64>,
    /// Largest step size (steps are also never longer than the integration interval).
    pub max_step: f64,
    /// Largest number of attempted (accepted plus rejected) steps in one call.
    pub max_steps: usize,
    /// Safety factor of the step-size controller, in `(0, 1)`.
    pub safety: f64,
    /// Smallest ratio `h_new / h` of one step-size change, in `(0, 1]`.
    pub min_factor: f64,
    /// Largest ratio `h_new / h` of one step-size change, at least 1.
    pub max_factor: f64,
    /// The integration stops with [`EngineError::Diverged`] when `max_i |y_i|` exceeds this.
    pub divergence_bound: f64,
}

impl Default for Dop853Options {
    /// `rtol = 1e-8`, `atol = 1e-10`, automatic first step, no step-size limit,
    /// at most 1 000 000 steps, the controller constants of `dop853.f` (safety 0.9,
    /// step-size ratio between 0.333 and 6) and a divergence bound of `1e12`.
    fn default() -> Self {
        Self {
            rtol: 1e-8,
            atol: 1e-10,
            initial_step: None,
            max_step: f64::INFINITY,
            max_steps: 1_000_000,
            safety: 0.9,
            min_factor: 0.333,
            max_factor: 6.0,
            divergence_bound: 1e12,
        }
    }
}

impl Dop853Options {
    /// These options with both tolerances replaced.
    pub fn with_tolerances(self, rtol: f64, atol: f64) -> Self {
        Self { rtol, atol, ..self }
    }

    fn validate(&self) -> Result<(), EngineError> {
        let invalid = |msg: &str| Err(EngineError::InvalidInput(msg.into()));
        if !(self.rtol >= 0.0 && self.rtol.is_finite()) {
            return invalid("rtol: must be finite and non-negative");
        }
        if !(self.atol > 0.0 && self.atol.is_finite()) {
            return invalid("atol: must be finite and positive");
        }
        if self
            .initial_step
            .is_some_and(|h| !(h > 0.0 && h.is_finite()))
        {
            return invalid("initial_step: must be finite and positive");
        }
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return invalid("max_step: must be positive");
        }
        if !(self.safety > 0.0 && self.safety < 1.0) {
            return invalid("safety: must lie in (0, 1)");
        }
        if !(self.min_factor > 0.0 && self.min_factor <= 1.0) {
            return invalid("min_factor: must lie in (0, 1]");
        }
        if !(self.max_factor >= 1.0 && self.max_factor.is_finite()) {
            return invalid("max_factor: must be finite and at least 1");
        }
        if self.divergence_bound.is_nan() || self.divergence_bound <= 0.0 {
            return invalid("divergence_bound: must be positive");
        }
        Ok(())
    }
}

/// Work done by one integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Dop853Stats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Evaluations of the right-hand side.
    pub rhs_evaluations: usize,
}

/// Times at which [`Dop853::integrate_dense`] reports the solution, all in `[t0, t_end]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OutputTimes<'a> {
    /// These times, in non-decreasing order.
    At(&'a [f64]),
    /// `start + k · step` for `k = 0, 1, …` up to `t_end`; a sample past `t_end` by
    /// rounding only (by less than `1e-9 · step`) is reported at `t_end`.
    Uniform { start: f64, step: f64 },
}

impl OutputTimes<'_> {
    fn check(&self, t0: f64, t_end: f64) -> Result<(), EngineError> {
        let ok = match *self {
            OutputTimes::At(ts) => {
                ts.iter().all(|t| (t0..=t_end).contains(t)) && ts.windows(2).all(|w| w[0] <= w[1])
            }
            OutputTimes::Uniform { start, step } => {
                (t0..=t_end).contains(&start) && step > 0.0 && step.is_finite()
            }
        };
        if ok {
            Ok(())
        } else {
            Err(EngineError::InvalidInput(format!(
                "output times: must be non-decreasing and lie in [t0, t_end] = [{t0}, {t_end}]"
            )))
        }
    }

    /// The `k`-th output time, if any.
    fn get(&self, k: usize, t_end: f64) -> Option<f64> {
        match *self {
            OutputTimes::At(ts) => ts.get(k).copied(),
            OutputTimes::Uniform { start, step } => {
                let t = start + k as f64 * step;
                if t <= t_end {
                    Some(t)
                } else if t - t_end < 1e-9 * step {
                    Some(t_end)
                } else {
                    None
                }
            }
        }
    }
}

/// The DOP853 integrator with its work space for systems of one dimension. Nothing is
/// allocated after [`Dop853::new`].
///
/// ```
/// use nppf_engine::time::{Dop853, Dop853Options, OdeSystem, OutputTimes};
/// struct Decay;
/// impl OdeSystem for Decay {
///     fn dim(&self) -> usize { 1 }
///     fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) { dydt[0] = -y[0]; }
/// }
/// let mut solver = Dop853::new(1, Dop853Options::default()).unwrap();
/// let mut y = [1.0];
/// let mut samples = Vec::new();
/// let every_half = OutputTimes::Uniform { start: 0.0, step: 0.5 };
/// solver
///     .integrate_dense(&mut Decay, 0.0, &mut y, 2.0, every_half, |t, y| samples.push((t, y[0])))
///     .unwrap();
/// assert_eq!(samples.len(), 5);
/// assert!((y[0] - (-2.0f64).exp()).abs() < 1e-8);
/// ```
/// Steps between two checks of [`crate::interrupt`] (about a millisecond on small systems).
pub const INTERRUPT_STRIDE: usize = 256;

#[derive(Debug, Clone)]
pub struct Dop853 {
    options: Dop853Options,
    /// Stage derivatives `k_1 … k_16`; `k_13 = f(t + h, y_{n+1})` is the next step's `k_1`.
    k: Vec<Vec<f64>>,
    y_stage: Vec<f64>,
    y_new: Vec<f64>,
    /// Coefficients of the continuous extension on the current step.
    cont: Vec<Vec<f64>>,
    dense: Vec<f64>,
    stats: Dop853Stats,
}

impl Dop853 {
    /// An integrator for systems of dimension `dim`, with every buffer it needs.
    pub fn new(dim: usize, options: Dop853Options) -> Result<Self, EngineError> {
        options.validate()?;
        if dim == 0 {
            return Err(EngineError::InvalidInput(
                "dim: the system needs at least one state".into(),
            ));
        }
        Ok(Self {
            options,
            k: vec![vec![0.0; dim]; 16],
            y_stage: vec![0.0; dim],
            y_new: vec![0.0; dim],
            cont: vec![vec![0.0; dim]; 8],
            dense: vec![0.0; dim],
            stats: Dop853Stats::default(),
        })
    }

    pub fn options(&self) -> &Dop853Options {
        &self.options
    }

    /// Integrates from `(t0, y)` to `t_end ≥ t0`, leaving `y(t_end)` in `y`.
    /// Every `INTERRUPT_STRIDE` steps it checks [`crate::interrupt`].
    pub fn integrate<S: OdeSystem>(
        &mut self,
        system: &mut S,
        t0: f64,
        y: &mut [f64],
        t_end: f64,
    ) -> Result<Dop853Stats, EngineError> {
        self.integrate_dense(system, t0, y, t_end, OutputTimes::At(&[]), |_, _| {})
    }

    /// Integrates from `(t0, y)` to `t_end ≥ t0`, leaving `y(t_end)` in `y`, and calls
    /// `observe(t, y(t))` at each output time in turn, with `y(t)` from the 7th-order
    /// continuous extension of the step that contains `t`. After an error, `y` holds the
    /// last accepted state.
    pub fn integrate_dense<S: OdeSystem, F: FnMut(f64, &[f64])>(
        &mut self,
        system: &mut S,
        t0: f64,
        y: &mut [f64],
        t_end: f64,
        output: OutputTimes,
        mut observe: F,
    ) -> Result<Dop853Stats, EngineError> {
        self.start(system, t0, y, t_end)?;
        output.check(t0, t_end)?;
        let mut next_out = 0;
        while output.get(next_out, t_end).is_some_and(|t| t <= t0) {
            observe(t0, y);
            next_out += 1;
        }
        if t_end == t0 {
            return Ok(self.stats);
        }
        let opt = self.options;
        let h_max = opt.max_step.min(t_end - t0);
        let mut h = match opt.initial_step {
            Some(h) => h.min(h_max),
            None => self.initial_step(system, t0, y, h_max),
        };
        let mut t = t0;
        let mut rejected_last = false;
        loop {
            if (self.stats.steps + self.stats.rejected) % INTERRUPT_STRIDE == 0 {
                crate::interrupt::check()?;
            }
            if self.stats.steps + self.stats.rejected >= opt.max_steps {
                return Err(EngineError::Diverged(format!(
                    "DOP853 stopped at t = {t:e}: the maximum number of steps ({}) is reached",
                    opt.max_steps
                )));
            }
            let last = t + 1.01 * h >= t_end;
            if last {
                h = t_end - t;
            }
            let err = self.step(system, t, y, h);
            if err <= 1.0 {
                let t_new = if last { t_end } else { t + h };
                self.finish_step(system, t_new)?;
                if output.get(next_out, t_end).is_some_and(|to| to <= t_new) {
                    self.prepare_dense(system, t, y, h);
                    while let Some(to) = output.get(next_out, t_end).filter(|&to| to <= t_new) {
                        if to == t_new {
                            observe(to, &self.y_new);
                        } else {
                            self.dense_at((to - t) / h);
                            observe(to, &self.dense);
                        }
                        next_out += 1;
                    }
                }
                self.advance(y);
                if last {
                    return Ok(self.stats);
                }
                t = t_new;
                let fac = (err.powf(0.125) / opt.safety)
                    .clamp(1.0 / opt.max_factor, 1.0 / opt.min_factor);
                // After a rejection, do not grow the step again at once.
                let grow_limit = if rejected_last { h } else { h_max };
                h = (h / fac).min(h_max).min(grow_limit);
                rejected_last = false;
            } else {
                self.stats.rejected += 1;
                rejected_last = true;
                // A non-finite error estimate (NaN or overflow) shrinks the step the most.
                h *= (opt.safety / err.powf(0.125)).max(opt.min_factor);
                if 0.1 * h <= f64::EPSILON * t.abs() || h < f64::MIN_POSITIVE {
                    let why = if err.is_finite() {
                        "step size underflow"
                    } else {
                        "non-finite values in the state or right-hand side"
                    };
                    return Err(EngineError::Diverged(format!(
                        "DOP853 stopped at t = {t:e}: {why} (h = {h:e})"
                    )));
                }
            }
        }
    }

    /// Integrates from `(t0, y)` to `t_end ≥ t0` in `steps` equal steps without error
    /// control, leaving `y(t_end)` in `y` (for convergence studies and fixed-grid runs).
    pub fn integrate_fixed_step<S: OdeSystem>(
        &mut self,
        system: &mut S,
        t0: f64,
        y: &mut [f64],
        t_end: f64,
        steps: usize,
    ) -> Result<Dop853Stats, EngineError> {
        self.start(system, t0, y, t_end)?;
        if steps == 0 {
            return Err(EngineError::InvalidInput("steps: must be positive".into()));
        }
        let h = (t_end - t0) / steps as f64;
        for m in 0..steps {
            self.step(system, t0 + m as f64 * h, y, h);
            self.finish_step(system, t0 + (m + 1) as f64 * h)?;
            self.advance(y);
        }
        Ok(self.stats)
    }

    /// Checks a problem, resets the statistics and evaluates `k_1 = f(t0, y0)`.
    fn start<S: OdeSystem>(
        &mut self,
        system: &mut S,
        t0: f64,
        y: &[f64],
        t_end: f64,
    ) -> Result<(), EngineError> {
        let dim = self.y_new.len();
        if system.dim() != dim || y.len() != dim {
            return Err(EngineError::InvalidInput(format!(
                "dim: the integrator is for dimension {dim}, the system has {} and y0 {}",
                system.dim(),
                y.len()
            )));
        }
        if !(t0.is_finite() && t_end.is_finite() && t_end >= t0) {
            return Err(EngineError::InvalidInput(format!(
                "t_end: need finite times with t_end >= t0, got t0 = {t0}, t_end = {t_end}"
            )));
        }
        if !y.iter().all(|v| v.abs() <= self.options.divergence_bound) {
            return Err(EngineError::InvalidInput(
                "y0: every entry must be finite and within the divergence bound".into(),
            ));
        }
        self.stats = Dop853Stats::default();
        system.rhs(t0, y, &mut self.k[0]);
        self.stats.rhs_evaluations += 1;
        Ok(())
    }

    /// Starting step size of HNW II.4 (with the exponent 1/8 of `dop853.f`), using
    /// `k_1 = f(t0, y0)` and one more evaluation.
    fn initial_step<S: OdeSystem>(
        &mut self,
        system: &mut S,
        t0: f64,
        y: &[f64],
        h_max: f64,
    ) -> f64 {
        let Dop853Options { rtol, atol, .. } = self.options;
        let rms = |v: &mut dyn Iterator<Item = f64>| {
            (v.map(|x| x * x).sum::<f64>() / y.len() as f64).sqrt()
        };
        let scale = |i: usize| atol + rtol * y[i].abs();
        let f0 = &self.k[0];
        let d0 = rms(&mut (0..y.len()).map(|i| y[i] / scale(i)));
        let d1 = rms(&mut (0..y.len()).map(|i| f0[i] / scale(i)));
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        }
        .min(h_max);
        for i in 0..y.len() {
            self.y_stage[i] = y[i] + h0 * f0[i];
        }
        system.rhs(t0 + h0, &self.y_stage, &mut self.k[1]);
        self.stats.rhs_evaluations += 1;
        let (f0, f1) = (&self.k[0], &self.k[1]);
        let d2 = rms(&mut (0..y.len()).map(|i| (f1[i] - f0[i]) / scale(i))) / h0;
        let d = d1.max(d2);
        let h1 = if d <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d).powf(0.125)
        };
        (100.0 * h0).min(h1).min(h_max)
    }

    /// Stages 2–12 and `y_{n+1}` of a step of size `h` from `(t, y)`, given `k_1`;
    /// returns the error estimate of HNW II.10 scaled so that 1 is the tolerance.
    fn step<S: OdeSystem>(&mut self, system: &mut S, t: f64, y: &[f64], h: f64) -> f64 {
        for s in 1..12 {
            stage_state(&mut self.y_stage, y, h, A[s], &self.k);
            system.rhs(t + C[s] * h, &self.y_stage, &mut self.k[s]);
        }
        self.stats.rhs_evaluations += 11;
        let Dop853Options { rtol, atol, .. } = self.options;
        let k = &self.k;
        let (mut err5, mut err3) = (0.0, 0.0);
        for i in 0..y.len() {
            let weighted = |w: &[(usize, f64)]| w.iter().map(|&(j, b)| b * k[j][i]).sum::<f64>();
            let increment = weighted(B);
            let y_new = y[i] + h * increment;
            let scale = atol + rtol * y[i].abs().max(y_new.abs());
            err5 += (weighted(&ER5) / scale).powi(2);
            err3 += ((increment - weighted(&BHH)) / scale).powi(2);
            self.y_new[i] = y_new;
        }
        let denominator = err5 + 0.01 * err3;
        let denominator = if denominator > 0.0 { denominator } else { 1.0 };
        h * err5 / (y.len() as f64 * denominator).sqrt()
    }

    /// Evaluates `k_13 = f(t_new, y_{n+1})` and checks the new state.
    fn finish_step<S: OdeSystem>(&mut self, system: &mut S, t_new: f64) -> Result<(), EngineError> {
        self.stats.steps += 1;
        let bound = self.options.divergence_bound;
        if !self.y_new.iter().all(|v| v.abs() <= bound) {
            let what = if self.y_new.iter().all(|v| v.is_finite()) {
                format!("the state left the bound max |y_i| <= {bound:e}")
            } else {
                "the state became non-finite".into()
            };
            return Err(EngineError::Diverged(format!(
                "DOP853 at t = {t_new:e}: {what}"
            )));
        }
        system.rhs(t_new, &self.y_new, &mut self.k[12]);
        self.stats.rhs_evaluations += 1;
        Ok(())
    }

    /// Moves to the end of the step: `y = y_{n+1}`, `k_1 = k_13`.
    fn advance(&mut self, y: &mut [f64]) {
        y.copy_from_slice(&self.y_new);
        self.k.swap(0, 12);
    }

    /// Stages 14–16 and the coefficients of the continuous extension of the step
    /// `(t, y) → (t + h, y_{n+1})` (HNW II.10, dense output of order 7).
    fn prepare_dense<S: OdeSystem>(&mut self, system: &mut S, t: f64, y: &[f64], h: f64) {
        for s in 13..16 {
            stage_state(&mut self.y_stage, y, h, A[s], &self.k);
            system.rhs(t + C[s] * h, &self.y_stage, &mut self.k[s]);
        }
        self.stats.rhs_evaluations += 3;
        let k = &self.k;
        for i in 0..y.len() {
            let dy = self.y_new[i] - y[i];
            let bspl = h * k[0][i] - dy;
            self.cont[0][i] = y[i];
            self.cont[1][i] = dy;
            self.cont[2][i] = bspl;
            self.cont[3][i] = dy - h * k[12][i] - bspl;
            for (r, d) in D.iter().enumerate() {
                self.cont[4 + r][i] = h * d.iter().map(|&(j, c)| c * k[j][i]).sum::<f64>();
            }
        }
    }

    /// The continuous extension at `t + θ h` into `self.dense`.
    fn dense_at(&mut self, theta: f64) {
        let (s, s1) = (theta, 1.0 - theta);
        for (i, out) in self.dense.iter_mut().enumerate() {
            let c = |m: usize| self.cont[m][i];
            let high = c(4) + s * (c(5) + s1 * (c(6) + s * c(7)));
            *out = c(0) + s * (c(1) + s1 * (c(2) + s * (c(3) + s1 * high)));
        }
    }
}

/// `out = y + h Σ_j a_j k_j` over the non-zero entries `row` of the Runge–Kutta matrix.
fn stage_state(out: &mut [f64], y: &[f64], h: f64, row: &[(usize, f64)], k: &[Vec<f64>]) {
    for (i, o) in out.iter_mut().enumerate() {
        *o = y[i] + h * row.iter().map(|&(j, a)| a * k[j][i]).sum::<f64>();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `y' = f(t, y)` from a closure.
    struct FnOde<F>(usize, F);

    impl<F: FnMut(f64, &[f64], &mut [f64])> OdeSystem for FnOde<F> {
        fn dim(&self) -> usize {
            self.0
        }
        fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) {
            (self.1)(t, y, dydt)
        }
    }

    /// `y'' + ω² y = 0` as a first-order system.
    fn oscillator(omega: f64) -> FnOde<impl FnMut(f64, &[f64], &mut [f64])> {
        FnOde(2, move |_, y: &[f64], d: &mut [f64]| {
            d[0] = y[1];
            d[1] = -omega * omega * y[0];
        })
    }

    /// The Hopf normal form `x' = x − y − x r²`, `y' = x + y − y r²`: in polar coordinates
    /// `r' = r (1 − r²)`, `θ' = 1`.
    fn hopf() -> FnOde<impl FnMut(f64, &[f64], &mut [f64])> {
        FnOde(2, |_, y: &[f64], d: &mut [f64]| {
            let r2 = y[0] * y[0] + y[1] * y[1];
            d[0] = y[0] - y[1] - y[0] * r2;
            d[1] = y[0] + y[1] - y[1] * r2;
        })
    }

    const HOPF_R0: f64 = 0.5;

    /// Exact solution from `(r0, 0)` at `t = 0`: `r² = 1 / (1 + (1/r0² − 1) e^{−2t})`
    /// (a logistic equation for `r²`) and `θ = t`.
    fn hopf_exact(t: f64) -> [f64; 2] {
        let r = (1.0 + (1.0 / (HOPF_R0 * HOPF_R0) - 1.0) * (-2.0 * t).exp()).powf(-0.5);
        [r * t.cos(), r * t.sin()]
    }

    fn max_error(y: &[f64], exact: &[f64]) -> f64 {
        y.iter()
            .zip(exact)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    }

    fn tolerances(tol: f64) -> Dop853Options {
        Dop853Options::default().with_tolerances(tol, tol)
    }

    #[test]
    fn coefficients_satisfy_the_quadrature_conditions() {
        let sum =
            |w: &[(usize, f64)], q: i32| w.iter().map(|&(j, b)| b * C[j].powi(q - 1)).sum::<f64>();
        for (s, row) in A.iter().enumerate().skip(1) {
            let row_sum: f64 = row.iter().map(|&(_, a)| a).sum();
            assert!((row_sum - C[s]).abs() < 1e-13, "row sum of stage {}", s + 1);
        }
        for q in 1..=8 {
            assert!(
                (sum(B, q) - 1.0 / f64::from(q)).abs() < 1e-13,
                "order-8 weights, q = {q}"
            );
        }
        for q in 1..=5 {
            assert!(sum(&ER5, q).abs() < 1e-13, "order-5 estimator, q = {q}");
        }
        for q in 1..=3 {
            assert!(
                (sum(&BHH, q) - 1.0 / f64::from(q)).abs() < 1e-13,
                "order-3 weights, q = {q}"
            );
        }
    }

    #[test]
    fn dense_output_is_exact_for_polynomials_up_to_degree_7() {
        // y_q' = q t^(q−1), y_q(0) = 0, so y_q = t^q for q = 1..8.
        let mut ode = FnOde(8, |t: f64, _: &[f64], d: &mut [f64]| {
            for (i, di) in d.iter_mut().enumerate() {
                let q = i as i32 + 1;
                *di = f64::from(q) * t.powi(q - 1);
            }
        });
        let mut solver = Dop853::new(8, tolerances(1e-6)).unwrap();
        let mut y = [0.0; 8];
        let times = [0.05, 0.3, 0.71, 1.0, 1.3];
        let mut seen = 0;
        let stats = solver
            .integrate_dense(
                &mut ode,
                0.0,
                &mut y,
                1.3,
                OutputTimes::At(&times),
                |t, y| {
                    for q in 1..=7 {
                        let exact = t.powi(q);
                        assert!(
                            (y[q as usize - 1] - exact).abs() < 1e-13,
                            "t^{q} at t = {t}"
                        );
                    }
                    seen += 1;
                },
            )
            .unwrap();
        assert_eq!(seen, times.len());
        assert!(stats.steps > 1);
        for q in 1..=8 {
            assert!(
                (y[q as usize - 1] - 1.3f64.powi(q)).abs() < 1e-12,
                "t^{q} at the end"
            );
        }
    }

    #[test]
    fn undamped_linear_oscillator_to_1e_10() {
        let omega = 2.0;
        let mut solver = Dop853::new(2, tolerances(1e-12)).unwrap();
        let mut y = [1.0, 0.0];
        let stats = solver
            .integrate(&mut oscillator(omega), 0.0, &mut y, 10.0)
            .unwrap();
        let exact = [(omega * 10.0).cos(), -omega * (omega * 10.0).sin()];
        let err = max_error(&y, &exact);
        println!("oscillator: error {err:.2e}, {stats:?}");
        assert!(err < 1e-10, "error {err:e}");
    }

    #[test]
    fn fixed_steps_converge_with_order_8() {
        let t_end = 10.0;
        let error = |steps: usize| {
            let mut solver = Dop853::new(2, Dop853Options::default()).unwrap();
            let mut y = [HOPF_R0, 0.0];
            solver
                .integrate_fixed_step(&mut hopf(), 0.0, &mut y, t_end, steps)
                .unwrap();
            max_error(&y, &hopf_exact(t_end))
        };
        let errors: Vec<f64> = [20, 40, 80].iter().map(|&n| error(n)).collect();
        for pair in errors.windows(2) {
            let order = (pair[0] / pair[1]).log2();
            println!(
                "errors {:.3e} -> {:.3e}: observed order {order:.3}",
                pair[0], pair[1]
            );
            assert!((7.5..=8.5).contains(&order), "observed order {order}");
        }
    }

    #[test]
    fn error_follows_the_tolerance() {
        let t_end = 10.0;
        let mut last = f64::INFINITY;
        for tol in [1e-4, 1e-6, 1e-8, 1e-10] {
            let mut solver = Dop853::new(2, tolerances(tol)).unwrap();
            let mut y = [HOPF_R0, 0.0];
            let stats = solver.integrate(&mut hopf(), 0.0, &mut y, t_end).unwrap();
            let err = max_error(&y, &hopf_exact(t_end));
            println!(
                "tol {tol:.0e}: error {err:.3e} ({:.3} tol), {stats:?}",
                err / tol
            );
            assert!(err < last, "error must fall with the tolerance");
            assert!(err < 10.0 * tol, "error {err:e} at tolerance {tol:e}");
            last = err;
        }
    }

    #[test]
    fn dense_output_between_steps() {
        let (tol, t_end) = (1e-10, 10.0);
        let mut solver = Dop853::new(2, tolerances(tol)).unwrap();
        let mut y = [HOPF_R0, 0.0];
        let times: Vec<f64> = (0..97).map(|k| 0.0137 + 0.1031 * f64::from(k)).collect();
        let mut worst = 0.0f64;
        let stats = solver
            .integrate_dense(
                &mut hopf(),
                0.0,
                &mut y,
                t_end,
                OutputTimes::At(&times),
                |t, y| {
                    worst = worst.max(max_error(y, &hopf_exact(t)));
                },
            )
            .unwrap();
        println!(
            "dense output: worst error {worst:.3e} over {} times in {} steps",
            times.len(),
            stats.steps
        );
        assert!(
            stats.steps < times.len(),
            "the samples must fall inside steps"
        );
        assert!(worst < 10.0 * tol, "dense output error {worst:e}");

        // Uniform sampling: 0, 0.1, ..., 1.0 (the last one despite rounding), the first
        // one the initial state and the last one the final state.
        let mut y = [HOPF_R0, 0.0];
        let mut samples = Vec::new();
        let uniform = OutputTimes::Uniform {
            start: 0.0,
            step: 0.1,
        };
        solver
            .integrate_dense(&mut hopf(), 0.0, &mut y, 1.0, uniform, |t, y| {
                samples.push((t, [y[0], y[1]]))
            })
            .unwrap();
        assert_eq!(samples.len(), 11);
        assert_eq!(samples[0], (0.0, [HOPF_R0, 0.0]));
        assert_eq!(samples[10], (1.0, y));
        for (t, s) in &samples {
            assert!(max_error(s, &hopf_exact(*t)) < 1e-8);
        }
    }

    #[test]
    fn counts_the_work() {
        let mut calls = 0;
        let mut ode = FnOde(2, |_, y: &[f64], d: &mut [f64]| {
            calls += 1;
            d[0] = y[1];
            d[1] = -y[0];
        });
        let mut solver = Dop853::new(2, tolerances(1e-9)).unwrap();
        let mut y = [1.0, 0.0];
        let stats = solver.integrate(&mut ode, 0.0, &mut y, 20.0).unwrap();
        assert_eq!(stats.rhs_evaluations, calls);
        // k_1 and the starting-step heuristic, 11 stages per attempt, k_13 per accepted step.
        assert_eq!(calls, 2 + 11 * (stats.steps + stats.rejected) + stats.steps);
    }

    #[test]
    fn divergence_is_reported() {
        let grow = || FnOde(1, |_, y: &[f64], d: &mut [f64]| d[0] = y[0]);
        let options = Dop853Options {
            divergence_bound: 1e3,
            ..Dop853Options::default()
        };
        let mut solver = Dop853::new(1, options).unwrap();
        let mut y = [1.0];
        let err = solver
            .integrate(&mut grow(), 0.0, &mut y, 100.0)
            .unwrap_err();
        let EngineError::Diverged(msg) = err else {
            panic!("expected Diverged, got {err:?}")
        };
        // y = e^t crosses 1e3 at t = ln(1000) = 6.91; the step that crosses it ends later.
        let t: f64 = msg
            .split("t = ")
            .nth(1)
            .unwrap()
            .split(':')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!((1000f64.ln()..8.0).contains(&t), "{msg}");
        assert!(y[0] <= 1e3, "y keeps the last state within the bound");

        // A right-hand side that turns to NaN after t = 1.
        let mut nan = FnOde(1, |t, _: &[f64], d: &mut [f64]| {
            d[0] = if t > 1.0 { f64::NAN } else { 1.0 }
        });
        let mut y = [0.0];
        let err = solver.integrate(&mut nan, 0.0, &mut y, 2.0).unwrap_err();
        assert!(
            matches!(&err, EngineError::Diverged(m) if m.contains("non-finite")),
            "{err:?}"
        );
    }

    #[test]
    fn limits_and_bad_input_are_errors() {
        let options = Dop853Options {
            max_steps: 10,
            ..Dop853Options::default()
        };
        let mut solver = Dop853::new(2, options).unwrap();
        let mut y = [1.0, 0.0];
        let err = solver
            .integrate(&mut oscillator(1.0), 0.0, &mut y, 1000.0)
            .unwrap_err();
        assert!(matches!(&err, EngineError::Diverged(m) if m.contains("maximum number of steps")));

        let bad = |o: Dop853Options| matches!(Dop853::new(2, o), Err(EngineError::InvalidInput(_)));
        assert!(bad(tolerances(0.0)));
        assert!(bad(Dop853Options {
            rtol: -1.0,
            ..Default::default()
        }));
        assert!(bad(Dop853Options {
            initial_step: Some(0.0),
            ..Default::default()
        }));
        assert!(bad(Dop853Options {
            safety: 1.5,
            ..Default::default()
        }));
        assert!(bad(Dop853Options {
            max_step: f64::NAN,
            ..Default::default()
        }));

        let mut solver = Dop853::new(2, Dop853Options::default()).unwrap();
        let invalid =
            |r: Result<Dop853Stats, EngineError>| matches!(r, Err(EngineError::InvalidInput(_)));
        assert!(invalid(solver.integrate(
            &mut oscillator(1.0),
            0.0,
            &mut [1.0],
            1.0
        )));
        assert!(invalid(solver.integrate(
            &mut oscillator(1.0),
            1.0,
            &mut [1.0, 0.0],
            0.0
        )));
        assert!(invalid(solver.integrate(
            &mut oscillator(1.0),
            0.0,
            &mut [f64::NAN, 0.0],
            1.0
        )));
        let outside = OutputTimes::At(&[0.5, 2.0]);
        assert!(invalid(solver.integrate_dense(
            &mut oscillator(1.0),
            0.0,
            &mut [1.0, 0.0],
            1.0,
            outside,
            |_, _| {}
        )));
        let unordered = OutputTimes::At(&[0.5, 0.2]);
        assert!(invalid(solver.integrate_dense(
            &mut oscillator(1.0),
            0.0,
            &mut [1.0, 0.0],
            1.0,
            unordered,
            |_, _| {}
        )));
        assert!(invalid(solver.integrate_fixed_step(
            &mut oscillator(1.0),
            0.0,
            &mut [1.0, 0.0],
            1.0,
            0
        )));
    }
}
