//! The LPPF/NPPF compensator of eq. (3) as real-time code: `#![no_std]`, no `alloc`, no
//! allocation and a bounded amount of work per sample.
//!
//! # The law
//!
//! Eq. (2)-(3): the actuator command is `F_a = g1 u` with
//! `u'' + 2 alpha omega_f u' + omega_f^2 u + kappa u^3 = x`, where `x` is the measured
//! displacement (m); `kappa = 0` is the linear controller (LPPF).
//!
//! # Figure 7: the cubic as a feedback around the linear compensator
//!
//! Section 3 implements the cubic term like the artificial Duffing spring: the output `u`
//! of the *linear* compensator `G(s) = 1 / (s^2 + 2 alpha omega_f s + omega_f^2)` goes
//! through the cubic `kappa u^3` and is subtracted from the sensor signal, so the
//! compensator is driven by `e = x - kappa u^3`:
//!
//! ```text
//! u'' + 2 alpha omega_f u' + omega_f^2 u = e = x - kappa u^3
//!   <=>  u'' + 2 alpha omega_f u' + omega_f^2 u + kappa u^3 = x        (eq. 3)
//! ```
//!
//! This crate is built that way: [`Controller::step`] runs the discrete linear
//! compensator on `e_n = x_n - kappa u_n^3`, with the *same* `u_n` it outputs.
//!
//! # Discretisation: Tustin with prewarping at omega_f, as a state-space update
//!
//! The linear part in state space, `z = (u, u')`, `z' = A z + B e`,
//! `A = [[0, 1], [-omega_f^2, -2 alpha omega_f]]`, `B = (0, 1)`, is discretised by the
//! bilinear (Tustin) map `s = c (z - 1) / (z + 1)` with prewarping at omega_f,
//! `c = omega_f / tan(omega_f T / 2)`. That map is the trapezoidal rule with step
//! `h = 2 / c` (slightly less than `T`):
//!
//! ```text
//! (I - h A / 2) z_{n+1} = (I + h A / 2) z_n + (h / 2) B (e_n + e_{n+1})
//! ```
//!
//! so `z_{n+1} = P z_n + d e_n + d e_{n+1}` with `P = (I - hA/2)^{-1} (I + hA/2)` and
//! `d = (I - hA/2)^{-1} (h/2) B`. The discrete frequency response is then exactly the
//! continuous one at a warped frequency, `H_d(e^{j omega T}) = G(j omega_a)` with
//! `omega_a = omega_f tan(omega T / 2) / tan(omega_f T / 2)`: exact at DC and at omega_f
//! (the resonance of the compensator, where the response is most sensitive to frequency
//! errors, whatever alpha), and off by `(omega^2 - omega_f^2) T^2 / 12` in frequency
//! elsewhere (3.3e-4 at 100 Hz and 10 kHz). A zero-order-hold equivalent would instead lag
//! by half a sample (0.031 rad at 100 Hz, a 3 % complex error), and the forward Euler
//! rule is not even stable for small alpha. The states `(u, u')` keep their physical
//! meaning, and the update has no coefficient near the `1 - 2 cos + 1` cancellation of a
//! direct-form biquad.
//!
//! # The algebraic loop
//!
//! Since `d_0 != 0` (Tustin has a direct feed-through), `u_{n+1} = w_0 + d_0 e_{n+1}`
//! and `e_{n+1} = x_{n+1} - kappa u_{n+1}^3` form an algebraic loop. It is solved exactly
//! per sample: `u_{n+1}` is the real root of `kappa d_0 u^3 + u = w_0 + d_0 x_{n+1}`, a
//! cubic with a positive derivative (so one real root), found by Newton's method from
//! the linear value `q = w_0 + d_0 x_{n+1}`. On `[0, q]` the cubic is convex (for `q > 0`;
//! the case `q < 0` is the mirror image) and `q` lies right of the root, so the Newton
//! iterates fall monotonically onto it; with the Table 1 design `kappa d_0 u^2 ~ 1e-7`,
//! and two or three iterations reach rounding level. Using the previous output
//! `u_n` in the cubic instead would put a one-sample delay inside the nonlinear loop and
//! make the scheme first-order in `T`; solving the loop keeps it the second-order
//! trapezoidal rule of eq. (3) itself, for a few flops.
//!
//! ```
//! use nppf_controller::{Controller, Params};
//! // Table 1: omega_1 = sqrt(270.27 / 0.093), g1 = 39000, alpha_opt(g = 0.05), kappa_opt.
//! let params = Params { g1: 39000.0, omega_f: 53.91, alpha: 0.1391, kappa: 1.83e15 };
//! let mut controller = Controller::new(params, 10_000.0).unwrap();
//! let force = controller.step(1e-4); // measured displacement (m) -> actuator force (N)
//! assert!(force > 0.0);
//! controller.reset();
//! ```

#![no_std]
#![forbid(unsafe_code)]

#[cfg(feature = "std")]
extern crate std;

#[cfg(feature = "std")]
pub mod export;

use core::f64::consts::FRAC_PI_2;
use core::fmt;

/// The parameters of eq. (2)-(3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Feedback gain g1 of eq. (2): `F_a = g1 u` (N per unit of u), finite.
    pub g1: f64,
    /// Filter frequency omega_f (rad/s), positive and below the Nyquist frequency
    /// `pi * sample_rate`.
    pub omega_f: f64,
    /// Filter damping ratio alpha, non-negative.
    pub alpha: f64,
    /// Cubic coefficient kappa of eq. (3), non-negative; 0 is the LPPF.
    pub kappa: f64,
}

/// A parameter that [`Controller::new`] refuses; the message names the field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Error {
    /// A NaN or infinite parameter.
    NotFinite {
        /// The parameter.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A parameter outside its admissible range.
    OutOfRange {
        /// The parameter.
        field: &'static str,
        /// What it must be.
        requirement: &'static str,
        /// Its value.
        value: f64,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NotFinite { field, value } => {
                write!(f, "{field}: must be a finite number, got {value}")
            }
            Error::OutOfRange {
                field,
                requirement,
                value,
            } => write!(f, "{field}: must be {requirement}, got {value}"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for Error {}

fn check(
    field: &'static str,
    value: f64,
    requirement: &'static str,
    ok: bool,
) -> Result<f64, Error> {
    if !value.is_finite() {
        Err(Error::NotFinite { field, value })
    } else if !ok {
        Err(Error::OutOfRange {
            field,
            requirement,
            value,
        })
    } else {
        Ok(value)
    }
}

/// Newton iterations allowed per sample; two or three are used for any sensible design,
/// and this bound is reached only when `kappa d_0 x^2` exceeds about 1e100.
const MAX_NEWTON: usize = 200;

/// The NPPF (or, with `kappa = 0`, LPPF) compensator of eq. (3) at a fixed sample rate,
/// with the actuator gain of eq. (2). See the crate docs for the discretisation.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    params: Params,
    sample_rate: f64,
    /// `P = (I - hA/2)^{-1} (I + hA/2)`, row-major.
    p: [f64; 4],
    /// `d = (I - hA/2)^{-1} (h/2) B`.
    d: [f64; 2],
    /// `kappa d_0`, the cubic coefficient of the algebraic loop.
    kd0: f64,
    /// Compensator output u_n (= h(x), eq. 3).
    u: f64,
    /// Its derivative u'_n.
    v: f64,
    /// The compensator's input e_n = x_n - kappa u_n^3 (Figure 7).
    e: f64,
}

impl Controller {
    /// The compensator for `params` sampled at `sample_rate` (Hz), at rest.
    pub fn new(params: Params, sample_rate: f64) -> Result<Self, Error> {
        let fs = check("sample_rate", sample_rate, "positive", sample_rate > 0.0)?;
        check("controller.g1", params.g1, "finite", true)?;
        let w = check(
            "controller.omega_f",
            params.omega_f,
            "positive",
            params.omega_f > 0.0,
        )?;
        // tan(omega_f T / 2) must be finite: omega_f below Nyquist.
        let theta = w / (2.0 * fs);
        check(
            "controller.omega_f",
            w,
            "below the Nyquist frequency pi * sample_rate",
            theta < FRAC_PI_2,
        )?;
        let alpha = check(
            "controller.alpha",
            params.alpha,
            "non-negative",
            params.alpha >= 0.0,
        )?;
        let kappa = check(
            "controller.kappa",
            params.kappa,
            "non-negative",
            params.kappa >= 0.0,
        )?;
        // h = 2 / c with c = omega_f / tan(theta); t = h omega_f / 2 = tan(theta).
        let t = tan(theta);
        let h = 2.0 * t / w;
        let det = 1.0 + 2.0 * alpha * t + t * t;
        let p = [
            (1.0 + 2.0 * alpha * t - t * t) / det,
            h / det,
            -2.0 * t * w / det,
            (1.0 - 2.0 * alpha * t - t * t) / det,
        ];
        let d = [t * t / (w * w * det), t / (w * det)];
        Ok(Self {
            params,
            sample_rate: fs,
            p,
            d,
            kd0: kappa * d[0],
            u: 0.0,
            v: 0.0,
            e: 0.0,
        })
    }

    /// One sample: takes the measured displacement `x_n` (m) and returns the actuator
    /// command `g1 u_n` (eq. 2). A non-finite input makes the state non-finite until
    /// [`Controller::reset`].
    pub fn step(&mut self, measured_displacement: f64) -> f64 {
        let x = measured_displacement;
        let [p00, p01, p10, p11] = self.p;
        let [d0, d1] = self.d;
        let w0 = p00 * self.u + p01 * self.v + d0 * self.e;
        let w1 = p10 * self.u + p11 * self.v + d1 * self.e;
        let q = w0 + d0 * x;
        let u = if self.kd0 == 0.0 {
            q
        } else {
            solve_loop(self.kd0, q)
        };
        let e = x - self.params.kappa * u * u * u;
        self.v = w1 + d1 * e;
        self.u = u;
        self.e = e;
        self.params.g1 * u
    }

    /// Back to rest: `u = u' = 0` and no input.
    pub fn reset(&mut self) {
        self.u = 0.0;
        self.v = 0.0;
        self.e = 0.0;
    }

    /// The compensator output `u_n = h(x)` of the last sample (eq. 2-3).
    pub fn output(&self) -> f64 {
        self.u
    }

    /// The signal at the compensator's input in Figure 7 at the last sample,
    /// `e_n = x_n - kappa u_n^3`.
    pub fn compensator_input(&self) -> f64 {
        self.e
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The sample rate (Hz).
    pub fn sample_rate(&self) -> f64 {
        self.sample_rate
    }
}

/// The real root of `a u^3 + u = q` (`a > 0`): Newton from `q`, which converges
/// monotonically (crate docs, "The algebraic loop").
fn solve_loop(a: f64, q: f64) -> f64 {
    let mut u = q;
    for _ in 0..MAX_NEWTON {
        let u2 = u * u;
        let du = (a * u2 * u + u - q) / (3.0 * a * u2 + 1.0);
        u -= du;
        // Quadratic convergence with a relative constant below 1: once a step is below
        // 1e-9 |u|, the remaining error is below 1e-18 |u|. Also stops on NaN.
        if du.abs() <= 1e-9 * u.abs() || du.is_nan() {
            break;
        }
    }
    u
}

/// `tan(x)` for `0 <= x < pi/2`, without `std` or `libm`: Taylor series of sin and cos on
/// `[0, pi/4]`, and `tan(x) = 1 / tan(pi/2 - x)` above.
fn tan(x: f64) -> f64 {
    if x > core::f64::consts::FRAC_PI_4 {
        return 1.0 / tan_reduced(FRAC_PI_2 - x);
    }
    tan_reduced(x)
}

fn tan_reduced(x: f64) -> f64 {
    let x2 = x * x;
    let (mut s, mut c) = (x, 1.0);
    let (mut ts, mut tc) = (x, 1.0);
    // On [0, pi/4] the terms fall below 1e-17 of the sums by k = 10.
    for k in 1..12 {
        let k = k as f64;
        ts *= -x2 / ((2.0 * k) * (2.0 * k + 1.0));
        tc *= -x2 / ((2.0 * k - 1.0) * (2.0 * k));
        s += ts;
        c += tc;
    }
    s / c
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::vec::Vec;

    /// Table 1 by hand (independent of `nppf-ppf`): `omega_1 = sqrt(k_t / m1)`,
    /// `g = g1 / (k_t omega_1^2)` (eq. 4), `alpha_opt` (eq. 14), `beta` (eq. 37) and
    /// `kappa = beta k3 omega_1^6 / k_t` (eq. 4), with `mu = 1`.
    fn table1() -> Params {
        let (m1, k_t, k3, g1) = (0.093f64, 270.27f64, 2e8f64, 39000.0f64);
        let w1 = (k_t / m1).sqrt();
        let g = g1 / (k_t * w1 * w1);
        let beta = 2.0 * g - 9.0 / 16.0 * g * g;
        Params {
            g1,
            omega_f: w1,
            alpha: (3.0 * g / (4.0 * (2.0 - g))).sqrt(),
            kappa: beta * k3 * w1.powi(6) / k_t,
        }
    }

    /// Complex numbers as `(re, im)`, enough for a 2x2 solve.
    #[derive(Clone, Copy, Debug)]
    struct C(f64, f64);
    impl C {
        fn add(self, o: C) -> C {
            C(self.0 + o.0, self.1 + o.1)
        }
        fn sub(self, o: C) -> C {
            C(self.0 - o.0, self.1 - o.1)
        }
        fn mul(self, o: C) -> C {
            C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
        }
        fn div(self, o: C) -> C {
            let n = o.0 * o.0 + o.1 * o.1;
            C(
                (self.0 * o.0 + self.1 * o.1) / n,
                (self.1 * o.0 - self.0 * o.1) / n,
            )
        }
        fn abs(self) -> f64 {
            self.0.hypot(self.1)
        }
    }

    /// The continuous compensator `G(j omega) = 1 / (omega_f^2 - omega^2 + 2 j alpha
    /// omega_f omega)`.
    fn continuous(p: &Params, omega: f64) -> C {
        let w = p.omega_f;
        C(1.0, 0.0).div(C(w * w - omega * omega, 2.0 * p.alpha * w * omega))
    }

    /// The z-transform of the difference equation `z_{n+1} = P z_n + d (e_n + e_{n+1})`,
    /// `u = z_0`: `U/X = [1 0] (zI - P)^{-1} d (1 + z)` at `z = e^{j omega T}`.
    fn discrete(c: &Controller, omega: f64) -> C {
        let wt = omega / c.sample_rate;
        let z = C(wt.cos(), wt.sin());
        let [p00, p01, p10, p11] = c.p;
        let (a, b) = (z.sub(C(p00, 0.0)), C(-p01, 0.0));
        let (cc, dd) = (C(-p10, 0.0), z.sub(C(p11, 0.0)));
        let det = a.mul(dd).sub(b.mul(cc));
        let rhs = (
            C(c.d[0], 0.0).mul(z.add(C(1.0, 0.0))),
            C(c.d[1], 0.0).mul(z.add(C(1.0, 0.0))),
        );
        // First component of the solution by Cramer's rule.
        rhs.0.mul(dd).sub(b.mul(rhs.1)).div(det)
    }

    fn relative_error(a: C, b: C) -> f64 {
        a.sub(b).abs() / b.abs()
    }

    #[test]
    fn tan_matches_std() {
        for i in 0..2000 {
            let x = i as f64 / 2000.0 * (FRAC_PI_2 - 1e-6);
            let (a, b) = (tan(x), x.tan());
            // Relative to the condition number x (1 + tan^2) / tan of tan itself.
            let cond = if x > 0.0 { x * (1.0 + b * b) / b } else { 1.0 };
            assert!(
                (a - b).abs() <= 1e-15 * (1.0 + cond) * b.abs(),
                "x {x}: {a} vs {b}"
            );
        }
    }

    #[test]
    fn frequency_response_within_1_percent_of_continuous_up_to_100_hz() {
        let fs = 10_000.0;
        for ratio in [1.0, 0.01, 0.1, 10.0, 100.0] {
            let p = Params {
                alpha: ratio * table1().alpha,
                ..table1()
            };
            let c = Controller::new(p, fs).unwrap();
            let mut worst: f64 = 0.0;
            for i in 0..=400 {
                // 0.1 Hz to 100 Hz, log-spaced, plus omega_f itself.
                let f = 0.1 * 1000f64.powf(i as f64 / 400.0);
                for omega in [2.0 * std::f64::consts::PI * f, p.omega_f] {
                    worst = worst.max(relative_error(discrete(&c, omega), continuous(&p, omega)));
                }
            }
            // Frequency warping (omega^2 - omega_f^2) T^2 / 12 = 3.3e-4 at 100 Hz, times
            // the slope of the response: well inside the 1 % the issue asks.
            assert!(worst < 1e-2, "alpha ratio {ratio}: worst error {worst}");
            std::println!("alpha ratio {ratio}: worst FRF error up to 100 Hz {worst:.2e}");
            if ratio == 1.0 {
                assert!(worst < 1e-3, "Table 1 design: worst error {worst}");
            }
            // Exact at DC and at omega_f (prewarping).
            for omega in [1e-9, p.omega_f] {
                let e = relative_error(discrete(&c, omega), continuous(&p, omega));
                assert!(e < 1e-9, "alpha ratio {ratio}, omega {omega}: {e}");
            }
        }
    }

    #[test]
    fn simulated_sines_follow_the_z_transform() {
        let fs = 10_000.0;
        let p = Params {
            kappa: 0.0,
            ..table1()
        };
        let mut c = Controller::new(p, fs).unwrap();
        for f in [0.5, 5.0, 8.58, 20.0, 50.0, 100.0] {
            c.reset();
            let omega = 2.0 * std::f64::consts::PI * f;
            // 6 s of settling (decay rate alpha omega_f = 7.5 / s), then a least-squares
            // fit of u_n = a cos + b sin over a whole number of periods.
            let settle = (6.0 * fs) as usize;
            let fit = (fs * (1.0 / f).max(1.0)).round() as usize;
            let (mut scc, mut scs, mut sss, mut suc, mut sus) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for n in 0..settle + fit {
                let t = n as f64 / fs;
                let (co, si) = ((omega * t).cos(), (omega * t).sin());
                let force = c.step(co);
                assert_eq!(force, p.g1 * c.output());
                if n >= settle {
                    let u = c.output();
                    scc += co * co;
                    scs += co * si;
                    sss += si * si;
                    suc += u * co;
                    sus += u * si;
                }
            }
            let det = scc * sss - scs * scs;
            let a = (suc * sss - sus * scs) / det;
            let b = (sus * scc - suc * scs) / det;
            // x = cos -> u = Re(H e^{j omega t}) = Re(H) cos - Im(H) sin.
            let measured = C(a, -b);
            let z = discrete(&c, omega);
            assert!(
                relative_error(measured, z) < 1e-8,
                "{f} Hz: {measured:?} vs {z:?}"
            );
            let e = relative_error(measured, continuous(&p, omega));
            assert!(e < 1e-3, "{f} Hz: error against continuous {e}");
        }
    }

    /// Eq. (3) by classical RK4 with step `h`, from rest at `t = t0`, with a constant
    /// input `x`; returns `u` at `t_k = t0 + k * stride * h`.
    fn rk4_eq3(p: &Params, x: f64, h: f64, stride: usize, count: usize) -> Vec<f64> {
        let w = p.omega_f;
        let f = |u: f64, v: f64| {
            (
                v,
                x - 2.0 * p.alpha * w * v - w * w * u - p.kappa * u * u * u,
            )
        };
        let (mut u, mut v) = (0.0, 0.0);
        let mut out = Vec::with_capacity(count);
        for k in 0..count * stride {
            if k % stride == 0 {
                out.push(u);
            }
            let (k1u, k1v) = f(u, v);
            let (k2u, k2v) = f(u + 0.5 * h * k1u, v + 0.5 * h * k1v);
            let (k3u, k3v) = f(u + 0.5 * h * k2u, v + 0.5 * h * k2v);
            let (k4u, k4v) = f(u + h * k3u, v + h * k3v);
            u += h / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
            v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        }
        out
    }

    /// Largest error of the discrete NPPF step response over 1 s, relative to max |u|.
    /// The input is `x_n = X` for `n >= 0` from rest (`x_{-1} = 0`); the trapezoidal rule
    /// sees it as a ramp over `[-T, 0]`, which is a step at `-T/2` to second order, so
    /// the reference starts there.
    fn step_response_error(p: &Params, fs: f64, x: f64) -> (f64, f64) {
        let mut c = Controller::new(*p, fs).unwrap();
        let sub = 40;
        let samples = fs as usize;
        // Reference on t = -T/2 + k h, h = T / sub: sample n is at k = sub/2 + n sub.
        let reference = rk4_eq3(p, x, 1.0 / (fs * sub as f64), sub / 2, 2 * samples + 2);
        let (mut worst, mut peak): (f64, f64) = (0.0, 0.0);
        for n in 0..samples {
            c.step(x);
            let r = reference[1 + 2 * n];
            worst = worst.max((c.output() - r).abs());
            peak = peak.max(r.abs());
        }
        (worst / peak, peak)
    }

    #[test]
    fn nppf_step_response_is_eq_3_to_second_order() {
        let p = table1();
        let x = 2e-3;
        let (e10, peak) = step_response_error(&p, 10_000.0, x);
        // The cubic matters here: kappa u^3 is a good part of x at the peak.
        assert!(p.kappa * peak.powi(3) > 0.3 * x, "peak u {peak}");
        assert!(e10 < 1e-4, "error at 10 kHz: {e10}");
        let (e5, _) = step_response_error(&p, 5_000.0, x);
        let (e20, _) = step_response_error(&p, 20_000.0, x);
        // Second order: the error falls about 16-fold from 5 kHz to 20 kHz.
        assert!(e5 / e20 > 10.0, "errors {e5} {e10} {e20}");
        std::println!(
            "NPPF step response errors: 5 kHz {e5:.2e}, 10 kHz {e10:.2e}, 20 kHz {e20:.2e}"
        );
    }

    #[test]
    fn figure_7_structure_is_the_linear_compensator_on_x_minus_kappa_u3() {
        // The NPPF is, sample by sample, the LPPF driven by e_n = x_n - kappa u_n^3 with
        // its own output u_n: that is the loop of Figure 7, and (crate docs) eq. (3).
        let p = table1();
        let fs = 10_000.0;
        let mut nppf = Controller::new(p, fs).unwrap();
        let mut lppf = Controller::new(Params { kappa: 0.0, ..p }, fs).unwrap();
        let mut worst: f64 = 0.0;
        for n in 0..20_000 {
            let t = n as f64 / fs;
            let x = 1.5e-3 * (2.0 * std::f64::consts::PI * 9.0 * t).sin() + 5e-4;
            nppf.step(x);
            let u = nppf.output();
            let e = x - p.kappa * u * u * u;
            assert_eq!(nppf.compensator_input(), e);
            lppf.step(e);
            worst = worst.max((lppf.output() - u).abs() / u.abs().max(1e-7));
        }
        assert!(worst < 1e-12, "worst relative difference {worst}");
    }

    #[test]
    fn loop_solve_is_exact_and_monotone() {
        for a in [0.0, 1e-12, 1.0, 1e6, 1e30, 1e90] {
            for q in [0.0, 1e-9, -1e-7, 1.0, -3.0, 1e5] {
                let u = solve_loop(a, q);
                let residual = a * u * u * u + u - q;
                let scale = q.abs().max(f64::MIN_POSITIVE);
                assert!(
                    residual.abs() <= 1e-14 * scale,
                    "a {a} q {q}: residual {residual}"
                );
                assert!(u * q >= 0.0 && u.abs() <= q.abs());
            }
        }
    }

    #[test]
    fn dc_gain_and_reset() {
        let p = Params {
            kappa: 0.0,
            ..table1()
        };
        let mut c = Controller::new(p, 10_000.0).unwrap();
        let first: Vec<f64> = (0..100).map(|_| c.step(1e-3)).collect();
        for _ in 0..100_000 {
            c.step(1e-3);
        }
        let expected = p.g1 * 1e-3 / (p.omega_f * p.omega_f);
        assert!((c.step(1e-3) / expected - 1.0).abs() < 1e-12);
        c.reset();
        let again: Vec<f64> = (0..100).map(|_| c.step(1e-3)).collect();
        assert_eq!(first, again);
    }

    #[test]
    fn invalid_parameters_name_the_field() {
        let p = table1();
        let msg = |r: Result<Controller, Error>| std::format!("{}", r.unwrap_err());
        assert!(msg(Controller::new(p, 0.0)).starts_with("sample_rate: must be positive"));
        assert!(msg(Controller::new(p, f64::NAN)).starts_with("sample_rate: must be a finite"));
        let bad = |q: Params| msg(Controller::new(q, 10_000.0));
        assert!(bad(Params {
            g1: f64::INFINITY,
            ..p
        })
        .starts_with("controller.g1"));
        assert!(
            bad(Params { omega_f: -1.0, ..p }).starts_with("controller.omega_f: must be positive")
        );
        assert!(bad(Params {
            omega_f: 40_000.0,
            ..p
        })
        .starts_with("controller.omega_f: must be below"));
        assert!(bad(Params { alpha: -0.1, ..p }).starts_with("controller.alpha"));
        assert!(bad(Params { kappa: -1.0, ..p }).starts_with("controller.kappa"));
    }
}
