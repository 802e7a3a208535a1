//! `[liquid]`: the liquid's properties, SI.

use crate::case::{invalid, non_negative, positive, CaseError, Liquid};

/// The validated `[liquid]` table, SI.
pub(super) struct LiquidProperties {
    /// rho, kg/m^3.
    pub density_kg_m3: f64,
    /// P_o, Pa.
    pub ambient_pressure_pa: f64,
    /// P_v, Pa, below P_o.
    pub vapour_pressure_pa: f64,
    /// g, m/s^2.
    pub gravity_m_s2: f64,
    /// sigma, N/m.
    pub surface_tension_n_m: f64,
}

/// Validates `[liquid]`.
pub(super) fn liquid(l: &Liquid) -> Result<LiquidProperties, CaseError> {
    let density_kg_m3 = positive("liquid.density_kg_m3", l.density_kg_m3)?;
    let ambient_pressure_pa = positive("liquid.ambient_pressure_pa", l.ambient_pressure_pa)?;
    let vapour_pressure_pa = non_negative("liquid.vapour_pressure_pa", l.vapour_pressure_pa)?;
    if vapour_pressure_pa >= ambient_pressure_pa {
        return Err(invalid(
            "liquid.vapour_pressure_pa",
            "must be below the ambient pressure",
        ));
    }
    if let Some(c) = l.sound_speed_m_s {
        positive("liquid.sound_speed_m_s", c)?;
    }
    Ok(LiquidProperties {
        density_kg_m3,
        ambient_pressure_pa,
        vapour_pressure_pa,
        gravity_m_s2: non_negative("liquid.gravity_m_s2", l.gravity_m_s2)?,
        surface_tension_n_m: non_negative("liquid.surface_tension_n_m", l.surface_tension_n_m)?,
    })
}

impl LiquidProperties {
    /// The scene's gravity, rho g R_max / P_o (the square of the buoyancy parameter delta),
    /// with `length_m` the length scale R_max, m.
    pub fn buoyancy_parameter_squared(&self, length_m: f64) -> f64 {
        self.density_kg_m3 * self.gravity_m_s2 * length_m / self.ambient_pressure_pa
    }
}
