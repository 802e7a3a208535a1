//! The bubble's physics at its surface, independent of how the surface is discretised: the
//! gas law, the liquid's pressure at the surface (gas, vapour, surface tension), the unsteady
//! Bernoulli equation for D phi / D t following a surface node and for the liquid's pressure
//! (on the bodies, at the probes), and the gas's stored energy.
//! Nondimensional (pressures in P_o, lengths in R_max).

use crate::scene::{BubbleSpec, Scene};

/// Volume of the initial sphere, the gas law's reference volume.
pub fn initial_volume(bubble: &BubbleSpec) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * bubble.initial_radius.powi(3)
}

/// Adiabatic (polytropic) gas pressure at volume `volume`: `eps (V_0 / V)^k`.
pub fn gas_pressure(bubble: &BubbleSpec, initial_volume: f64, volume: f64) -> f64 {
    bubble.strength * (initial_volume / volume).powf(bubble.polytropic_index)
}

/// D phi / D t at a surface node moving with the liquid (unsteady Bernoulli equation, the
/// liquid's pressure at the surface `p_v + p_g - sigma kappa` for the sum of the principal
/// curvatures `curvature`): `1 + |u|^2 / 2 - p_liquid - gravity (z - z_c)`.
pub fn bernoulli_dphi_dt(
    bubble: &BubbleSpec,
    gravity: f64,
    gas_pressure: f64,
    curvature: f64,
    speed_squared: f64,
    z: f64,
) -> f64 {
    let p_liquid = bubble.vapour_pressure + gas_pressure - bubble.surface_tension * curvature;
    1.0 + 0.5 * speed_squared - p_liquid - gravity * (z - bubble.center_z)
}

/// The Dirichlet data of the phi_t problem on the bubble: the Eulerian derivative
/// `phi_t = D phi / D t - |u|^2` at a surface node.
pub fn eulerian_phi_t(dphi_dt: f64, speed_squared: f64) -> f64 {
    dphi_dt - speed_squared
}

/// The liquid's pressure less phi_t at height `z` where the liquid's speed squared is
/// `speed_squared`: `1 - gravity (z - z_c) - |grad phi|^2 / 2`; the pressure is this less
/// phi_t (on the bodies: `pressure_less_phi_t(..) - phi_t`).
pub fn pressure_less_phi_t(scene: &Scene, z: f64, speed_squared: f64) -> f64 {
    scene.hydrostatic_pressure(z) - 0.5 * speed_squared
}

/// The liquid's pressure (unsteady Bernoulli) at height `z` where phi_t is `phi_t`:
/// `1 - gravity (z - z_c) - phi_t - |grad phi|^2 / 2`, evaluated in that order (at the
/// liquid probes).
pub fn liquid_pressure(scene: &Scene, z: f64, phi_t: f64, speed_squared: f64) -> f64 {
    scene.hydrostatic_pressure(z) - phi_t - 0.5 * speed_squared
}

/// Energy stored in the gas at volume `volume` (the work it can do expanding to infinity),
/// `p_g V / (k - 1)`, or `-eps V_0 ln(V / V_0)` for an isothermal gas.
pub fn gas_energy(bubble: &BubbleSpec, initial_volume: f64, volume: f64, gas_pressure: f64) -> f64 {
    let k = bubble.polytropic_index;
    if (k - 1.0).abs() < 1e-12 {
        -bubble.strength * initial_volume * (volume / initial_volume).ln()
    } else {
        gas_pressure * volume / (k - 1.0)
    }
}

/// The sum of squares of one node's velocity components, `velocity` laid out in blocks of `n`.
pub fn speed_squared(velocity: &[f64], n: usize, j: usize) -> f64 {
    let mut u2 = 0.0;
    for c in 0..velocity.len() / n {
        let v = velocity[c * n + j];
        u2 += v * v;
    }
    u2
}
