//! The sampled-data loop of section 3 (Figure 7).

use nppf_controller::{Controller, Params};
use num_complex::Complex64;

use crate::config::{BedConfig, ControllerKind, PlantModel};
use crate::error::TestbedError;
use crate::plant::{ModalZoh, ZohPlant};
use crate::rng::Rng;

/// The controller (eq. 3: gain g1, filter frequency omega_f (rad/s), damping alpha, cubic
/// kappa, 0 unless NPPF) and the loop (m1, k_t, k3, zeta, sample rate (Hz), sensor noise
/// RMS (m)) of a bed: what each test's summary states it ran on.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BedSummary {
    pub controller: &'static str,
    pub g1: f64,
    pub omega_f: f64,
    pub alpha: f64,
    pub kappa: f64,
    pub m1: f64,
    pub k_t: f64,
    pub k3: f64,
    pub zeta: f64,
    pub sample_rate: f64,
    pub sensor_noise: f64,
    /// Modes of the plant: 1 for the single-mode bed.
    pub plant_modes: usize,
}

/// The longest run the bed records: 2e8 samples (5.6 hours at 10 kHz, 4.8 GB of signals).
pub const MAX_SAMPLES: usize = 200_000_000;

/// The signals a run records, one value per loop sample `t_n = n / sample_rate`, as the
/// dSpace system of section 3 records them at the loop rate.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Signals {
    /// Loop rate (Hz).
    pub sample_rate: f64,
    /// (i) The disturbance force `F_d(t_n)` (N); 0 when its branch is off.
    pub disturbance: Vec<f64>,
    /// The measured tip displacement (m): the sensor output the loop works with
    /// (the true displacement when the sensor is ideal).
    pub displacement: Vec<f64>,
    /// (iv) The control force `g1 h(x)` (N); 0 without a controller.
    pub control_force: Vec<f64>,
}

impl Signals {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.displacement.len()
    }

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.displacement.is_empty()
    }

    /// The time of sample `n` (s).
    pub fn time(&self, n: usize) -> f64 {
        n as f64 / self.sample_rate
    }

    /// Empty signals with room for `n` samples, or an error if memory refuses them.
    fn with_capacity(sample_rate: f64, n: usize) -> Result<Self, TestbedError> {
        let too_long = TestbedError::TooLong {
            samples: n,
            max: MAX_SAMPLES,
        };
        if n > MAX_SAMPLES {
            return Err(too_long);
        }
        let mut s = Self {
            sample_rate,
            ..Self::default()
        };
        for v in [
            &mut s.disturbance,
            &mut s.displacement,
            &mut s.control_force,
        ] {
            v.try_reserve_exact(n).map_err(|_| too_long.clone())?;
        }
        Ok(s)
    }
}

/// A validated test bed, ready to run: the exact zero-order-hold plant, the discrete
/// compensator and the sensor. Runs do not change it (each starts from rest), so one bed
/// serves any number of tests.
#[derive(Debug, Clone)]
pub struct TestBed {
    config: BedConfig,
    plant: ZohPlant,
    /// The multi-mode plant, when configured (then `plant` is unused).
    modal: Option<ModalZoh>,
    controller: Option<Controller>,
    /// The same controller with its cubic branch off (for the linear tests).
    linear_controller: Option<Controller>,
    /// Low-pass coefficient of the derivative filter, 1 for none.
    derivative_gain: f64,
}

/// The loop's options that a test may override.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RunOptions {
    /// Both cubic branches of Figure 7 off (section 3.1).
    pub(crate) linear: bool,
}

impl TestBed {
    /// Checks `config` and prepares the loop.
    pub fn new(config: BedConfig) -> Result<Self, TestbedError> {
        let c = &config;
        let m1 = TestbedError::positive("m1", c.m1)?;
        let k_t = TestbedError::positive("k_t", c.k_t)?;
        TestbedError::non_negative("k3", c.k3)?;
        TestbedError::check("zeta", c.zeta, "in [0, 1)", |z| (0.0..1.0).contains(&z))?;
        TestbedError::non_negative("g_neg", c.g_neg)?;
        let fs = TestbedError::positive("sample_rate", c.sample_rate)?;
        TestbedError::positive("max_displacement", c.max_displacement)?;
        TestbedError::non_negative("sensor.noise_rms", c.sensor.noise_rms)?;
        if let Some(adc) = c.sensor.adc {
            TestbedError::positive("sensor.adc.full_scale", adc.full_scale)?;
            if !(1..=52).contains(&adc.bits) {
                return Err(TestbedError::OutOfRange {
                    field: "sensor.adc.bits".into(),
                    requirement: "in 1..=52".into(),
                    value: adc.bits as f64,
                });
            }
        }
        let derivative_gain = match c.derivative_cutoff_hz {
            None => 1.0,
            Some(fc) => {
                TestbedError::check("derivative_cutoff_hz", fc, "positive", |f| f > 0.0)?;
                1.0 - (-std::f64::consts::TAU * fc / fs).exp()
            }
        };
        let (controller, linear_controller) = match c.controller.kind {
            ControllerKind::None => (None, None),
            kind => {
                let mut p = c.controller.params;
                if kind == ControllerKind::Lppf {
                    p.kappa = 0.0;
                }
                let linear = Params { kappa: 0.0, ..p };
                (
                    Some(Controller::new(p, fs)?),
                    Some(Controller::new(linear, fs)?),
                )
            }
        };
        let plant = ZohPlant::new(m1, config.inherent_damping(), k_t, 1.0 / fs);
        let modal = match &c.plant {
            PlantModel::SingleMode => None,
            PlantModel::Modes(mp) => Some(Self::modal_plant(mp, c.g_neg, fs)?),
        };
        Ok(Self {
            config,
            plant,
            modal,
            controller,
            linear_controller,
            derivative_gain,
        })
    }

    /// Checks a multi-mode plant and discretises it: mode r's modal damping is
    /// `2 zeta_r omega_r + g_neg input_r^2` ([`PlantModel`]).
    fn modal_plant(
        mp: &crate::config::ModalPlant,
        g_neg: f64,
        fs: f64,
    ) -> Result<ModalZoh, TestbedError> {
        if mp.modes.is_empty() {
            return Err(TestbedError::OutOfRange {
                field: "plant.modes".into(),
                requirement: "at least one mode".into(),
                value: 0.0,
            });
        }
        let mut blocks = Vec::with_capacity(mp.modes.len());
        for (r, m) in mp.modes.iter().enumerate() {
            let field = |name: &str| format!("plant.modes[{r}].{name}");
            let w = TestbedError::positive(&field("omega"), m.omega)?;
            let z = TestbedError::check(&field("zeta"), m.zeta, "in [0, 1)", |z| {
                (0.0..1.0).contains(&z)
            })?;
            let a = TestbedError::check(&field("input"), m.input, "finite", f64::is_finite)?;
            let o = TestbedError::check(&field("output"), m.output, "finite", f64::is_finite)?;
            blocks.push((w, 2.0 * z * w + g_neg * a * a, a, o));
        }
        let d = TestbedError::check(
            "plant.residual_flexibility",
            mp.residual_flexibility,
            "finite",
            f64::is_finite,
        )?;
        Ok(ModalZoh::new(&blocks, d, 1.0 / fs))
    }

    /// The test bed of Table 1 with the optimal controller of this kind.
    pub fn table1(kind: ControllerKind) -> Result<Self, TestbedError> {
        Self::new(BedConfig::table1(&crate::config::Tuning::optimal(kind))?)
    }

    /// The configuration.
    pub fn config(&self) -> &BedConfig {
        &self.config
    }

    /// The largest `|x / F_d|` of the linear loop ([`Self::linear_receptance`]) from 0.1 Hz
    /// to half the loop rate (at most 100 Hz for the single-mode bed, 1.5 times the
    /// highest kept mode for a multi-mode plant), on a 1 mHz grid (m/N).
    pub fn peak_linear_receptance(&self) -> f64 {
        let model_top = match &self.config.plant {
            PlantModel::SingleMode => 100.0,
            PlantModel::Modes(mp) => mp
                .modes
                .iter()
                .map(|m| 1.5 * m.omega / std::f64::consts::TAU)
                .fold(100.0, f64::max),
        };
        let top = (0.5 * self.config.sample_rate).min(model_top);
        let steps = ((top - 0.1) / 1e-3) as usize;
        (0..=steps)
            .map(|k| self.linear_receptance(0.1 + k as f64 * 1e-3).norm())
            .fold(0.0, f64::max)
    }

    /// The forces (N, amplitude or RMS) for which a test means something:
    /// [`MIN_FORCE`] up to the force whose linear response at the peak receptance reaches
    /// `max_displacement` (the bed's travel, beyond which a run stops as unstable).
    pub fn force_range(&self) -> [f64; 2] {
        [
            MIN_FORCE,
            self.config.max_displacement / self.peak_linear_receptance(),
        ]
    }

    /// Refuses a force outside [`Self::force_range`], naming `field`.
    pub(crate) fn check_force(&self, field: &str, force: f64) -> Result<f64, TestbedError> {
        let [lo, hi] = self.force_range();
        TestbedError::check(
            field,
            force,
            &format!(
                "from {lo:e} N to {hi:.4e} N (the linear response at the peak receptance \
                 reaches max_displacement = {} m there)",
                self.config.max_displacement
            ),
            |f| (lo..=hi).contains(&f),
        )
    }

    /// A run of `samples` loop samples from rest with the disturbance `disturbance(n)` at
    /// `t_n` (N), all branches as configured. `progress` gets the fraction done.
    pub fn simulate<D: FnMut(usize) -> f64, P: FnMut(f64)>(
        &self,
        samples: usize,
        disturbance: D,
        progress: P,
    ) -> Result<Signals, TestbedError> {
        self.run(samples, disturbance, RunOptions { linear: false }, progress)
    }

    /// The loop of Figure 7, sample by sample. At `t_n` the sensor reads `x(t_n)`; the
    /// command `F_n = F_d(t_n) - k3 x_m^3 + g_neg x'_m + g1 h(x_m)` is computed from the
    /// measurement `x_m` and held until `t_{n+1}` (no computation delay), where the exact
    /// zero-order-hold plant gives the next state. The derivative `x'_m` is the backward
    /// difference `(x_m[n] - x_m[n-1]) fs` (optionally low-passed): it lags by half a
    /// sample, which at 8.6 Hz and 10 kHz changes the negative damping by a factor
    /// `cos(omega T) = 1 - 1.5e-5`. Nothing is allocated after the output buffers.
    pub(crate) fn run<D: FnMut(usize) -> f64, P: FnMut(f64)>(
        &self,
        samples: usize,
        disturbance: D,
        options: RunOptions,
        progress: P,
    ) -> Result<Signals, TestbedError> {
        match &self.modal {
            None => {
                let plant = self.plant;
                self.run_with_plant(samples, disturbance, options, progress, |s, f| {
                    let mut st = [s[0], s[1]];
                    plant.step(&mut st, f);
                    s.copy_from_slice(&st);
                })
            }
            Some(modal) => self.run_with_plant(samples, disturbance, options, progress, |s, f| {
                modal.step(s, f)
            }),
        }
    }

    /// [`TestBed::run`] with the plant advanced over one sample by `plant_step(state,
    /// held_force)` (the exact ZOH in production; DOP853 in a test). The state is
    /// `(x, x')` for the single-mode bed, the modal `(q_r, q_r')` pairs otherwise, read by
    /// [`ModalZoh::displacement`].
    fn run_with_plant<D, P, S>(
        &self,
        samples: usize,
        mut disturbance: D,
        options: RunOptions,
        mut progress: P,
        mut plant_step: S,
    ) -> Result<Signals, TestbedError>
    where
        D: FnMut(usize) -> f64,
        P: FnMut(f64),
        S: FnMut(&mut [f64], f64),
    {
        let c = &self.config;
        let fs = c.sample_rate;
        let br = c.branches;
        let k3 = if br.cubic_spring && !options.linear {
            c.k3
        } else {
            0.0
        };
        let g_neg = if br.negative_damping { c.g_neg } else { 0.0 };
        let mut controller = if !br.control {
            None
        } else if options.linear {
            self.linear_controller.clone()
        } else {
            self.controller.clone()
        };
        let mut sensor = SensorModel::new(c);
        let mut out = Signals::with_capacity(fs, samples)?;
        let modal = self.modal.as_ref();
        let mut s = vec![0.0f64; modal.map_or(2, ModalZoh::states)];
        let mut held = 0.0;
        let mut previous = None;
        let mut velocity = 0.0;
        let chunk = (samples / 1000).max(1);
        for n in 0..samples {
            let x = match modal {
                None => s[0],
                Some(m) => m.displacement(&s, held),
            };
            let measured = sensor.measure(x);
            let fd = if br.disturbance { disturbance(n) } else { 0.0 };
            let difference = (measured - previous.unwrap_or(measured)) * fs;
            previous = Some(measured);
            velocity += self.derivative_gain * (difference - velocity);
            let control = match controller.as_mut() {
                Some(ctrl) => ctrl.step(measured),
                None => 0.0,
            };
            let force = fd - k3 * measured * measured * measured + g_neg * velocity + control;
            out.disturbance.push(fd);
            out.displacement.push(measured);
            out.control_force.push(control);
            plant_step(&mut s, force);
            held = force;
            if n % chunk == 0 || n + 1 == samples {
                let x = match modal {
                    None => s[0],
                    Some(m) => m.displacement(&s, held),
                };
                if !(x.abs() <= c.max_displacement && s.iter().all(|v| v.is_finite())) {
                    return Err(TestbedError::Unstable {
                        time: (n + 1) as f64 / fs,
                    });
                }
                progress((n + 1) as f64 / samples as f64);
            }
        }
        Ok(out)
    }

    /// The peaks of [`Self::linear_receptance`]'s magnitude over `band_hz` on a grid of
    /// `step` Hz ([`crate::fine_grid`], [`crate::local_maxima`]): the closed form the
    /// white-noise estimate is compared with.
    pub fn closed_form_peaks(&self, band_hz: [f64; 2], step: f64) -> Vec<crate::Peak> {
        let grid = crate::fine_grid(band_hz, step);
        let magnitude: Vec<f64> = grid
            .iter()
            .map(|&f| self.linear_receptance(f).norm())
            .collect();
        crate::local_maxima(&grid, &magnitude)
    }

    /// The controller and loop of the bed, for the tests' summaries.
    pub fn summary(&self) -> BedSummary {
        let c = &self.config;
        let p = c.controller.params;
        BedSummary {
            controller: match c.controller.kind {
                ControllerKind::Lppf => "lppf",
                ControllerKind::Nppf => "nppf",
                ControllerKind::None => "none",
            },
            g1: p.g1,
            omega_f: p.omega_f,
            alpha: p.alpha,
            kappa: if c.controller.kind == ControllerKind::Nppf {
                p.kappa
            } else {
                0.0
            },
            m1: c.m1,
            k_t: c.k_t,
            k3: c.k3,
            zeta: c.zeta,
            sample_rate: c.sample_rate,
            sensor_noise: c.sensor.noise_rms,
            plant_modes: match &c.plant {
                PlantModel::SingleMode => 1,
                PlantModel::Modes(mp) => mp.modes.len(),
            },
        }
    }

    /// The receptance `x / F_d` (m/N) of the continuous loop at `freq_hz` with both cubic
    /// branches off: with `C(s) = s^2 + 2 alpha omega_f s + omega_f^2`,
    /// `x / F_d = C / ((m1 s^2 + c s + k_t) C - g1)` (eq. 1-3), `c` the inherent damping
    /// less `g_neg` when that loop is on; `1 / (m1 s^2 + c s + k_t)` without control.
    /// In normalised form this is eq. (7) with the primary's damping added, over `k_t`.
    ///
    /// With a multi-mode plant ([`PlantModel::Modes`]) the open-loop receptance is
    /// `H = sum_r o_r a_r / (s^2 + c_r s + omega_r^2) + d` (`c_r = 2 zeta_r omega_r +
    /// g_neg a_r^2`, `d` the residual flexibility), and the two loops close on it:
    /// `x / F_d = H / (1 - H (g_neg s + g1 / C))`.
    pub fn linear_receptance(&self, freq_hz: f64) -> Complex64 {
        let c = &self.config;
        let s = Complex64::new(0.0, std::f64::consts::TAU * freq_hz);
        if let PlantModel::Modes(mp) = &c.plant {
            let h = mp
                .modes
                .iter()
                .map(|m| {
                    let cr = 2.0 * m.zeta * m.omega + c.g_neg * m.input * m.input;
                    m.output * m.input / (s * s + cr * s + m.omega * m.omega)
                })
                .sum::<Complex64>()
                + mp.residual_flexibility;
            let mut feedback = if c.branches.negative_damping {
                c.g_neg * s
            } else {
                Complex64::new(0.0, 0.0)
            };
            if c.branches.control && c.controller.kind != ControllerKind::None {
                let p = c.controller.params;
                feedback += p.g1 / (s * s + 2.0 * p.alpha * p.omega_f * s + p.omega_f * p.omega_f);
            }
            return h / (1.0 - h * feedback);
        }
        let damping = c.inherent_damping()
            - if c.branches.negative_damping {
                c.g_neg
            } else {
                0.0
            };
        let plant = c.m1 * s * s + damping * s + c.k_t;
        if !c.branches.control || c.controller.kind == ControllerKind::None {
            return plant.inv();
        }
        let p = c.controller.params;
        let filter = s * s + 2.0 * p.alpha * p.omega_f * s + p.omega_f * p.omega_f;
        filter / (plant * filter - p.g1)
    }
}

/// The smallest force (N) a test accepts: below a nanonewton the beam moves less than
/// 1e-10 m, under any sensor, and the signals' products in the spectra (which scale as
/// the force squared) head for the end of double precision (a force of 1e-200 N gives a
/// receptance of 0).
pub const MIN_FORCE: f64 = 1e-9;

/// The sensor of [`crate::config::Sensor`] with its noise generator.
struct SensorModel {
    noise_rms: f64,
    rng: Rng,
    /// `(lsb, lowest code, highest code)` of the ADC.
    adc: Option<(f64, f64, f64)>,
}

impl SensorModel {
    fn new(c: &BedConfig) -> Self {
        Self {
            noise_rms: c.sensor.noise_rms,
            rng: Rng::new(c.sensor.seed),
            adc: c.sensor.adc.map(|a| {
                let half = 2f64.powi(a.bits as i32 - 1);
                (a.full_scale / half, -half, half - 1.0)
            }),
        }
    }

    #[inline]
    fn measure(&mut self, x: f64) -> f64 {
        let mut y = x;
        if self.noise_rms > 0.0 {
            y += self.noise_rms * self.rng.normal();
        }
        if let Some((lsb, lo, hi)) = self.adc {
            y = lsb * (y / lsb).round().clamp(lo, hi);
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Adc, Tuning};
    use nppf_engine::time::{Dop853, Dop853Options, OdeSystem};

    fn nppf_bed() -> TestBed {
        TestBed::table1(ControllerKind::Nppf).unwrap()
    }

    fn sine(force: f64, hz: f64, fs: f64) -> impl FnMut(usize) -> f64 {
        move |n| force * (std::f64::consts::TAU * hz * n as f64 / fs).sin()
    }

    /// The plant with its force held, as a first-order ODE for DOP853.
    struct Held {
        m: f64,
        c: f64,
        k: f64,
        f: f64,
    }

    impl OdeSystem for Held {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) {
            dydt[0] = y[1];
            dydt[1] = (self.f - self.c * y[1] - self.k * y[0]) / self.m;
        }
    }

    #[test]
    fn exact_zoh_plant_agrees_with_dop853_between_samples() {
        // The whole nonlinear loop (cubic spring, NPPF, negative damping) at 27 mN near
        // 10 Hz for 3 s, once with the exact ZOH step and once with DOP853 at tight
        // tolerances over every sample interval.
        let bed = nppf_bed();
        let c = bed.config().clone();
        let fs = c.sample_rate;
        let samples = (3.0 * fs) as usize;
        let opts = RunOptions { linear: false };
        let exact = bed
            .run(samples, sine(27e-3, 10.0, fs), opts, |_| {})
            .unwrap();
        let mut solver =
            Dop853::new(2, Dop853Options::default().with_tolerances(1e-12, 1e-16)).unwrap();
        let mut held = Held {
            m: c.m1,
            c: c.inherent_damping(),
            k: c.k_t,
            f: 0.0,
        };
        let mut t = 0.0;
        let reference = bed
            .run_with_plant(
                samples,
                sine(27e-3, 10.0, fs),
                opts,
                |_| {},
                |s, f| {
                    held.f = f;
                    solver.integrate(&mut held, t, s, t + 1.0 / fs).unwrap();
                    t += 1.0 / fs;
                },
            )
            .unwrap();
        let peak = exact
            .displacement
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        let worst = exact
            .displacement
            .iter()
            .zip(&reference.displacement)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            peak > 1e-4 && worst < 1e-9 * peak,
            "worst {worst:e}, peak {peak:e}"
        );
    }

    /// Decay rate of the free response after an impulse, from the peaks of `x`, as a
    /// damping ratio `sigma / omega_1`.
    fn measured_damping(bed: &TestBed) -> f64 {
        let fs = bed.config().sample_rate;
        let samples = (20.0 * fs) as usize;
        let r = bed.simulate(samples, |n| if n == 0 { 1.0 } else { 0.0 }, |_| {});
        let x = r.unwrap().displacement;
        let peaks: Vec<(usize, f64)> = (1..x.len() - 1)
            .filter(|&i| x[i] > x[i - 1] && x[i] >= x[i + 1])
            .map(|i| (i, x[i]))
            .collect();
        let (a, b) = (peaks[2], peaks[peaks.len() / 2]);
        let sigma = (a.1 / b.1).ln() / ((b.0 - a.0) as f64 / fs);
        sigma / bed.config().omega_1()
    }

    #[test]
    fn negative_damping_loop_leaves_one_percent() {
        let mut config = BedConfig::table1(&Tuning::optimal(ControllerKind::None)).unwrap();
        config.branches.cubic_spring = false;
        let inherent = config.inherent_damping() / (2.0 * (config.k_t * config.m1).sqrt());
        let with_loop = measured_damping(&TestBed::new(config.clone()).unwrap());
        assert!((with_loop - 0.01).abs() < 2e-4, "net damping {with_loop}");
        config.branches.negative_damping = false;
        let without = measured_damping(&TestBed::new(config).unwrap());
        assert!(
            (without / inherent - 1.0).abs() < 0.02,
            "{without} vs {inherent}"
        );
        assert!((inherent - 0.0698).abs() < 1e-3, "inherent {inherent}");
    }

    #[test]
    fn each_branch_switches_off() {
        let fs = 10_000.0;
        let n = 20_000;
        let run = |f: &dyn Fn(&mut BedConfig)| {
            let mut c = BedConfig::table1(&Tuning::optimal(ControllerKind::Nppf)).unwrap();
            f(&mut c);
            TestBed::new(c)
                .unwrap()
                .simulate(n, sine(27e-3, 9.0, fs), |_| {})
                .unwrap()
        };
        let all = run(&|_| {});
        let quiet = run(&|c| c.branches.disturbance = false);
        assert!(quiet.displacement.iter().all(|&x| x == 0.0));
        assert!(quiet.disturbance.iter().all(|&f| f == 0.0));
        let uncontrolled = run(&|c| c.branches.control = false);
        assert!(uncontrolled.control_force.iter().all(|&f| f == 0.0));
        assert!(all.control_force.iter().any(|&f| f != 0.0));
        for off in [
            &|c: &mut BedConfig| c.branches.cubic_spring = false,
            &|c: &mut BedConfig| c.branches.negative_damping = false,
        ] as [&dyn Fn(&mut BedConfig); 2]
        {
            let other = run(off);
            assert_ne!(other.displacement, all.displacement);
        }
    }

    #[test]
    fn buffers_are_allocated_once_and_runs_repeat() {
        let bed = nppf_bed();
        let n = 12_345;
        let a = bed.simulate(n, sine(1e-2, 8.0, 1e4), |_| {}).unwrap();
        assert_eq!(a.len(), n);
        assert_eq!(a.displacement.capacity(), n);
        assert_eq!(a.disturbance.capacity(), n);
        assert_eq!(a.control_force.capacity(), n);
        let b = bed.simulate(n, sine(1e-2, 8.0, 1e4), |_| {}).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn sensor_noise_is_seeded_and_the_adc_quantises() {
        let mut c = BedConfig::table1(&Tuning::optimal(ControllerKind::Lppf)).unwrap();
        c.sensor.noise_rms = 1e-6;
        c.sensor.adc = Some(Adc {
            full_scale: 1e-3,
            bits: 16,
        });
        let lsb = 1e-3 / 32768.0;
        let n = 5_000;
        let a = TestBed::new(c.clone())
            .unwrap()
            .simulate(n, sine(1e-2, 8.0, 1e4), |_| {})
            .unwrap();
        for x in &a.displacement {
            let code = x / lsb;
            assert!((code - code.round()).abs() < 1e-6, "{x} is not on the grid");
        }
        let again = TestBed::new(c.clone())
            .unwrap()
            .simulate(n, sine(1e-2, 8.0, 1e4), |_| {})
            .unwrap();
        assert_eq!(a, again);
        c.sensor.seed += 1;
        let other = TestBed::new(c.clone())
            .unwrap()
            .simulate(n, sine(1e-2, 8.0, 1e4), |_| {})
            .unwrap();
        assert_ne!(a.displacement, other.displacement);
        // Saturation at the ends of the range.
        c.sensor.adc = Some(Adc {
            full_scale: 1e-5,
            bits: 8,
        });
        let clipped = TestBed::new(c)
            .unwrap()
            .simulate(n, sine(1e-2, 8.0, 1e4), |_| {})
            .unwrap();
        let top = clipped.displacement.iter().fold(f64::MIN, |m, &x| m.max(x));
        let bottom = clipped.displacement.iter().fold(f64::MAX, |m, &x| m.min(x));
        assert_eq!((top, bottom), (1e-5 * 127.0 / 128.0, -1e-5));
    }

    #[test]
    fn an_unstable_loop_is_an_error_not_a_panic() {
        // g = g1 / (k_t omega_1^2) above mu^2 = 1 violates eq. (20): a negative net
        // stiffness (with the cubic spring on, it would settle on a buckled equilibrium).
        let mut c = BedConfig::table1(&Tuning::optimal(ControllerKind::Lppf)).unwrap();
        c.controller.params.g1 *= 30.0;
        c.branches.cubic_spring = false;
        let result = TestBed::new(c).unwrap().simulate(200_000, |_| 1e-3, |_| {});
        let Err(e) = result else {
            panic!("the unstable loop ran to the end")
        };
        assert!(matches!(e, TestbedError::Unstable { .. }), "{e}");
        assert!(e.to_string().starts_with("simulation: |x| exceeds"), "{e}");
    }

    #[test]
    fn an_absurd_duration_is_an_error() {
        let e = nppf_bed()
            .simulate(usize::MAX, |_| 0.0, |_| {})
            .unwrap_err();
        assert!(e.to_string().starts_with("duration: "), "{e}");
    }

    #[test]
    fn progress_rises_to_one() {
        let mut seen = Vec::new();
        nppf_bed()
            .simulate(50_000, |_| 0.0, |f| seen.push(f))
            .unwrap();
        assert!(seen.len() > 100 && seen.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(*seen.last().unwrap(), 1.0);
    }

    #[test]
    fn invalid_configurations_name_the_field() {
        let base = BedConfig::default();
        let msg = |f: &dyn Fn(&mut BedConfig)| {
            let mut c = base.clone();
            f(&mut c);
            TestBed::new(c).unwrap_err().to_string()
        };
        assert!(msg(&|c| c.m1 = 0.0).starts_with("m1: must be positive"));
        assert!(msg(&|c| c.k_t = f64::NAN).starts_with("k_t: must be a finite"));
        assert!(msg(&|c| c.zeta = 1.5).starts_with("zeta"));
        assert!(msg(&|c| c.sample_rate = -1.0).starts_with("sample_rate"));
        assert!(msg(&|c| c.sensor.noise_rms = -1.0).starts_with("sensor.noise_rms"));
        assert!(msg(&|c| c.derivative_cutoff_hz = Some(0.0)).starts_with("derivative_cutoff"));
        assert!(msg(&|c| c.controller.params.alpha = -1.0).starts_with("controller.alpha"));
        assert!(msg(&|c| c.sensor.adc = Some(Adc {
            full_scale: 1.0,
            bits: 0
        }))
        .starts_with("sensor.adc.bits"));
        let tuning = Tuning {
            g1: Some(1e9),
            ..Tuning::default()
        };
        let e = BedConfig::table1(&tuning).unwrap_err().to_string();
        assert!(e.starts_with("controller.g1"), "{e}");
        let tuning = Tuning {
            alpha_ratio: 0.0,
            ..Tuning::default()
        };
        let e = BedConfig::table1(&tuning).unwrap_err().to_string();
        assert!(e.starts_with("tuning.alpha_ratio"), "{e}");
    }
}
