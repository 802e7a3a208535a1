//! The reference scales of a run (R_max, P_o, R_max sqrt(rho / P_o)) and what a charge resolved
//! to: the fluid's only link to SI. The case file that defines them is the coordinator's.

use serde::{Deserialize, Serialize};

/// Reference scales: length R_max (free-field maximum radius from the energy balance),
/// pressure P_o, time R_max sqrt(rho / P_o).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scales {
    /// R_max, m.
    pub length_m: f64,
    /// P_o, the ambient pressure at the initial bubble centre, Pa.
    pub pressure_pa: f64,
    /// T = R_max sqrt(rho / P_o), s.
    pub time_s: f64,
    /// The liquid's density rho, kg/m^3.
    pub density_kg_m3: f64,
}

impl Scales {
    /// Velocity R_max / T = sqrt(P_o / rho), m/s.
    pub fn velocity_m_s(&self) -> f64 {
        self.length_m / self.time_s
    }
    /// Energy P_o R_max^3, J.
    pub fn energy_j(&self) -> f64 {
        self.pressure_pa * self.length_m.powi(3)
    }
    /// Volume R_max^3, m^3.
    pub fn volume_m3(&self) -> f64 {
        self.length_m.powi(3)
    }
    /// Impulse rho R^3 (R/T) = R^3 sqrt(rho P_o)... in N s: pressure * length^2 * time.
    pub fn impulse_n_s(&self) -> f64 {
        self.pressure_pa * self.length_m.powi(2) * self.time_s
    }
    /// Force P_o R_max^2, N.
    pub fn force_n(&self) -> f64 {
        self.pressure_pa * self.length_m.powi(2)
    }
    /// Acceleration R_max / T^2 in m/s^2.
    pub fn acceleration_m_s2(&self) -> f64 {
        self.length_m / (self.time_s * self.time_s)
    }
    /// The added-mass operator's unit (pressure per acceleration), rho R_max = P_o T^2 /
    /// R_max, in Pa per m/s^2.
    pub fn added_mass_pa_s2_m(&self) -> f64 {
        self.pressure_pa * self.time_s * self.time_s / self.length_m
    }
}

/// What a charge resolves to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChargeResolution {
    /// The explosive's name.
    pub explosive: String,
    /// Free-field maximum radius by the similitude, m.
    pub similitude_max_radius_m: f64,
    /// Free-field bubble period by the similitude, s.
    pub similitude_period_s: f64,
    /// Initial bubble radius that reproduces both, m.
    pub initial_radius_m: f64,
    /// Initial gas pressure that reproduces both, Pa.
    pub initial_gas_pressure_pa: f64,
    /// Where the explosive's constants come from.
    pub source: String,
}
