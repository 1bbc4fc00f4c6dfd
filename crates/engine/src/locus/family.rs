//! The second parameter `p` of a locus: a family of systems affine in `p`, either one
//! system whose nonlinear forces are multiplied by `p`, or the systems between two that
//! share their structure, `(1 − p) S₀ + p S₁` (any parameter that enters `M`, `C`, `K`,
//! `f` and the nonlinear coefficients linearly: a cubic coefficient, a gain, a damping).

use crate::hb::{HarmonicBalance, HbOptions};
use crate::system::MechanicalSystem;
use crate::EngineError;

/// Residual, Jacobians and Hill matrices at one point of the family (row-major
/// `len × len` matrices).
pub(crate) struct Matrices {
    pub r: Vec<f64>,
    pub jo: Vec<f64>,
    pub j: Vec<f64>,
    pub d1: Vec<f64>,
    pub d2: Vec<f64>,
}

impl Matrices {
    pub fn new(n: usize) -> Self {
        Self {
            r: vec![0.0; n],
            jo: vec![0.0; n],
            j: vec![0.0; n * n],
            d1: vec![0.0; n * n],
            d2: vec![0.0; n * n],
        }
    }

    /// `self ← (1 − p) self + p other`.
    fn blend(&mut self, other: &Self, p: f64, hill: bool) {
        let mix = |a: &mut [f64], b: &[f64]| {
            a.iter_mut().zip(b).for_each(|(u, v)| *u += p * (v - *u));
        };
        mix(&mut self.r, &other.r);
        mix(&mut self.jo, &other.jo);
        mix(&mut self.j, &other.j);
        if hill {
            mix(&mut self.d1, &other.d1);
            mix(&mut self.d2, &other.d2);
        }
    }
}

enum Kind<'a> {
    Scale(HarmonicBalance<'a>),
    Between(HarmonicBalance<'a>, HarmonicBalance<'a>, Matrices),
}

/// A one-parameter family of systems for [`super::fold_locus`] and
/// [`super::neimark_sacker_locus`].
pub struct Family<'a> {
    kind: Kind<'a>,
}

impl<'a> Family<'a> {
    /// `p` multiplies every nonlinear force of `system` (`p = 1` is the system itself):
    /// a parameter every system has (for a Duffing oscillator, its cubic coefficient).
    pub fn nonlinear_scale(
        system: &'a MechanicalSystem,
        options: HbOptions,
    ) -> Result<Self, EngineError> {
        Ok(Self {
            kind: Kind::Scale(HarmonicBalance::new(system, options)?),
        })
    }

    /// `(1 − p) at_0 + p at_1`: `at_0` at `p = 0`, `at_1` at `p = 1`, every matrix, force
    /// and nonlinear coefficient interpolated (both must have the same degrees of
    /// freedom; the harmonic balance of both uses the larger of their AFT sample counts).
    pub fn between(
        at_0: &'a MechanicalSystem,
        at_1: &'a MechanicalSystem,
        options: HbOptions,
    ) -> Result<Self, EngineError> {
        if at_0.dofs() != at_1.dofs() {
            return Err(EngineError::InvalidInput(format!(
                "family: the two systems have {} and {} degrees of freedom",
                at_0.dofs(),
                at_1.dofs()
            )));
        }
        let ns = HarmonicBalance::new(at_0, options)?
            .time_samples()
            .max(HarmonicBalance::new(at_1, options)?.time_samples());
        let fixed = HbOptions {
            time_samples: Some(ns),
            ..options
        };
        let (h0, h1) = (
            HarmonicBalance::new(at_0, fixed)?,
            HarmonicBalance::new(at_1, fixed)?,
        );
        let scratch = Matrices::new(h0.len());
        Ok(Self {
            kind: Kind::Between(h0, h1, scratch),
        })
    }

    /// Number of harmonic-balance unknowns.
    pub fn len(&self) -> usize {
        self.first().len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn first(&self) -> &HarmonicBalance<'a> {
        match &self.kind {
            Kind::Scale(hb) | Kind::Between(hb, _, _) => hb,
        }
    }

    /// The largest forcing amplitude of the family's ends (1 if unforced): the residual's
    /// scale.
    pub(crate) fn residual_scale(&self) -> f64 {
        let max = |hb: &HarmonicBalance<'_>| {
            hb.system()
                .forcing()
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()))
        };
        let f = match &self.kind {
            Kind::Scale(hb) => max(hb),
            Kind::Between(a, b, _) => max(a).max(max(b)),
        };
        if f > 0.0 {
            f
        } else {
            1.0
        }
    }

    /// Whether a force law may depend on `q'` (friction, dampers, custom laws), which makes
    /// `Δ1` depend on `X`.
    pub(crate) fn velocity_dependent(&self) -> bool {
        let custom = |hb: &HarmonicBalance<'_>| {
            hb.system()
                .nonlinear()
                .iter()
                .any(crate::system::NonlinearElement::velocity_dependent)
        };
        match &self.kind {
            Kind::Scale(hb) => custom(hb),
            Kind::Between(a, b, _) => custom(a) || custom(b),
        }
    }

    /// `R`, `∂R/∂X`, `∂R/∂Ω` and, with `hill`, `Δ1`, `Δ2` at `(x, Ω, p)` into `out`.
    pub(crate) fn evaluate(
        &mut self,
        x: &[f64],
        omega: f64,
        p: f64,
        out: &mut Matrices,
        hill: bool,
    ) {
        let at = |hb: &mut HarmonicBalance<'_>, out: &mut Matrices| {
            hb.residual_jacobian(x, omega, &mut out.r, &mut out.j, &mut out.jo);
            if hill {
                hb.hill_matrices(omega, &mut out.d1, &mut out.d2);
            }
        };
        match &mut self.kind {
            Kind::Scale(hb) => {
                hb.set_nonlinear_scale(p);
                at(hb, out);
                hb.set_nonlinear_scale(1.0);
            }
            Kind::Between(a, b, scratch) => {
                at(a, out);
                at(b, scratch);
                out.blend(scratch, p, hill);
            }
        }
    }
}
