//! The beam's first mode, `m x'' + c x' + k x = F`, with the actuator force held between
//! samples (zero-order hold), discretised exactly.
//!
//! The plant is linear: every nonlinear force of the test bed (the artificial cubic
//! spring, the NPPF) comes through the actuator and is constant over a sample. So the
//! state `s = (x, x')` obeys `s_{n+1} = Phi s_n + Gamma F_n` exactly, with
//! `Phi = e^{A T}`, `Gamma = (int_0^T e^{A t} dt) B`, `A = [[0, 1], [-k/m, -c/m]]`,
//! `B = (0, 1/m)`. Both come at once from the exponential of the augmented matrix
//! `[[A, B], [0, 0]] T` (Van Loan, IEEE Trans. Autom. Control 23 (1978) 395-404), computed
//! once by scaling and squaring of its Taylor series. A step is then four multiply-adds,
//! exact to rounding; an adaptive integrator (DOP853) would approximate the same held-input
//! solution at a cost of a dozen right-hand sides per sample.

/// The exact zero-order-hold discretisation of one mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ZohPlant {
    /// `Phi`, row-major.
    phi: [f64; 4],
    /// `Gamma`.
    gamma: [f64; 2],
}

impl ZohPlant {
    /// Mass `m`, damping `c`, stiffness `k`, sample interval `dt` (all validated by the
    /// caller: finite, `m, dt > 0`).
    pub(crate) fn new(m: f64, c: f64, k: f64, dt: f64) -> Self {
        let a = [
            [0.0, dt, 0.0],
            [-k / m * dt, -c / m * dt, dt / m],
            [0.0, 0.0, 0.0],
        ];
        let e = expm3(a);
        Self {
            phi: [e[0][0], e[0][1], e[1][0], e[1][1]],
            gamma: [e[0][2], e[1][2]],
        }
    }

    /// One sample with the force `f` held: `s <- Phi s + Gamma f`.
    #[inline]
    pub(crate) fn step(&self, s: &mut [f64; 2], f: f64) {
        let [p00, p01, p10, p11] = self.phi;
        let x = p00 * s[0] + p01 * s[1] + self.gamma[0] * f;
        let v = p10 * s[0] + p11 * s[1] + self.gamma[1] * f;
        *s = [x, v];
    }
}

/// A structure in modal coordinates (the multi-mode bed): mode `r` is
/// `q_r'' + c_r q_r' + omega_r^2 q_r = a_r F`, each its own exact ZOH block
/// ([`ZohPlant`] with unit mass), and the sensor reads `x = sum_r o_r q_r + d F_prev`,
/// `d` the residual (quasi-static) flexibility of the modes left out, seeing the force
/// held over the sample that ends at the reading.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ModalZoh {
    blocks: Vec<ZohPlant>,
    input: Vec<f64>,
    output: Vec<f64>,
    residual: f64,
}

impl ModalZoh {
    /// Modes `(omega_r, c_r, a_r, o_r)` (validated by the caller), residual flexibility
    /// `d`, sample interval `dt`.
    pub(crate) fn new(modes: &[(f64, f64, f64, f64)], residual: f64, dt: f64) -> Self {
        Self {
            blocks: modes
                .iter()
                .map(|&(w, c, _, _)| ZohPlant::new(1.0, c, w * w, dt))
                .collect(),
            input: modes.iter().map(|m| m.2).collect(),
            output: modes.iter().map(|m| m.3).collect(),
            residual,
        }
    }

    /// Number of modal states (two per mode).
    pub(crate) fn states(&self) -> usize {
        2 * self.blocks.len()
    }

    /// The sensor's displacement `sum_r o_r q_r + d f_held`.
    #[inline]
    pub(crate) fn displacement(&self, s: &[f64], f_held: f64) -> f64 {
        let modal: f64 = s
            .chunks_exact(2)
            .zip(&self.output)
            .map(|(q, o)| o * q[0])
            .sum();
        modal + self.residual * f_held
    }

    /// One sample with the force `f` held on every mode.
    #[inline]
    pub(crate) fn step(&self, s: &mut [f64], f: f64) {
        for ((q, b), a) in s.chunks_exact_mut(2).zip(&self.blocks).zip(&self.input) {
            let mut st = [q[0], q[1]];
            b.step(&mut st, a * f);
            q[0] = st[0];
            q[1] = st[1];
        }
    }
}

type M3 = [[f64; 3]; 3];

fn mul3(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// `e^a` for a 3x3 matrix: scaled by `2^-s` to a norm below 1/2, Taylor series to
/// rounding, squared `s` times.
fn expm3(a: M3) -> M3 {
    let norm = a
        .iter()
        .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut s = 0;
    let mut scale = 1.0;
    while norm * scale > 0.5 && s < 1100 {
        scale *= 0.5;
        s += 1;
    }
    let a = a.map(|r| r.map(|v| v * scale));
    let mut sum = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut term = sum;
    // (1/2)^k / k! is below 1e-17 by k = 14; 20 terms leave a wide margin.
    for k in 1..=20 {
        term = mul3(&term, &a).map(|r| r.map(|v| v / k as f64));
        for i in 0..3 {
            for j in 0..3 {
                sum[i][j] += term[i][j];
            }
        }
    }
    for _ in 0..s {
        sum = mul3(&sum, &sum);
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed form for an underdamped mode: with `sigma = c / 2m`,
    /// `w_d = sqrt(k/m - sigma^2)`, `e^{At} = e^{-sigma t} (cos(w_d t) I +
    /// sin(w_d t) / w_d (A + sigma I))`, and `Gamma = A^{-1} (Phi - I) B`.
    #[test]
    fn matches_the_closed_form() {
        for (m, c, k, dt) in [
            (0.093, 0.70027, 270.27, 1e-4),
            (0.093, 0.1, 270.27, 1e-2),
            (2.0, 0.5, 1e4, 0.3),
        ] {
            let p = ZohPlant::new(m, c, k, dt);
            let (sigma, wn2) = (c / (2.0 * m), k / m);
            let wd = (wn2 - sigma * sigma).sqrt();
            let (e, co, si) = ((-sigma * dt).exp(), (wd * dt).cos(), (wd * dt).sin() / wd);
            let phi = [
                e * (co + si * sigma),
                e * si,
                e * si * (-wn2),
                e * (co + si * (-c / m + sigma)),
            ];
            // A^{-1} = [[-c/k, -m/k], [1, 0]]; (Phi - I) B = (phi01, phi11 - 1) / m.
            let (b0, b1) = (phi[1] / m, (phi[3] - 1.0) / m);
            let gamma = [-c / k * b0 - m / k * b1, b0];
            for (a, b) in p.phi.iter().zip(&phi) {
                assert!((a - b).abs() < 1e-12 * (1.0 + b.abs()), "{a} vs {b}");
            }
            // The closed form of Gamma cancels in phi11 - 1 (1e-16 / 1e-4 at 10 kHz).
            for (a, b) in p.gamma.iter().zip(&gamma) {
                assert!((a - b).abs() < 1e-10 * b.abs().max(1e-30), "{a} vs {b}");
            }
        }
    }

    #[test]
    fn static_deflection_is_f_over_k() {
        let p = ZohPlant::new(0.093, 0.7, 270.27, 1e-4);
        let mut s = [0.0; 2];
        for _ in 0..200_000 {
            p.step(&mut s, 0.01);
        }
        assert!((s[0] / (0.01 / 270.27) - 1.0).abs() < 1e-12 && s[1].abs() < 1e-14);
    }
}
