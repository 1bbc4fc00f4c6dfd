//! An Euler-Bernoulli cantilever, clamped at `x = 0`, by Hermite cubic elements with the
//! consistent mass matrix, and an optional point mass at the free end.
//!
//! Element of length `l` (Petyt, *Introduction to Finite Element Vibration Analysis*,
//! 2nd ed., 2010, §3.3): DOFs `(w_1, θ_1, w_2, θ_2)`, shape functions with `ξ = s / l`
//! `N1 = 1 − 3ξ² + 2ξ³`, `N2 = l (ξ − 2ξ² + ξ³)`, `N3 = 3ξ² − 2ξ³`, `N4 = l (ξ³ − ξ²)`;
//! stiffness `EI / l³ [12, 6l, −12, 6l; 6l, 4l², −6l, 2l²; …]` and consistent mass
//! `ρA l / 420 [156, 22l, 54, −13l; 22l, 4l², 13l, −3l²; …]`. After the clamp, node `k`
//! (`k = 1..=elements`, at `x = k l`) carries the global DOFs `2(k−1)` (deflection `w`)
//! and `2(k−1)+1` (slope `θ`).

use nppf_engine::nalgebra::DMatrix;

use crate::error::{non_negative, within, StructureError};

/// Largest number of elements accepted (the eigenproblems are dense).
pub const MAX_ELEMENTS: usize = 1000;

/// A uniform rectangular cantilever beam (SI units).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Beam {
    /// Length L (m).
    pub length: f64,
    /// Width b (m).
    pub width: f64,
    /// Thickness h (m), in the direction of the deflection.
    pub thickness: f64,
    /// Young's modulus E (Pa).
    pub youngs_modulus: f64,
    /// Density ρ (kg/m³).
    pub density: f64,
    /// Number of equal elements.
    pub elements: usize,
    /// Point mass at the free end (kg).
    pub tip_mass: f64,
}

impl Beam {
    /// A checked beam: every dimension and property within a physical range (length
    /// 1 µm to 10 km, width and thickness 1 nm to 100 m, Young's modulus 1 kPa to
    /// 10 TPa, density 0.01 to 10^5 kg/m³), `0 <= tip_mass <= 10^6` times the beam's
    /// mass, `1 <= elements <= MAX_ELEMENTS`. Errors name the key (`beam.length`, ...).
    pub fn new(
        length: f64,
        width: f64,
        thickness: f64,
        youngs_modulus: f64,
        density: f64,
        elements: usize,
        tip_mass: f64,
    ) -> Result<Self, StructureError> {
        if !(1..=MAX_ELEMENTS).contains(&elements) {
            return Err(StructureError::invalid(format!(
                "beam.elements: must be from 1 to {MAX_ELEMENTS}, got {elements}"
            )));
        }
        let beam = Self {
            length: within("beam.length", length, 1e-6, 1e4, "m")?,
            width: within("beam.width", width, 1e-9, 1e2, "m")?,
            thickness: within("beam.thickness", thickness, 1e-9, 1e2, "m")?,
            youngs_modulus: within("beam.youngs_modulus", youngs_modulus, 1e3, 1e13, "Pa")?,
            density: within("beam.density", density, 1e-2, 1e5, "kg/m^3")?,
            elements,
            tip_mass: non_negative("beam.tip_mass", tip_mass)?,
        };
        // A heavier end mass leaves the beam's own modes below the rounding of its matrix.
        let beam_mass = beam.rho_a() * beam.length;
        within("beam.tip_mass", tip_mass, 0.0, 1e6 * beam_mass, "kg")?;
        Ok(beam)
    }

    /// Bending stiffness `EI = E b h³ / 12` (N m²).
    pub fn ei(&self) -> f64 {
        self.youngs_modulus * self.width * self.thickness.powi(3) / 12.0
    }

    /// Mass per length `ρ A = ρ b h` (kg/m).
    pub fn rho_a(&self) -> f64 {
        self.density * self.width * self.thickness
    }

    /// Number of DOFs after the clamp: `2 × elements`.
    pub fn dofs(&self) -> usize {
        2 * self.elements
    }

    /// Element length `L / elements`.
    pub fn element_length(&self) -> f64 {
        self.length / self.elements as f64
    }

    /// The assembled mass and stiffness matrices (module docs), the tip mass on the last
    /// node's deflection.
    pub fn mass_stiffness(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = self.dofs();
        let l = self.element_length();
        let k_e = DMatrix::from_row_slice(
            4,
            4,
            &[
                12.0,
                6.0 * l,
                -12.0,
                6.0 * l,
                6.0 * l,
                4.0 * l * l,
                -6.0 * l,
                2.0 * l * l,
                -12.0,
                -6.0 * l,
                12.0,
                -6.0 * l,
                6.0 * l,
                2.0 * l * l,
                -6.0 * l,
                4.0 * l * l,
            ],
        ) * (self.ei() / l.powi(3));
        let m_e = DMatrix::from_row_slice(
            4,
            4,
            &[
                156.0,
                22.0 * l,
                54.0,
                -13.0 * l,
                22.0 * l,
                4.0 * l * l,
                13.0 * l,
                -3.0 * l * l,
                54.0,
                13.0 * l,
                156.0,
                -22.0 * l,
                -13.0 * l,
                -3.0 * l * l,
                -22.0 * l,
                4.0 * l * l,
            ],
        ) * (self.rho_a() * l / 420.0);
        let mut m = DMatrix::zeros(n, n);
        let mut k = DMatrix::zeros(n, n);
        for e in 0..self.elements {
            // Global indices of the element's four DOFs; the clamped node 0 has none.
            let idx: [Option<usize>; 4] = if e == 0 {
                [None, None, Some(0), Some(1)]
            } else {
                let a = 2 * (e - 1);
                [Some(a), Some(a + 1), Some(a + 2), Some(a + 3)]
            };
            for (i, gi) in idx.iter().enumerate() {
                let Some(gi) = gi else { continue };
                for (j, gj) in idx.iter().enumerate() {
                    let Some(gj) = gj else { continue };
                    m[(*gi, *gj)] += m_e[(i, j)];
                    k[(*gi, *gj)] += k_e[(i, j)];
                }
            }
        }
        m[(n - 2, n - 2)] += self.tip_mass;
        (m, k)
    }

    /// The vector `b` with `w(x) = bᵀ q` (Hermite interpolation inside the element holding
    /// `x`); by reciprocity a unit transverse force at `x` is the load vector `b`. `key`
    /// names the position in errors.
    pub fn point(&self, key: &str, x: f64) -> Result<Vec<f64>, StructureError> {
        if !(x.is_finite() && x > 0.0 && x <= self.length * (1.0 + 1e-12)) {
            return Err(StructureError::invalid(format!(
                "{key}: must be in (0, beam.length = {}] (m from the clamp), got {x}",
                self.length
            )));
        }
        let l = self.element_length();
        let e = ((x / l).floor() as usize).min(self.elements - 1);
        let xi = ((x - e as f64 * l) / l).clamp(0.0, 1.0);
        let shape = [
            1.0 - 3.0 * xi * xi + 2.0 * xi.powi(3),
            l * (xi - 2.0 * xi * xi + xi.powi(3)),
            3.0 * xi * xi - 2.0 * xi.powi(3),
            l * (xi.powi(3) - xi * xi),
        ];
        let mut b = vec![0.0; self.dofs()];
        for (i, s) in shape.iter().enumerate() {
            // Local DOF i of element e: node e (i < 2) or node e + 1.
            let node = e + i / 2;
            if node > 0 {
                b[2 * (node - 1) + i % 2] += s;
            }
        }
        Ok(b)
    }

    /// Positions `x` of the nodes after the clamp (m) and the index of each one's
    /// deflection DOF.
    pub fn nodes(&self) -> Vec<(f64, usize)> {
        let l = self.element_length();
        (1..=self.elements)
            .map(|k| (k as f64 * l, 2 * (k - 1)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn static_tip_deflection_is_l3_over_3ei() {
        // Hermite cubics are exact for a point load: w(L) = F L³ / (3 EI).
        let beam = Beam::new(0.45, 0.03, 0.003, 70e9, 2700.0, 7, 0.0).unwrap();
        let (_, k) = beam.mass_stiffness();
        let b = beam.point("p", 0.45).unwrap();
        let q = k
            .clone()
            .lu()
            .solve(&nppf_engine::nalgebra::DVector::from_vec(b.clone()))
            .unwrap();
        let w: f64 = b.iter().zip(q.iter()).map(|(a, c)| a * c).sum();
        let exact = 0.45f64.powi(3) / (3.0 * beam.ei());
        assert!((w / exact - 1.0).abs() < 1e-12, "{w} vs {exact}");
        // At an inner node a: w(a) = F a³ / (3 EI) for a load there.
        let a = 3.0 * beam.element_length();
        let b = beam.point("p", a).unwrap();
        let q = k
            .clone()
            .lu()
            .solve(&nppf_engine::nalgebra::DVector::from_vec(b.clone()))
            .unwrap();
        let w: f64 = b.iter().zip(q.iter()).map(|(a, c)| a * c).sum();
        let exact = a.powi(3) / (3.0 * beam.ei());
        assert!((w / exact - 1.0).abs() < 1e-12, "{w} vs {exact}");
    }

    #[test]
    fn total_mass_is_rho_a_l_plus_tip() {
        // w = (x/L)², θ = 2x/L² is cubic and clamped, so the consistent mass integrates
        // its kinetic energy exactly: ∫ ρA (x/L)⁴ dx + m_t = ρA L / 5 + m_t.
        let beam = Beam::new(0.45, 0.03, 0.003, 70e9, 2700.0, 5, 0.02).unwrap();
        let (m, _) = beam.mass_stiffness();
        let mut v = vec![0.0; beam.dofs()];
        for (x, i) in beam.nodes() {
            v[i] = (x / beam.length).powi(2);
            v[i + 1] = 2.0 * x / beam.length.powi(2);
        }
        let v = nppf_engine::nalgebra::DVector::from_vec(v);
        let e = (v.transpose() * &m * &v)[(0, 0)];
        let exact = beam.rho_a() * beam.length / 5.0 + 0.02;
        assert!((e / exact - 1.0).abs() < 1e-12, "{e} vs {exact}");
    }

    #[test]
    fn bad_inputs_name_the_key() {
        let e = Beam::new(0.45, 0.03, -1.0, 70e9, 2700.0, 5, 0.0).unwrap_err();
        assert!(e.to_string().starts_with("beam.thickness:"), "{e}");
        let e = Beam::new(0.45, 0.03, 0.003, 70e9, 2700.0, 0, 0.0).unwrap_err();
        assert!(e.to_string().starts_with("beam.elements:"), "{e}");
        let beam = Beam::new(0.45, 0.03, 0.003, 70e9, 2700.0, 5, 0.0).unwrap();
        let e = beam.point("actuator.position", 0.5).unwrap_err();
        assert!(e.to_string().starts_with("actuator.position:"), "{e}");
    }
}
