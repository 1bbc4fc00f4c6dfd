//! Multi-harmonic balance of `M q'' + C q' + K q + f_nl(q, q') = f cos(Ω t)`.
//!
//! Each DOF is `q_i(t) = a0 + Σ_{k=1..H} a_k cos(kΩt) + b_k sin(kΩt)`. The unknown
//! vector `X` is harmonic-major: coefficient slot `c` (0 → `a0`, `2k−1` → `a_k`,
//! `2k` → `b_k`) of DOF `i` sits at `X[c N + i]`, so `X` has `N (2H + 1)` entries.
//!
//! The nonlinear forces are evaluated by the alternating frequency-time (AFT) method:
//! coefficients → time samples by an inverse real FFT, `f_nl` sample by sample, back to
//! coefficients by a forward real FFT. The Jacobian is analytic: the Galerkin projection of
//! `∂f_nl/∂q` and `∂f_nl/∂q'` evaluated at the same samples. Hysteretic (Jenkins) elements
//! are evaluated along the samples in order ([`crate::elements::Jenkins::periodic_loop`]);
//! their force at a sticking sample also depends on the displacement at the last slip, a
//! term of the Jacobian off the time diagonal that is projected separately. No method
//! allocates.

mod signal;

pub use signal::{amplitude_h1, max_abs, time_value, truncation};

use std::f64::consts::PI;
use std::sync::Arc;

use num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};

use crate::elements::SLIPPING;
use crate::system::{MechanicalSystem, NonlinearElement};
use crate::EngineError;

/// Largest number of harmonics accepted.
pub const MAX_HARMONICS: usize = 64;

/// Default AFT samples per coefficient slot (`2H + 1` slots) when some element is not a
/// polynomial (saturation, gap, friction, quadratic damper, Jenkins): their forces have
/// kinks or steep slopes, so their harmonics decay slowly and fold back onto the kept ones
/// unless the period is sampled finely. 16 per slot (256 samples at `H = 5`, 1024 at
/// `H = 25`, after rounding up to a power of two) keeps the aliased part of a kinked force
/// (harmonics decaying as `1/k²`) below about `1e-3` of the first harmonic.
pub const NON_SMOOTH_SAMPLES_PER_SLOT: usize = 16;

/// Options of the harmonic balance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HbOptions {
    /// Highest harmonic `H` (the paper uses 5).
    pub harmonics: usize,
    /// Time samples per period for the AFT; `None` chooses the smallest power of two that
    /// leaves the products of the polynomial elements unaliased, and at least
    /// [`NON_SMOOTH_SAMPLES_PER_SLOT`]` (2H + 1)` when an element is not polynomial.
    pub time_samples: Option<usize>,
}

impl Default for HbOptions {
    fn default() -> Self {
        Self {
            harmonics: 5,
            time_samples: None,
        }
    }
}

/// Index of the coefficient slot of `cos(kΩt)` (`a_k`).
pub fn cos_slot(k: usize) -> usize {
    if k == 0 {
        0
    } else {
        2 * k - 1
    }
}

/// Index of the coefficient slot of `sin(kΩt)` (`b_k`, `k ≥ 1`).
pub fn sin_slot(k: usize) -> usize {
    2 * k
}

/// The harmonic-balance residual `R(X, Ω)` of a system, with its analytic derivatives and
/// the matrices of Hill's eigenvalue problem. Holds all scratch memory.
pub struct HarmonicBalance<'a> {
    system: &'a MechanicalSystem,
    h: usize,
    ns: usize,
    /// `phi[c * ns + j]`: basis function of slot `c` at sample `j`.
    phi: Vec<f64>,
    forward: Arc<dyn RealToComplex<f64>>,
    inverse: Arc<dyn ComplexToReal<f64>>,
    spectrum: Vec<Complex<f64>>,
    fft_scratch: Vec<Complex<f64>>,
    samples: Vec<f64>,
    /// Time samples of `q` and `q'`: `[dof * ns + j]`.
    q_t: Vec<f64>,
    qd_t: Vec<f64>,
    /// Time samples of `f_nl`: `[dof * ns + j]`.
    f_t: Vec<f64>,
    /// Jacobian samples: `[j * N² + i * N + l]`.
    dq_t: Vec<f64>,
    dqd_t: Vec<f64>,
    q_j: Vec<f64>,
    qd_j: Vec<f64>,
    f_j: Vec<f64>,
    weights: Vec<f64>,
    /// `cos kθ_j`, `sin kθ_j` for `k = 0..=2H` (`[k * ns + j]`), and the sums of
    /// [`Self::fourier_sums`].
    cos_2h: Vec<f64>,
    sin_2h: Vec<f64>,
    sums_cos: Vec<f64>,
    sums_sin: Vec<f64>,
    /// Hysteretic elements: relative displacement and force samples of one element, the
    /// anchors of every Jenkins element (`[e * ns + j]`), and the `slots × slots` memory
    /// block of one element's Jacobian.
    hyst_r: Vec<f64>,
    hyst_f: Vec<f64>,
    anchors: Vec<usize>,
    memory: Vec<f64>,
    nonlinear_scale: f64,
}

impl<'a> HarmonicBalance<'a> {
    pub fn new(system: &'a MechanicalSystem, options: HbOptions) -> Result<Self, EngineError> {
        let h = options.harmonics;
        if h == 0 {
            return Err(EngineError::InvalidInput(
                "harmonics: must be at least 1".into(),
            ));
        }
        if h > MAX_HARMONICS {
            return Err(EngineError::InvalidInput(format!(
                "harmonics: at most {MAX_HARMONICS} (the dense Hill eigenproblem grows as H³)"
            )));
        }
        let mut degree = 1;
        let mut polynomial = true;
        for e in system.nonlinear() {
            match e.polynomial_degree() {
                Some(d) => degree = degree.max(d as usize),
                None => polynomial = false,
            }
        }
        let mut needed = (degree + 1) * h + 1;
        if !polynomial {
            needed = needed.max(NON_SMOOTH_SAMPLES_PER_SLOT * (2 * h + 1));
        }
        let ns = match options.time_samples {
            Some(ns) if ns < 2 * h + 2 => {
                return Err(EngineError::InvalidInput(format!(
                    "time_samples: {ns} samples cannot resolve {h} harmonics (need at least {})",
                    2 * h + 2
                )))
            }
            Some(ns) => ns,
            None => needed.next_power_of_two(),
        };
        let mut planner = RealFftPlanner::<f64>::new();
        let forward = planner.plan_fft_forward(ns);
        let inverse = planner.plan_fft_inverse(ns);
        let scratch_len = forward.get_scratch_len().max(inverse.get_scratch_len());
        let slots = 2 * h + 1;
        let mut phi = vec![0.0; slots * ns];
        for j in 0..ns {
            let theta = 2.0 * PI * j as f64 / ns as f64;
            phi[j] = 1.0;
            for k in 1..=h {
                let (s, c) = (k as f64 * theta).sin_cos();
                phi[cos_slot(k) * ns + j] = c;
                phi[sin_slot(k) * ns + j] = s;
            }
        }
        let mut cos_2h = vec![0.0; (2 * h + 1) * ns];
        let mut sin_2h = vec![0.0; (2 * h + 1) * ns];
        for k in 0..=2 * h {
            for j in 0..ns {
                let (s, c) = (2.0 * PI * ((k * j) % ns) as f64 / ns as f64).sin_cos();
                cos_2h[k * ns + j] = c;
                sin_2h[k * ns + j] = s;
            }
        }
        let n = system.dofs();
        Ok(Self {
            system,
            h,
            ns,
            phi,
            cos_2h,
            sin_2h,
            sums_cos: vec![0.0; 2 * h + 1],
            sums_sin: vec![0.0; 2 * h + 1],
            forward,
            inverse,
            spectrum: vec![Complex::new(0.0, 0.0); ns / 2 + 1],
            fft_scratch: vec![Complex::new(0.0, 0.0); scratch_len],
            samples: vec![0.0; ns],
            q_t: vec![0.0; n * ns],
            qd_t: vec![0.0; n * ns],
            f_t: vec![0.0; n * ns],
            dq_t: vec![0.0; ns * n * n],
            dqd_t: vec![0.0; ns * n * n],
            q_j: vec![0.0; n],
            qd_j: vec![0.0; n],
            f_j: vec![0.0; n],
            weights: vec![0.0; ns],
            hyst_r: vec![0.0; ns],
            hyst_f: vec![0.0; ns],
            anchors: vec![SLIPPING; system.internal_states() * ns],
            memory: vec![
                0.0;
                if system.internal_states() > 0 {
                    slots * slots
                } else {
                    0
                }
            ],
            nonlinear_scale: 1.0,
        })
    }

    pub fn system(&self) -> &MechanicalSystem {
        self.system
    }
    /// Highest harmonic `H`.
    pub fn harmonics(&self) -> usize {
        self.h
    }
    /// AFT time samples per period.
    pub fn time_samples(&self) -> usize {
        self.ns
    }
    /// Number of unknowns `N (2H + 1)`.
    pub fn len(&self) -> usize {
        self.system.dofs() * (2 * self.h + 1)
    }
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The linear part `Z(Ω) X − F` (harmonic k: dynamic stiffness `K − (kΩ)² M` on the
    /// diagonal blocks, `± kΩ C` coupling cosine and sine) added into `r`.
    fn add_linear(&self, x: &[f64], omega: f64, r: &mut [f64]) {
        let sys = self.system;
        let n = sys.dofs();
        let (m, c, k) = (sys.mass(), sys.damping(), sys.stiffness());
        for i in 0..n {
            for l in 0..n {
                r[i] += k[(i, l)] * x[l];
            }
        }
        for kh in 1..=self.h {
            let w = kh as f64 * omega;
            let (ca, sb) = (cos_slot(kh) * n, sin_slot(kh) * n);
            for i in 0..n {
                let mut rc = 0.0;
                let mut rs = 0.0;
                for l in 0..n {
                    let d = k[(i, l)] - w * w * m[(i, l)];
                    let wc = w * c[(i, l)];
                    rc += d * x[ca + l] + wc * x[sb + l];
                    rs += d * x[sb + l] - wc * x[ca + l];
                }
                r[ca + i] += rc;
                r[sb + i] += rs;
            }
        }
        for i in 0..n {
            r[cos_slot(1) * n + i] -= sys.forcing()[i];
        }
    }

    /// Fills `q_t`, `qd_t` from the coefficients by inverse real FFTs.
    fn synthesise(&mut self, x: &[f64], omega: f64) {
        let n = self.system.dofs();
        let ns = self.ns;
        for i in 0..n {
            for pass in 0..2 {
                self.spectrum.fill(Complex::new(0.0, 0.0));
                // The unnormalised inverse transform sums Z_k e^{ikθ} over k = 0..ns−1, so
                // a0 + Σ a_k cos kθ + b_k sin kθ needs Z_0 = a0 and Z_k = (a_k − i b_k)/2
                // (ns ≥ 2H + 2 keeps every harmonic below the Nyquist bin).
                self.spectrum[0] = Complex::new(if pass == 0 { x[i] } else { 0.0 }, 0.0);
                for k in 1..=self.h {
                    let (a, b) = (x[cos_slot(k) * n + i], x[sin_slot(k) * n + i]);
                    let (a, b) = if pass == 0 {
                        (a, b)
                    } else {
                        let w = k as f64 * omega;
                        (w * b, -w * a)
                    };
                    self.spectrum[k] = Complex::new(0.5 * a, -0.5 * b);
                }
                let out = if pass == 0 {
                    &mut self.q_t[i * ns..(i + 1) * ns]
                } else {
                    &mut self.qd_t[i * ns..(i + 1) * ns]
                };
                // Lengths are fixed at construction and the spectrum is Hermitian-valid,
                // so the transform cannot fail.
                self.inverse
                    .process_with_scratch(&mut self.spectrum, out, &mut self.fft_scratch)
                    .expect("inverse FFT lengths fixed at construction");
            }
        }
    }

    /// Adds the Fourier coefficients (slots up to `H`) of the `ns` samples in `self.samples`
    /// for DOF `i` into `r`.
    fn project_samples(&mut self, i: usize, r: &mut [f64]) {
        let n = self.system.dofs();
        let ns = self.ns as f64;
        self.forward
            .process_with_scratch(&mut self.samples, &mut self.spectrum, &mut self.fft_scratch)
            .expect("forward FFT lengths fixed at construction");
        r[i] += self.spectrum[0].re / ns;
        for k in 1..=self.h {
            let scale = 2.0 / ns;
            r[cos_slot(k) * n + i] += scale * self.spectrum[k].re;
            r[sin_slot(k) * n + i] -= scale * self.spectrum[k].im;
        }
    }

    /// The residual `R(X, Ω)` into `r`.
    pub fn residual(&mut self, x: &[f64], omega: f64, r: &mut [f64]) {
        r.fill(0.0);
        self.add_linear(x, omega, r);
        self.add_nonlinear(x, omega, r);
    }

    /// Adds the Fourier coefficients of `f_nl(q(t), q'(t))` (times the nonlinear scale)
    /// alone into `r`: the nonlinear part of [`Self::residual`].
    pub fn add_nonlinear(&mut self, x: &[f64], omega: f64, r: &mut [f64]) {
        if !self.system.is_linear() {
            self.synthesise(x, omega);
            self.nonlinear_samples(false);
            self.project_forces(r);
        }
    }

    /// Adds the Fourier coefficients of the sampled nonlinear forces `f_t` into `r`.
    fn project_forces(&mut self, r: &mut [f64]) {
        let ns = self.ns;
        for i in 0..self.system.dofs() {
            self.samples
                .copy_from_slice(&self.f_t[i * ns..(i + 1) * ns]);
            self.project_samples(i, r);
        }
    }

    /// Multiplies every nonlinear force by `scale` (1 by default): `scale = 0` is the
    /// linear system, used as the start of a homotopy towards the nonlinear one.
    pub fn set_nonlinear_scale(&mut self, scale: f64) {
        self.nonlinear_scale = scale;
    }

    /// The factor on every nonlinear force ([`Self::set_nonlinear_scale`]).
    pub fn nonlinear_scale(&self) -> f64 {
        self.nonlinear_scale
    }

    /// Evaluates `f_nl` (and, with `jacobian`, its derivatives) at every time sample.
    fn nonlinear_samples(&mut self, jacobian: bool) {
        let n = self.system.dofs();
        let ns = self.ns;
        for j in 0..ns {
            for i in 0..n {
                self.q_j[i] = self.q_t[i * ns + j];
                self.qd_j[i] = self.qd_t[i * ns + j];
            }
            self.system
                .memoryless_force(&self.q_j, &self.qd_j, &mut self.f_j);
            for i in 0..n {
                self.f_t[i * ns + j] = self.nonlinear_scale * self.f_j[i];
            }
            if jacobian {
                let nn = n * n;
                let (dq, dqd) = (
                    &mut self.dq_t[j * nn..(j + 1) * nn],
                    &mut self.dqd_t[j * nn..(j + 1) * nn],
                );
                self.system
                    .memoryless_jacobian(&self.q_j, &self.qd_j, dq, dqd);
                if self.nonlinear_scale != 1.0 {
                    let c = self.nonlinear_scale;
                    dq.iter_mut().chain(dqd.iter_mut()).for_each(|v| *v *= c);
                }
            }
        }
        if self.system.internal_states() > 0 {
            self.hysteretic_samples(jacobian);
        }
    }

    /// Adds the forces of the Jenkins elements, each run along the period in order, into
    /// `f_t`, their anchors into `anchors` and (with `jacobian`) the time-diagonal part of
    /// their derivatives, `k` at every sticking sample, into `dq_t`.
    fn hysteretic_samples(&mut self, jacobian: bool) {
        let sys = self.system;
        let n = sys.dofs();
        let (ns, nn) = (self.ns, n * n);
        let scale = self.nonlinear_scale;
        let mut index = 0;
        for e in sys.nonlinear() {
            let NonlinearElement::Jenkins { dof, to, law } = e else {
                continue;
            };
            let (dof, to) = (*dof, *to);
            for j in 0..ns {
                self.hyst_r[j] = self.q_t[dof * ns + j] - to.map_or(0.0, |t| self.q_t[t * ns + j]);
            }
            let anchors = &mut self.anchors[index * ns..(index + 1) * ns];
            index += 1;
            law.periodic_loop(&self.hyst_r, &mut self.hyst_f, anchors);
            for j in 0..ns {
                let f = scale * self.hyst_f[j];
                self.f_t[dof * ns + j] += f;
                if let Some(t) = to {
                    self.f_t[t * ns + j] -= f;
                }
                if jacobian && anchors[j] != SLIPPING {
                    let d = scale * law.stiffness;
                    let dq = &mut self.dq_t[j * nn..(j + 1) * nn];
                    dq[dof * n + dof] += d;
                    if let Some(t) = to {
                        dq[dof * n + t] -= d;
                        dq[t * n + dof] -= d;
                        dq[t * n + t] += d;
                    }
                }
            }
        }
    }

    /// Adds the off-diagonal (memory) part of the Jenkins elements' Jacobian into `jx`: a
    /// sticking sample `j` anchored at the slip sample `s` has `∂f_j/∂r_s = −k`, whose
    /// Galerkin projection is `(c_c / ns) Σ_j φ_c(j) (−k) φ_m(s_j)` for the rows of `dof`
    /// and `to` (signs of `r = q[dof] − q[to]`). Must follow [`Self::nonlinear_samples`].
    fn add_memory_jacobian(&mut self, jx: &mut [f64]) {
        let sys = self.system;
        let n = sys.dofs();
        let (ns, len, slots) = (self.ns, self.len(), 2 * self.h + 1);
        let mut index = 0;
        for e in sys.nonlinear() {
            let NonlinearElement::Jenkins { dof, to, law } = e else {
                continue;
            };
            let anchors = &self.anchors[index * ns..(index + 1) * ns];
            index += 1;
            if !anchors.iter().any(|&s| s < ns) {
                continue;
            }
            let kk = -self.nonlinear_scale * law.stiffness;
            for c in 0..slots {
                let ck = if c == 0 { 1.0 } else { 2.0 } / ns as f64;
                for m in 0..slots {
                    let mut sum = 0.0;
                    for (j, &s) in anchors.iter().enumerate() {
                        if s < ns {
                            sum += self.phi[c * ns + j] * self.phi[m * ns + s];
                        }
                    }
                    self.memory[c * slots + m] = ck * kk * sum;
                }
            }
            let sides = [(*dof, 1.0), (to.unwrap_or(usize::MAX), -1.0)];
            for &(i, si) in sides.iter().filter(|s| s.0 < n) {
                for &(l, sl) in sides.iter().filter(|s| s.0 < n) {
                    for c in 0..slots {
                        for m in 0..slots {
                            jx[(c * n + i) * len + m * n + l] +=
                                si * sl * self.memory[c * slots + m];
                        }
                    }
                }
            }
        }
    }

    /// The residual `r = R(X, Ω)`, its Jacobian `jx = ∂R/∂X` (row-major, `len × len`) and
    /// `jo = ∂R/∂Ω`.
    pub fn residual_jacobian(
        &mut self,
        x: &[f64],
        omega: f64,
        r: &mut [f64],
        jx: &mut [f64],
        jo: &mut [f64],
    ) {
        r.fill(0.0);
        self.add_linear(x, omega, r);
        self.linear_jacobian(omega, jx, jo, x);
        self.add_nonlinear_jacobian(x, omega, r, jx, jo);
    }

    /// Adds the nonlinear part alone of [`Self::residual_jacobian`] (the coefficients of
    /// `f_nl` into `r`, their Galerkin derivatives into `jx` and `jo`).
    pub fn add_nonlinear_jacobian(
        &mut self,
        x: &[f64],
        omega: f64,
        r: &mut [f64],
        jx: &mut [f64],
        jo: &mut [f64],
    ) {
        let n = self.system.dofs();
        let len = self.len();
        if self.system.is_linear() {
            return;
        }
        self.synthesise(x, omega);
        self.nonlinear_samples(true);
        self.project_forces(r);
        let ns = self.ns;
        let slots = 2 * self.h + 1;
        let nn = n * n;
        let harmonic = |c: usize| ((c + 1) / 2, c > 0 && c % 2 == 0);
        for i in 0..n {
            for l in 0..n {
                let mut any_q = false;
                let mut any_qd = false;
                for j in 0..ns {
                    any_q |= self.dq_t[j * nn + i * n + l] != 0.0;
                    any_qd |= self.dqd_t[j * nn + i * n + l] != 0.0;
                }
                if any_q {
                    self.fourier_sums(|t, j| t.dq_t[j * nn + i * n + l]);
                    for c in 0..slots {
                        let ck = if c == 0 { 1.0 } else { 2.0 } / ns as f64;
                        let (a, a_sin) = harmonic(c);
                        let row = (c * n + i) * len;
                        for m in 0..slots {
                            let (b, b_sin) = harmonic(m);
                            jx[row + m * n + l] += ck * self.product_sum(a, a_sin, b, b_sin);
                        }
                    }
                }
                if any_qd {
                    self.fourier_sums(|t, j| t.dqd_t[j * nn + i * n + l]);
                    for c in 0..slots {
                        let ck = if c == 0 { 1.0 } else { 2.0 } / ns as f64;
                        let (a, a_sin) = harmonic(c);
                        let row = c * n + i;
                        let so: f64 = (0..ns)
                            .map(|j| {
                                self.phi[c * ns + j]
                                    * self.dqd_t[j * nn + i * n + l]
                                    * self.qd_t[l * ns + j]
                            })
                            .sum();
                        jo[row] += ck * so / omega;
                        // d/dθ of cos bθ is −b sin bθ, of sin bθ is b cos bθ.
                        for m in 1..slots {
                            let (b, b_sin) = harmonic(m);
                            let d = if b_sin {
                                b as f64 * self.product_sum(a, a_sin, b, false)
                            } else {
                                -(b as f64) * self.product_sum(a, a_sin, b, true)
                            };
                            jx[row * len + m * n + l] += omega * ck * d;
                        }
                    }
                }
            }
        }
        if self.system.internal_states() > 0 {
            self.add_memory_jacobian(jx);
        }
    }

    /// `sums_cos[k] = Σ_j g_j cos kθ_j`, `sums_sin[k] = Σ_j g_j sin kθ_j` for `k = 0..=2H`,
    /// `g_j = sample(self, j)`: with them each entry of a Galerkin block
    /// `Σ_j φ_c g_j φ_m` is one [`Self::product_sum`], `O(H)` sums of `ns` terms instead
    /// of the `O(H²)` of summing every product of basis functions.
    fn fourier_sums(&mut self, sample: impl Fn(&Self, usize) -> f64) {
        let ns = self.ns;
        for j in 0..ns {
            self.weights[j] = sample(self, j);
        }
        for k in 0..=2 * self.h {
            let (cos, sin) = (&self.cos_2h[k * ns..], &self.sin_2h[k * ns..]);
            let (mut c, mut s) = (0.0, 0.0);
            for j in 0..ns {
                c += self.weights[j] * cos[j];
                s += self.weights[j] * sin[j];
            }
            self.sums_cos[k] = c;
            self.sums_sin[k] = s;
        }
    }

    /// `Σ_j g_j φ(θ_j) ψ(θ_j)` for `φ = cos aθ` (or `sin aθ` if `a_sin`) and `ψ = cos bθ`
    /// (or `sin bθ`), from the sums of [`Self::fourier_sums`] by the product-to-sum
    /// identities, which hold at every sample (so the discrete sums are exactly those of
    /// the products).
    fn product_sum(&self, a: usize, a_sin: bool, b: usize, b_sin: bool) -> f64 {
        let (cs, ss) = (&self.sums_cos, &self.sums_sin);
        let (d, p) = (a.abs_diff(b), a + b);
        // Σ g sin((a − b)θ).
        let sd = if a >= b { ss[d] } else { -ss[d] };
        0.5 * match (a_sin, b_sin) {
            (false, false) => cs[d] + cs[p],
            (false, true) => ss[p] - sd,
            (true, false) => ss[p] + sd,
            (true, true) => cs[d] - cs[p],
        }
    }

    /// `jx` = Jacobian of the linear part, `jo` = its Ω-derivative (overwrites both).
    fn linear_jacobian(&self, omega: f64, jx: &mut [f64], jo: &mut [f64], x: &[f64]) {
        let sys = self.system;
        let n = sys.dofs();
        let len = self.len();
        let (m, c, k) = (sys.mass(), sys.damping(), sys.stiffness());
        jx.fill(0.0);
        jo.fill(0.0);
        for i in 0..n {
            for l in 0..n {
                jx[i * len + l] = k[(i, l)];
            }
        }
        for kh in 1..=self.h {
            let kf = kh as f64;
            let w = kf * omega;
            let (ca, sb) = (cos_slot(kh) * n, sin_slot(kh) * n);
            for i in 0..n {
                for l in 0..n {
                    let d = k[(i, l)] - w * w * m[(i, l)];
                    let wc = w * c[(i, l)];
                    jx[(ca + i) * len + ca + l] = d;
                    jx[(ca + i) * len + sb + l] = wc;
                    jx[(sb + i) * len + sb + l] = d;
                    jx[(sb + i) * len + ca + l] = -wc;
                    let dd = -2.0 * kf * w * m[(i, l)];
                    let dc = kf * c[(i, l)];
                    jo[ca + i] += dd * x[ca + l] + dc * x[sb + l];
                    jo[sb + i] += dd * x[sb + l] - dc * x[ca + l];
                }
            }
        }
    }

    /// The matrices of Hill's quadratic eigenvalue problem
    /// `(λ² Δ2 + λ Δ1 + ∂R/∂X) P = 0` for perturbations `e^{λt} p(t)` of the periodic
    /// solution `X`: `Δ2 = I ⊗ M`, `Δ1 = 2 (I ⊗ M) ∇ + I ⊗ C + Galerkin(∂f_nl/∂q')`, with `∇`
    /// the time derivative in coefficient space. Both are row-major `len × len`.
    /// Must follow a [`Self::residual_jacobian`] at the same `(X, Ω)`.
    pub fn hill_matrices(&mut self, omega: f64, delta1: &mut [f64], delta2: &mut [f64]) {
        let sys = self.system;
        let n = sys.dofs();
        let len = self.len();
        let slots = 2 * self.h + 1;
        let (m, c) = (sys.mass(), sys.damping());
        delta1.fill(0.0);
        delta2.fill(0.0);
        for s in 0..slots {
            for i in 0..n {
                for l in 0..n {
                    delta2[(s * n + i) * len + s * n + l] = m[(i, l)];
                    delta1[(s * n + i) * len + s * n + l] = c[(i, l)];
                }
            }
        }
        // 2 M ∇: ∇ maps (a_k, b_k) to (kΩ b_k, −kΩ a_k).
        for kh in 1..=self.h {
            let w = kh as f64 * omega;
            let (ca, sb) = (cos_slot(kh) * n, sin_slot(kh) * n);
            for i in 0..n {
                for l in 0..n {
                    delta1[(ca + i) * len + sb + l] += 2.0 * w * m[(i, l)];
                    delta1[(sb + i) * len + ca + l] -= 2.0 * w * m[(i, l)];
                }
            }
        }
        if sys.is_linear() {
            return;
        }
        let ns = self.ns;
        let nn = n * n;
        for i in 0..n {
            for l in 0..n {
                if (0..ns).all(|j| self.dqd_t[j * nn + i * n + l] == 0.0) {
                    continue;
                }
                for cs in 0..slots {
                    let ck = if cs == 0 { 1.0 } else { 2.0 } / ns as f64;
                    for ms in 0..slots {
                        let s: f64 = (0..ns)
                            .map(|j| {
                                self.phi[cs * ns + j]
                                    * self.phi[ms * ns + j]
                                    * self.dqd_t[j * nn + i * n + l]
                            })
                            .sum();
                        delta1[(cs * n + i) * len + ms * n + l] += ck * s;
                    }
                }
            }
        }
    }

    /// The solution of the linear part alone (`f_nl = 0`) at `Ω`: the forced response of
    /// the linearised system, a starting point for continuation.
    pub fn linear_solution(&self, omega: f64) -> Result<Vec<f64>, EngineError> {
        let n = self.system.dofs();
        let len = self.len();
        let mut jx = vec![0.0; len * len];
        let mut jo = vec![0.0; len];
        let x0 = vec![0.0; len];
        self.linear_jacobian(omega, &mut jx, &mut jo, &x0);
        let mut rhs = vec![0.0; len];
        for i in 0..n {
            rhs[cos_slot(1) * n + i] = self.system.forcing()[i];
        }
        let mut lu = crate::linalg::LuWorkspace::new(len);
        lu.matrix_mut().copy_from_slice(&jx);
        lu.factor().map_err(|_| {
            EngineError::Singular(format!(
                "the linear system is singular at Omega = {omega} (undamped resonance?)"
            ))
        })?;
        let mut x = vec![0.0; len];
        lu.solve(&rhs, &mut x);
        Ok(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::continuation::Balance;
    use crate::system::{NonlinearElement, NonlinearForce};
    use nalgebra::DMatrix;

    fn duffing(zeta: f64, gamma: f64, force: f64) -> MechanicalSystem {
        MechanicalSystem::new(
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 2.0 * zeta),
            DMatrix::from_element(1, 1, 1.0),
            vec![force],
            vec![NonlinearElement::cubic(0, None, gamma)],
        )
        .unwrap()
    }

    #[test]
    fn product_sums_are_the_sums_of_the_products() {
        // Every Galerkin entry from the Fourier sums equals the direct sum over the samples
        // (an odd sample count, and harmonics up to 2H above ns/2).
        let sys = duffing(0.05, 0.5, 0.3);
        let options = HbOptions {
            harmonics: 4,
            time_samples: Some(11),
        };
        let mut hb = HarmonicBalance::new(&sys, options).unwrap();
        let ns = hb.ns;
        let g: Vec<f64> = (0..ns)
            .map(|j| (0.37 * j as f64).sin() + 0.1 * j as f64)
            .collect();
        hb.fourier_sums(|_, j| g[j]);
        let basis = |k: usize, sin: bool, j: usize| {
            let t = 2.0 * PI * (k * j) as f64 / ns as f64;
            if sin {
                t.sin()
            } else {
                t.cos()
            }
        };
        for a in 0..=4 {
            for b in 0..=4 {
                for (a_sin, b_sin) in [(false, false), (false, true), (true, false), (true, true)] {
                    let direct: f64 = (0..ns)
                        .map(|j| g[j] * basis(a, a_sin, j) * basis(b, b_sin, j))
                        .sum();
                    let fast = hb.product_sum(a, a_sin, b, b_sin);
                    assert!(
                        (fast - direct).abs() < 1e-12 * (1.0 + direct.abs()),
                        "{a} {a_sin} {b} {b_sin}: {fast} vs {direct}"
                    );
                }
            }
        }
    }

    /// A velocity-dependent law `c3 q'^3 + k q² q'` on DOF 0 of a 2-DOF system, to exercise
    /// the q'-terms of the Jacobian.
    struct VelocityLaw;
    impl NonlinearForce for VelocityLaw {
        fn eval(&self, q: &[f64], qd: &[f64], f: &mut [f64]) {
            f[0] += 0.3 * qd[0].powi(3) + 0.2 * q[1] * q[1] * qd[0];
        }
        fn jacobian(&self, q: &[f64], qd: &[f64], dq: &mut [f64], dqd: &mut [f64]) {
            dq[1] += 0.4 * q[1] * qd[0];
            dqd[0] += 0.9 * qd[0] * qd[0] + 0.2 * q[1] * q[1];
        }
    }

    #[test]
    fn aft_projects_a_cubic_exactly() {
        // q = A cos θ: q³ = (3/4) A³ cos θ + (1/4) A³ cos 3θ.
        let sys = duffing(0.0, 1.0, 0.0);
        let mut hb = HarmonicBalance::new(&sys, HbOptions::default()).unwrap();
        let mut x = vec![0.0; hb.len()];
        let a = 0.7;
        x[cos_slot(1)] = a;
        let mut r = vec![0.0; hb.len()];
        let omega = 1.3;
        hb.residual(&x, omega, &mut r);
        // Linear part of slot a1: (1 − Ω²) A.
        assert!((r[cos_slot(1)] - ((1.0 - omega * omega) * a + 0.75 * a.powi(3))).abs() < 1e-14);
        assert!((r[cos_slot(3)] - 0.25 * a.powi(3)).abs() < 1e-14);
        for s in [
            0,
            sin_slot(1),
            cos_slot(2),
            sin_slot(2),
            sin_slot(3),
            cos_slot(5),
        ] {
            assert!(r[s].abs() < 1e-14, "slot {s}: {}", r[s]);
        }
    }

    #[test]
    fn analytic_jacobian_matches_finite_differences() {
        let sys = duffing(0.05, 0.8, 0.5);
        let mut hb = HarmonicBalance::new(
            &sys,
            HbOptions {
                harmonics: 4,
                time_samples: None,
            },
        )
        .unwrap();
        let x: Vec<f64> = (0..hb.len())
            .map(|i| 0.3 / (1.0 + i as f64) * if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        assert!(hb.check_jacobian(&x, 1.2) < 1e-7);

        let two = MechanicalSystem::new(
            DMatrix::from_row_slice(2, 2, &[1.0, 0.1, 0.1, 2.0]),
            DMatrix::from_row_slice(2, 2, &[0.1, 0.0, -0.02, 0.05]),
            DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 1.5]),
            vec![1.0, 0.3],
            vec![
                NonlinearElement::cubic(0, Some(1), 0.6),
                NonlinearElement::Polynomial {
                    dof: 1,
                    to: None,
                    coefficient: 0.4,
                    exponent: 2,
                },
                NonlinearElement::Custom(Arc::new(VelocityLaw)),
            ],
        )
        .unwrap();
        let mut hb = HarmonicBalance::new(
            &two,
            HbOptions {
                harmonics: 3,
                time_samples: None,
            },
        )
        .unwrap();
        let x: Vec<f64> = (0..hb.len())
            .map(|i| 0.2 * ((i as f64) * 0.7).sin() + 0.05)
            .collect();
        assert!(hb.check_jacobian(&x, 0.9) < 1e-7);
    }

    #[test]
    fn linear_solution_is_the_receptance() {
        let (zeta, omega) = (0.02, 0.9);
        let sys = MechanicalSystem::new(
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 2.0 * zeta),
            DMatrix::from_element(1, 1, 1.0),
            vec![1.0],
            vec![],
        )
        .unwrap();
        let hb = HarmonicBalance::new(&sys, HbOptions::default()).unwrap();
        let x = hb.linear_solution(omega).unwrap();
        // 1 / (1 − Ω² + 2 i ζ Ω) = a − i b.
        let z = Complex::new(1.0 - omega * omega, 2.0 * zeta * omega).inv();
        assert!((x[cos_slot(1)] - z.re).abs() < 1e-14);
        assert!((x[sin_slot(1)] + z.im).abs() < 1e-14);
        assert!(x
            .iter()
            .enumerate()
            .all(|(i, v)| i == 1 || i == 2 || v.abs() < 1e-15));
    }

    #[test]
    fn rejects_bad_options() {
        let sys = duffing(0.01, 1.0, 1.0);
        assert!(HarmonicBalance::new(
            &sys,
            HbOptions {
                harmonics: MAX_HARMONICS + 1,
                time_samples: None
            }
        )
        .is_err());
        assert!(HarmonicBalance::new(
            &sys,
            HbOptions {
                harmonics: 0,
                time_samples: None
            }
        )
        .is_err());
        assert!(HarmonicBalance::new(
            &sys,
            HbOptions {
                harmonics: 5,
                time_samples: Some(8)
            }
        )
        .is_err());
    }
}
