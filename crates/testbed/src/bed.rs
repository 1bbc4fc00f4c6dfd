//! The sampled-data loop of section 3 (Figure 7).

use nppf_controller::{Controller, Params};
use num_complex::Complex64;

use crate::config::{BedConfig, ControllerKind};
use crate::error::TestbedError;
use crate::plant::ZohPlant;
use crate::rng::Rng;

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

    fn with_capacity(sample_rate: f64, n: usize) -> Self {
        Self {
            sample_rate,
            disturbance: Vec::with_capacity(n),
            displacement: Vec::with_capacity(n),
            control_force: Vec::with_capacity(n),
        }
    }
}

/// A validated test bed, ready to run: the exact zero-order-hold plant, the discrete
/// compensator and the sensor. Runs do not change it (each starts from rest), so one bed
/// serves any number of tests.
#[derive(Debug, Clone)]
pub struct TestBed {
    config: BedConfig,
    plant: ZohPlant,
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
        Ok(Self {
            config,
            plant,
            controller,
            linear_controller,
            derivative_gain,
        })
    }

    /// The test bed of Table 1 with the optimal controller of this kind.
    pub fn table1(kind: ControllerKind) -> Result<Self, TestbedError> {
        Self::new(BedConfig::table1(&crate::config::Tuning::optimal(kind))?)
    }

    /// The configuration.
    pub fn config(&self) -> &BedConfig {
        &self.config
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
        mut disturbance: D,
        options: RunOptions,
        mut progress: P,
    ) -> Result<Signals, TestbedError> {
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
        let mut out = Signals::with_capacity(fs, samples);
        let mut s = [0.0f64; 2];
        let mut previous = None;
        let mut velocity = 0.0;
        let chunk = (samples / 1000).max(1);
        for n in 0..samples {
            let measured = sensor.measure(s[0]);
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
            self.plant.step(&mut s, force);
            if n % chunk == 0 || n + 1 == samples {
                if !(s[0].abs() <= c.max_displacement && s[1].is_finite()) {
                    return Err(TestbedError::Unstable {
                        time: (n + 1) as f64 / fs,
                    });
                }
                progress((n + 1) as f64 / samples as f64);
            }
        }
        Ok(out)
    }

    /// The receptance `x / F_d` (m/N) of the continuous loop at `freq_hz` with both cubic
    /// branches off: with `C(s) = s^2 + 2 alpha omega_f s + omega_f^2`,
    /// `x / F_d = C / ((m1 s^2 + c s + k_t) C - g1)` (eq. 1-3), `c` the inherent damping
    /// less `g_neg` when that loop is on; `1 / (m1 s^2 + c s + k_t)` without control.
    /// In normalised form this is eq. (7) with the primary's damping added, over `k_t`.
    pub fn linear_receptance(&self, freq_hz: f64) -> Complex64 {
        let c = &self.config;
        let s = Complex64::new(0.0, std::f64::consts::TAU * freq_hz);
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
