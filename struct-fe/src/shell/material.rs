//! Shell sections: thickness and a linear elastic plane-stress material (isotropic or
//! orthotropic), with the transverse shear correction factor 5/6.

use super::{ShellError, ShellResult};

/// Shear correction factor of the transverse shear stiffness (Reissner-Mindlin, 5/6).
pub const SHEAR_CORRECTION: f64 = 5.0 / 6.0;

/// A linear elastic material in plane stress (sigma_33 = 0 along the director).
#[derive(Clone, Debug, PartialEq)]
pub enum ShellMaterial {
    /// Isotropic: Young's modulus, Poisson's ratio, density.
    Isotropic {
        /// Young's modulus, Pa.
        youngs_modulus_pa: f64,
        /// Poisson's ratio.
        poisson_ratio: f64,
        /// Density, kg/m^3.
        density_kg_m3: f64,
    },
    /// Orthotropic in the tangent plane, material axis 1 the projection of the global
    /// direction `axis_1` onto the tangent plane, axis 3 the shell normal.
    Orthotropic {
        /// Young's modulus along axis 1, Pa.
        e1_pa: f64,
        /// Young's modulus along axis 2, Pa.
        e2_pa: f64,
        /// Major Poisson's ratio nu_12 (strain along 2 from stress along 1).
        nu12: f64,
        /// In-plane shear modulus, Pa.
        g12_pa: f64,
        /// Transverse shear modulus in the 1-3 plane, Pa.
        g13_pa: f64,
        /// Transverse shear modulus in the 2-3 plane, Pa.
        g23_pa: f64,
        /// Density, kg/m^3.
        density_kg_m3: f64,
        /// Global direction whose tangent projection is material axis 1.
        axis_1: [f64; 3],
    },
}

/// Elastic matrices in the material axes: plane stress (eps11, eps22, gamma12) and transverse
/// shear (gamma13, gamma23), the latter already multiplied by the shear correction factor.
#[derive(Clone, Copy, Debug)]
pub struct MaterialMatrices {
    /// Plane-stress stiffness, Pa.
    pub plane: [[f64; 3]; 3],
    /// Transverse shear stiffness k G (diagonal), Pa.
    pub shear: [f64; 2],
}

impl ShellMaterial {
    /// An isotropic material.
    pub fn isotropic(youngs_modulus_pa: f64, poisson_ratio: f64, density_kg_m3: f64) -> Self {
        ShellMaterial::Isotropic {
            youngs_modulus_pa,
            poisson_ratio,
            density_kg_m3,
        }
    }

    /// Density, kg/m^3.
    pub fn density_kg_m3(&self) -> f64 {
        match self {
            ShellMaterial::Isotropic { density_kg_m3, .. }
            | ShellMaterial::Orthotropic { density_kg_m3, .. } => *density_kg_m3,
        }
    }

    /// Checks every property (positive moduli, positive-definite compliance, density >= 0).
    pub fn validate(&self) -> ShellResult<()> {
        let positive = |property: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(ShellError::InvalidProperty {
                    property,
                    value,
                    requirement: "a positive finite number",
                })
            }
        };
        let rho = self.density_kg_m3();
        if !(rho.is_finite() && rho >= 0.0) {
            return Err(ShellError::InvalidProperty {
                property: "density_kg_m3",
                value: rho,
                requirement: "a finite number >= 0",
            });
        }
        match self {
            ShellMaterial::Isotropic {
                youngs_modulus_pa,
                poisson_ratio,
                ..
            } => {
                positive("youngs_modulus_pa", *youngs_modulus_pa)?;
                if !(poisson_ratio.is_finite() && *poisson_ratio > -1.0 && *poisson_ratio < 0.5) {
                    return Err(ShellError::InvalidProperty {
                        property: "poisson_ratio",
                        value: *poisson_ratio,
                        requirement: "-1 < nu < 0.5",
                    });
                }
            }
            ShellMaterial::Orthotropic {
                e1_pa,
                e2_pa,
                nu12,
                g12_pa,
                g13_pa,
                g23_pa,
                axis_1,
                ..
            } => {
                positive("e1_pa", *e1_pa)?;
                positive("e2_pa", *e2_pa)?;
                positive("g12_pa", *g12_pa)?;
                positive("g13_pa", *g13_pa)?;
                positive("g23_pa", *g23_pa)?;
                let nu21 = nu12 * e2_pa / e1_pa;
                if !(nu12.is_finite() && 1.0 - nu12 * nu21 > 0.0) {
                    return Err(ShellError::InvalidProperty {
                        property: "nu12",
                        value: *nu12,
                        requirement: "nu12^2 < E1 / E2 (positive-definite compliance)",
                    });
                }
                let n = axis_1.iter().map(|a| a * a).sum::<f64>().sqrt();
                if !(n.is_finite() && n > 0.0) {
                    return Err(ShellError::InvalidProperty {
                        property: "axis_1 length",
                        value: n,
                        requirement: "a non-zero finite vector",
                    });
                }
            }
        }
        Ok(())
    }

    /// Elastic matrices in the material axes.
    pub fn matrices(&self) -> MaterialMatrices {
        match self {
            ShellMaterial::Isotropic {
                youngs_modulus_pa: e,
                poisson_ratio: nu,
                ..
            } => {
                let c = e / (1.0 - nu * nu);
                let g = e / (2.0 * (1.0 + nu));
                MaterialMatrices {
                    plane: [[c, c * nu, 0.0], [c * nu, c, 0.0], [0.0, 0.0, g]],
                    shear: [SHEAR_CORRECTION * g, SHEAR_CORRECTION * g],
                }
            }
            ShellMaterial::Orthotropic {
                e1_pa,
                e2_pa,
                nu12,
                g12_pa,
                g13_pa,
                g23_pa,
                ..
            } => {
                let nu21 = nu12 * e2_pa / e1_pa;
                let d = 1.0 - nu12 * nu21;
                MaterialMatrices {
                    plane: [
                        [e1_pa / d, nu12 * e2_pa / d, 0.0],
                        [nu12 * e2_pa / d, e2_pa / d, 0.0],
                        [0.0, 0.0, *g12_pa],
                    ],
                    shear: [SHEAR_CORRECTION * g13_pa, SHEAR_CORRECTION * g23_pa],
                }
            }
        }
    }

    /// The global direction of material axis 1 (orthotropic only).
    pub fn axis_1(&self) -> Option<[f64; 3]> {
        match self {
            ShellMaterial::Isotropic { .. } => None,
            ShellMaterial::Orthotropic { axis_1, .. } => Some(*axis_1),
        }
    }

    /// Plane-stress bending stiffness of a plate of this (isotropic) material, E h^3 / (12 (1 -
    /// nu^2)), N m; for an orthotropic material the value along axis 1, E1 h^3 / (12 (1 - nu12
    /// nu21)).
    pub fn bending_stiffness_n_m(&self, thickness_m: f64) -> f64 {
        self.matrices().plane[0][0] * thickness_m.powi(3) / 12.0
    }
}

/// A shell section: a uniform thickness, its material and the material's Rayleigh damping
/// (`C_e = alpha M_e + beta K_e` for every element of the section, assembled per element).
#[derive(Clone, Debug, PartialEq)]
pub struct ShellSection {
    /// Thickness, m.
    pub thickness_m: f64,
    /// Material.
    pub material: ShellMaterial,
    /// Mass-proportional Rayleigh coefficient alpha, 1/s (0: none).
    pub rayleigh_alpha_per_s: f64,
    /// Stiffness-proportional Rayleigh coefficient beta, s (0: none).
    pub rayleigh_beta_s: f64,
}

impl ShellSection {
    /// A section.
    pub fn new(thickness_m: f64, material: ShellMaterial) -> Self {
        ShellSection {
            thickness_m,
            material,
            rayleigh_alpha_per_s: 0.0,
            rayleigh_beta_s: 0.0,
        }
    }

    /// The section with Rayleigh damping `alpha M + beta K` (alpha in 1/s, beta in s): a
    /// mode of angular frequency omega gets the damping ratio `alpha / (2 omega) + beta omega
    /// / 2`.
    pub fn with_rayleigh(mut self, alpha_per_s: f64, beta_s: f64) -> Self {
        self.rayleigh_alpha_per_s = alpha_per_s;
        self.rayleigh_beta_s = beta_s;
        self
    }

    /// Whether the section has Rayleigh damping.
    pub fn is_damped(&self) -> bool {
        self.rayleigh_alpha_per_s != 0.0 || self.rayleigh_beta_s != 0.0
    }

    /// Checks the thickness (positive, finite) and the material.
    pub fn validate(&self) -> ShellResult<()> {
        if !(self.thickness_m.is_finite() && self.thickness_m > 0.0) {
            return Err(ShellError::InvalidProperty {
                property: "thickness_m",
                value: self.thickness_m,
                requirement: "a positive finite number",
            });
        }
        for (property, value) in [
            ("rayleigh_alpha_per_s", self.rayleigh_alpha_per_s),
            ("rayleigh_beta_s", self.rayleigh_beta_s),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ShellError::InvalidProperty {
                    property,
                    value,
                    requirement: "a non-negative finite number",
                });
            }
        }
        self.material.validate()
    }
}
