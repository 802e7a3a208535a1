//! Linear elastic materials for axisymmetric solids, with density and per-material Rayleigh
//! damping. Strain and stress vectors are ordered `[rr, zz, theta-theta, rz]` (engineering shear
//! strain `gamma_rz`).

use crate::error::{Result, StructError};
use nalgebra::{Cholesky, Matrix4};

/// Elastic constants.
#[derive(Clone, Debug, PartialEq)]
pub enum Elasticity {
    /// Isotropic: Young's modulus and Poisson's ratio.
    Isotropic {
        /// Young's modulus, Pa.
        youngs_modulus_pa: f64,
        /// Poisson's ratio.
        poisson_ratio: f64,
    },
    /// Orthotropic with material axes along r, z and theta. `poisson_ab` is the contraction in
    /// `b` for a stress in `a` (so `poisson_ab / e_a = poisson_ba / e_b`).
    Orthotropic {
        /// Young's modulus along r, Pa.
        e_r_pa: f64,
        /// Young's modulus along z, Pa.
        e_z_pa: f64,
        /// Young's modulus along theta, Pa.
        e_theta_pa: f64,
        /// Poisson's ratio: contraction in z for a stress in r.
        poisson_rz: f64,
        /// Poisson's ratio: contraction in theta for a stress in r.
        poisson_rtheta: f64,
        /// Poisson's ratio: contraction in theta for a stress in z.
        poisson_ztheta: f64,
        /// Shear modulus in the (r, z) plane, Pa.
        shear_modulus_rz_pa: f64,
    },
}

/// A material: elasticity, density and Rayleigh damping `C = alpha M + beta K`.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Name for messages.
    pub name: String,
    /// Elastic constants.
    pub elasticity: Elasticity,
    /// Density, kg/m^3.
    pub density_kg_m3: f64,
    /// Mass-proportional Rayleigh coefficient alpha (1/s). It is never applied to the rigid
    /// axial translation of a free part (see `model`).
    pub rayleigh_alpha_per_s: f64,
    /// Stiffness-proportional Rayleigh coefficient beta (s).
    pub rayleigh_beta_s: f64,
}

impl Material {
    /// Isotropic, undamped material.
    pub fn isotropic(
        name: &str,
        youngs_modulus_pa: f64,
        poisson_ratio: f64,
        density_kg_m3: f64,
    ) -> Self {
        Material {
            name: name.to_string(),
            elasticity: Elasticity::Isotropic {
                youngs_modulus_pa,
                poisson_ratio,
            },
            density_kg_m3,
            rayleigh_alpha_per_s: 0.0,
            rayleigh_beta_s: 0.0,
        }
    }

    /// The same material with Rayleigh damping coefficients.
    pub fn with_rayleigh(mut self, alpha_per_s: f64, beta_s: f64) -> Self {
        self.rayleigh_alpha_per_s = alpha_per_s;
        self.rayleigh_beta_s = beta_s;
        self
    }

    fn invalid(
        &self,
        property: &'static str,
        value: f64,
        requirement: &'static str,
    ) -> StructError {
        StructError::InvalidMaterial {
            material: self.name.clone(),
            property,
            value,
            requirement,
        }
    }

    /// Checks every property and that the elasticity matrix is positive definite.
    pub fn validate(&self) -> Result<()> {
        if !(self.density_kg_m3 > 0.0 && self.density_kg_m3.is_finite()) {
            return Err(self.invalid("density_kg_m3", self.density_kg_m3, "must be > 0"));
        }
        if !(self.rayleigh_alpha_per_s >= 0.0 && self.rayleigh_alpha_per_s.is_finite()) {
            return Err(self.invalid(
                "rayleigh_alpha_per_s",
                self.rayleigh_alpha_per_s,
                "must be >= 0",
            ));
        }
        if !(self.rayleigh_beta_s >= 0.0 && self.rayleigh_beta_s.is_finite()) {
            return Err(self.invalid("rayleigh_beta_s", self.rayleigh_beta_s, "must be >= 0"));
        }
        match self.elasticity {
            Elasticity::Isotropic {
                youngs_modulus_pa,
                poisson_ratio,
            } => {
                if !(youngs_modulus_pa > 0.0 && youngs_modulus_pa.is_finite()) {
                    return Err(self.invalid(
                        "youngs_modulus_pa",
                        youngs_modulus_pa,
                        "must be > 0",
                    ));
                }
                if !(poisson_ratio > -1.0 && poisson_ratio < 0.5) {
                    return Err(self.invalid(
                        "poisson_ratio",
                        poisson_ratio,
                        "must lie in (-1, 0.5)",
                    ));
                }
            }
            Elasticity::Orthotropic {
                e_r_pa,
                e_z_pa,
                e_theta_pa,
                shear_modulus_rz_pa,
                ..
            } => {
                for (p, v) in [
                    ("e_r_pa", e_r_pa),
                    ("e_z_pa", e_z_pa),
                    ("e_theta_pa", e_theta_pa),
                    ("shear_modulus_rz_pa", shear_modulus_rz_pa),
                ] {
                    if !(v > 0.0 && v.is_finite()) {
                        return Err(self.invalid(p, v, "must be > 0"));
                    }
                }
                if Cholesky::new(self.elasticity_matrix()).is_none() {
                    return Err(self.invalid(
                        "poisson ratios",
                        0.0,
                        "the orthotropic compliance must be positive definite",
                    ));
                }
            }
        }
        Ok(())
    }

    /// The 4 x 4 elasticity matrix D (stress = D strain), order `[rr, zz, tt, rz]`.
    pub fn elasticity_matrix(&self) -> Matrix4<f64> {
        match self.elasticity {
            Elasticity::Isotropic {
                youngs_modulus_pa: e,
                poisson_ratio: nu,
            } => {
                let c = e / ((1.0 + nu) * (1.0 - 2.0 * nu));
                let a = c * (1.0 - nu);
                let b = c * nu;
                let g = e / (2.0 * (1.0 + nu));
                Matrix4::new(a, b, b, 0.0, b, a, b, 0.0, b, b, a, 0.0, 0.0, 0.0, 0.0, g)
            }
            Elasticity::Orthotropic {
                e_r_pa,
                e_z_pa,
                e_theta_pa,
                poisson_rz,
                poisson_rtheta,
                poisson_ztheta,
                shear_modulus_rz_pa,
            } => {
                let s12 = -poisson_rz / e_r_pa;
                let s13 = -poisson_rtheta / e_r_pa;
                let s23 = -poisson_ztheta / e_z_pa;
                let s = Matrix4::new(
                    1.0 / e_r_pa,
                    s12,
                    s13,
                    0.0,
                    s12,
                    1.0 / e_z_pa,
                    s23,
                    0.0,
                    s13,
                    s23,
                    1.0 / e_theta_pa,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    1.0 / shear_modulus_rz_pa,
                );
                s.try_inverse().unwrap_or_else(Matrix4::zeros)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn orthotropic_with_isotropic_constants_matches_isotropic() {
        // Identity: an orthotropic material with E, nu, G = E/(2(1+nu)) in every direction is
        // the isotropic material.
        let (e, nu) = (200e9, 0.3);
        let iso = Material::isotropic("steel", e, nu, 7850.0);
        let mut ortho = iso.clone();
        ortho.elasticity = Elasticity::Orthotropic {
            e_r_pa: e,
            e_z_pa: e,
            e_theta_pa: e,
            poisson_rz: nu,
            poisson_rtheta: nu,
            poisson_ztheta: nu,
            shear_modulus_rz_pa: e / (2.0 * (1.0 + nu)),
        };
        ortho.validate().unwrap();
        let (a, b) = (iso.elasticity_matrix(), ortho.elasticity_matrix());
        for i in 0..16 {
            assert_relative_eq!(a[i], b[i], epsilon = 1e-6 * e);
        }
    }

    #[test]
    fn bad_properties_are_named() {
        let m = Material::isotropic("plate", 0.0, 0.3, 7850.0);
        let msg = m.validate().unwrap_err().to_string();
        assert!(
            msg.contains("plate") && msg.contains("youngs_modulus_pa"),
            "{msg}"
        );
        let m = Material::isotropic("plate", 1e9, 0.3, -1.0);
        let msg = m.validate().unwrap_err().to_string();
        assert!(msg.contains("density_kg_m3") && msg.contains("-1"), "{msg}");
        let m = Material::isotropic("plate", 1e9, 0.5, 1.0);
        assert!(m
            .validate()
            .unwrap_err()
            .to_string()
            .contains("poisson_ratio"));
    }
}
