//! A linear structure with an actuator and a sensor, a cubic stiffness at the actuator,
//! the controller gain and the excitation levels: what a structure file describes
//! ([`crate::file`]) and what the design works on ([`crate::design`]).

use nppf_engine::nalgebra::DMatrix;

use crate::beam::Beam;
use crate::error::{positive, StructureError};
use crate::modes::{check_symmetric, modes, Modes, PointModal};

/// The controller's gain as given: the dimensional `g1` (eq. 2) or a target normalised
/// `g` on the targeted mode (eq. 4).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Gain {
    G1(f64),
    G(f64),
}

/// Where a beam's actuator and sensor are (m from the clamp), for reports.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BeamLayout {
    pub beam: Beam,
    pub actuator_position: f64,
    pub sensor_position: f64,
    /// The modal damping ratio of every mode.
    pub damping_ratio: f64,
}

/// `M q'' + C q' + K q + b k3 (bᵀ q)³ = b (F_d cos ω t + g1 u_a)`, the filter driven by
/// the sensor `cᵀ q`.
#[derive(Debug, Clone)]
pub struct Structure {
    pub mass: DMatrix<f64>,
    pub damping: DMatrix<f64>,
    pub stiffness: DMatrix<f64>,
    /// `b`: the actuator's displacement is `bᵀ q`, its force `F` the load vector `b F`.
    pub actuator: Vec<f64>,
    /// `c`: the sensor's displacement `cᵀ q`.
    pub sensor: Vec<f64>,
    /// Cubic stiffness `k3` (N/m³) acting at the actuator point.
    pub k3: f64,
    /// `None` when the file has no `[controller]` (enough for `nppf modes`; a design
    /// refuses it).
    pub gain: Option<Gain>,
    /// Force amplitudes F_d (N) of the disturbance at the actuator.
    pub levels: Vec<f64>,
    /// The beam it was built from, if any.
    pub layout: Option<BeamLayout>,
    /// Every mode of `(M, K)`.
    pub modes: Modes,
}

impl Structure {
    /// A checked structure: `M` symmetric positive definite, `K` symmetric positive
    /// semi-definite, `C` symmetric with a positive semi-definite part, `b` and `c` of
    /// the right length and non-zero, `k3 > 0`, the gain positive, every level positive.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        mass: DMatrix<f64>,
        damping: DMatrix<f64>,
        stiffness: DMatrix<f64>,
        actuator: Vec<f64>,
        sensor: Vec<f64>,
        k3: f64,
        gain: Option<Gain>,
        levels: Vec<f64>,
        layout: Option<BeamLayout>,
    ) -> Result<Self, StructureError> {
        let n = mass.nrows();
        let modes = modes(&mass, &stiffness)?;
        check_symmetric("damping", &damping, n)?;
        let lowest = damping
            .clone()
            .symmetric_eigenvalues()
            .iter()
            .fold(f64::INFINITY, |m, v| m.min(*v));
        if lowest < -1e-10 * damping.amax() {
            return Err(StructureError::invalid(format!(
                "damping: must be positive semi-definite, but has the eigenvalue {lowest:.6e} (an energy source)"
            )));
        }
        Self::checked(
            mass, damping, stiffness, actuator, sensor, k3, gain, levels, layout, modes,
        )
    }

    /// [`Structure::new`] once `M`, `K` (their `modes`) and `C` are checked.
    #[allow(clippy::too_many_arguments)]
    fn checked(
        mass: DMatrix<f64>,
        damping: DMatrix<f64>,
        stiffness: DMatrix<f64>,
        actuator: Vec<f64>,
        sensor: Vec<f64>,
        k3: f64,
        gain: Option<Gain>,
        levels: Vec<f64>,
        layout: Option<BeamLayout>,
        modes: Modes,
    ) -> Result<Self, StructureError> {
        let n = mass.nrows();
        for (key, v) in [("actuator", &actuator), ("sensor", &sensor)] {
            if v.len() != n || v.iter().any(|x| !x.is_finite()) || v.iter().all(|x| *x == 0.0) {
                return Err(StructureError::invalid(format!(
                    "{key}: expected a non-zero, finite vector of {n} entries"
                )));
            }
        }
        positive("actuator.k3", k3)?;
        match gain {
            Some(Gain::G1(g1)) => positive("controller.g1", g1).map(|_| ())?,
            // The design's own range (eq. 20 with mu = 1, as for `nppf design`).
            Some(Gain::G(g)) if !(g > 0.0 && g < 1.0) => {
                return Err(StructureError::invalid(format!(
                    "controller.g: must be in (0, 1), the stable range of eq. (20) with mu = 1, got {}",
                    nppf_engine::text::num(g)
                )))
            }
            _ => {}
        }
        for (i, f) in levels.iter().enumerate() {
            positive(&format!("excitation.levels[{i}]"), *f)?;
        }
        Ok(Self {
            mass,
            damping,
            stiffness,
            actuator,
            sensor,
            k3,
            gain,
            levels,
            layout,
            modes,
        })
    }

    /// Number of DOFs.
    pub fn dofs(&self) -> usize {
        self.mass.nrows()
    }

    /// Whether the sensor measures at the actuator point.
    pub fn collocated(&self) -> bool {
        self.actuator == self.sensor
    }

    /// Mode `r` (from 0) referred to the actuator point ([`Modes::at_point`]).
    pub fn at_actuator(&self, r: usize) -> PointModal {
        self.modes.at_point(r, &self.actuator)
    }

    /// Mode `r` referred to the sensor point.
    pub fn at_sensor(&self, r: usize) -> PointModal {
        self.modes.at_point(r, &self.sensor)
    }

    /// The static flexibility `cᵀ K⁻¹ b` (m/N) from the actuator to the sensor, `None`
    /// for a singular stiffness (a rigid-body mode): with the M-orthonormal modes,
    /// `K⁻¹ = Φ Ω⁻² Φᵀ`, so it is `Σ_r (cᵀ φ_r)(φ_rᵀ b) / ω_r²`.
    pub fn static_flexibility(&self) -> Option<f64> {
        if self.modes.has_rigid_body_mode() {
            return None;
        }
        let mut f = 0.0;
        for (r, w) in self.modes.omega.iter().enumerate() {
            let phi = self.modes.shapes.column(r);
            let at = |v: &[f64]| phi.iter().zip(v).map(|(p, x)| p * x).sum::<f64>();
            f += at(&self.sensor) * at(&self.actuator) / (w * w);
        }
        f.is_finite().then_some(f)
    }

    /// Natural frequencies in Hz.
    pub fn natural_frequencies_hz(&self) -> Vec<f64> {
        self.modes
            .omega
            .iter()
            .map(|w| w / std::f64::consts::TAU)
            .collect()
    }

    /// A beam structure with modal damping `damping_ratio` in every mode, the actuator at
    /// `actuator_position` and the sensor at `sensor_position` (m from the clamp).
    #[allow(clippy::too_many_arguments)]
    pub fn from_beam(
        beam: Beam,
        damping_ratio: f64,
        actuator_position: f64,
        sensor_position: f64,
        k3: f64,
        gain: Option<Gain>,
        levels: Vec<f64>,
    ) -> Result<Self, StructureError> {
        if !(damping_ratio.is_finite() && (0.0..1.0).contains(&damping_ratio)) {
            return Err(StructureError::invalid(format!(
                "beam.damping_ratio: must be in [0, 1), got {}",
                nppf_engine::text::num(damping_ratio)
            )));
        }
        let (m, k) = beam.mass_stiffness();
        let b = beam.point("actuator.position", actuator_position)?;
        let c = beam.point("sensor.position", sensor_position)?;
        Self::modally_damped(
            m,
            k,
            damping_ratio,
            b,
            c,
            k3,
            gain,
            levels,
            Some(BeamLayout {
                beam,
                actuator_position,
                sensor_position,
                damping_ratio,
            }),
        )
    }

    /// [`Structure::new`] with the damping ratio `zeta` in every mode
    /// ([`Modes::modal_damping`], semi-definite by construction, so only its finiteness is
    /// checked: an overflowing `K` makes it infinite): one eigenproblem checks `M` and `K`
    /// and serves the damping and the structure's modes.
    #[allow(clippy::too_many_arguments)]
    pub fn modally_damped(
        mass: DMatrix<f64>,
        stiffness: DMatrix<f64>,
        zeta: f64,
        actuator: Vec<f64>,
        sensor: Vec<f64>,
        k3: f64,
        gain: Option<Gain>,
        levels: Vec<f64>,
        layout: Option<BeamLayout>,
    ) -> Result<Self, StructureError> {
        let modes = modes(&mass, &stiffness)?;
        let damping = modes.modal_damping(&mass, zeta);
        check_symmetric("damping", &damping, mass.nrows())?;
        Self::checked(
            mass, damping, stiffness, actuator, sensor, k3, gain, levels, layout, modes,
        )
    }
}

/// What `nppf modes` reports: every mode's frequency and its modal mass and stiffness
/// referred to the actuator point (what section 3's identification measures there).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ModesSummary {
    pub dofs: usize,
    pub collocated: bool,
    pub natural_frequencies_hz: Vec<f64>,
    /// `1 / (bᵀ φ_r)²` (kg); `None` where the actuator is at a node of the mode.
    pub modal_mass: Vec<Option<f64>>,
    /// `ω_r² m_r` (N/m).
    pub modal_stiffness: Vec<Option<f64>>,
    pub damping_ratios: Vec<f64>,
    /// `cᵀ K⁻¹ b` (m/N).
    pub static_flexibility_m_per_n: Option<f64>,
    /// The beam and where its actuator and sensor are, for a beam.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beam: Option<BeamLayout>,
}

impl Structure {
    /// The summary of `nppf modes`.
    pub fn modes_summary(&self) -> ModesSummary {
        let n = self.modes.len();
        ModesSummary {
            dofs: self.dofs(),
            collocated: self.collocated(),
            natural_frequencies_hz: self.natural_frequencies_hz(),
            modal_mass: (0..n).map(|r| self.at_actuator(r).modal_mass).collect(),
            modal_stiffness: (0..n)
                .map(|r| self.at_actuator(r).modal_stiffness)
                .collect(),
            damping_ratios: self.modes.damping_ratios(&self.damping),
            static_flexibility_m_per_n: self.static_flexibility(),
            beam: self.layout.clone(),
        }
    }

    /// The mass-normalised mode shapes as a table: for a beam, the deflection at the
    /// clamp and at every node (`x_m`, then `mode_1` ...); otherwise one row per DOF
    /// (`dof`, then `mode_1` ...).
    pub fn shapes_table(&self) -> (Vec<String>, Vec<Vec<f64>>) {
        let n = self.modes.len();
        let mut header: Vec<String> = Vec::with_capacity(n + 1);
        let mut rows = Vec::new();
        match &self.layout {
            Some(layout) => {
                header.push("x_m".into());
                rows.push(
                    std::iter::once(0.0)
                        .chain(std::iter::repeat_n(0.0, n))
                        .collect(),
                );
                for (x, i) in layout.beam.nodes() {
                    rows.push(
                        std::iter::once(x)
                            .chain((0..n).map(|r| self.modes.shapes[(i, r)]))
                            .collect(),
                    );
                }
            }
            None => {
                header.push("dof".into());
                for i in 0..self.dofs() {
                    rows.push(
                        std::iter::once(i as f64)
                            .chain((0..n).map(|r| self.modes.shapes[(i, r)]))
                            .collect(),
                    );
                }
            }
        }
        header.extend((1..=n).map(|r| format!("mode_{r}")));
        (header, rows)
    }
}
