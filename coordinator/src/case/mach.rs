//! The flow's speed against the liquid's speed of sound. The model is incompressible: it
//! holds while the bubble's wall and jet are slow against the sound speed c
//! (`[liquid] sound_speed_m_s`, water's 1480 m/s by default). The compressible corrections of
//! the bubble's equation of motion are first order in the Mach number Rdot / c (Keller &
//! Miksis 1980, J. Acoust. Soc. Am. 68, 628; Prosperetti & Lezzi 1986, J. Fluid Mech. 168,
//! 457: the Keller-Miksis and Gilmore equations differ from Rayleigh-Plesset by factors
//! 1 +- Rdot / c and a radiation term R / c dp/dt), so at Mach 0.1 they are ~10 % of the
//! terms the model keeps: [`MACH_WARNING`]. Above it `check` and `run` warn; they do not
//! refuse (the seed papers' explosion bubbles pass it at their collapse, and their peak loads
//! are still compared).
//!
//! `check` has only the case: it estimates the peak wall speed from the Rayleigh-Plesset
//! energy balance of the free-field bubble ([`estimated_peak_wall_speed`]); `run` has the
//! run's own peak wall and jet speeds (`bubble.max_wall_speed_m_s`, `jet_velocity_m_s` of
//! summary.json).

use super::Resolved;
use std::f64::consts::PI;

/// The Mach number above which the incompressible model is warned about (see the module).
pub const MACH_WARNING: f64 = 0.1;

/// The free-field bubble's peak wall speed over its first cycle, in units of sqrt(P_o / rho),
/// from the energy balance of Rayleigh-Plesset (the bubble starts at rest at R0): the liquid's
/// kinetic energy 2 pi R^3 Rdot^2 is the gas's work from R0 to R less the work against the
/// ambient pressure (less the vapour's) and the surface energy gained. Without losses the
/// collapse retraces the growth, so the largest speed between R0 and the other turning point
/// is the cycle's. Nondimensional: R0 in R_max, `strength` P_g0 / P_o, `vapour` P_v / P_o,
/// `surface_tension` sigma / (P_o R_max). Infinite where the speed has no bound (an empty
/// cavity's collapse: Rdot ~ R^(-3/2) as R -> 0).
pub fn peak_wall_speed(
    r0: f64,
    strength: f64,
    polytropic_index: f64,
    vapour: f64,
    surface_tension: f64,
) -> f64 {
    let k = polytropic_index;
    let v0 = 4.0 * PI / 3.0 * r0.powi(3);
    let speed_squared = |r: f64| {
        let v = 4.0 * PI / 3.0 * r.powi(3);
        let gas = if (k - 1.0).abs() < 1e-12 {
            strength * v0 * (v / v0).ln()
        } else {
            strength * v0 * (1.0 - (v0 / v).powf(k - 1.0)) / (k - 1.0)
        };
        let work = gas - (1.0 - vapour) * (v - v0) - 4.0 * PI * surface_tension * (r * r - r0 * r0);
        work / (2.0 * PI * r.powi(3))
    };
    // the radii the bubble reaches: from R0 outwards (it grows) or inwards (it collapses)
    // until the speed vanishes, sampled geometrically
    let grows = speed_squared(r0 * (1.0 + 1e-6)) > 0.0;
    let samples = 4000;
    let factor: f64 = if grows { 1e3 } else { 1e-6 };
    let mut peak: f64 = 0.0;
    for i in 1..=samples {
        let r = r0 * factor.powf(i as f64 / samples as f64);
        let u2 = speed_squared(r);
        if u2.is_nan() || u2 <= 0.0 {
            return peak.sqrt();
        }
        peak = peak.max(u2);
    }
    // no turning point within a factor 1e3 (1e-6) of R0
    f64::INFINITY
}

/// [`peak_wall_speed`] of a resolved case, m/s.
pub fn estimated_peak_wall_speed(r: &Resolved) -> f64 {
    let b = &r.scene.bubble;
    peak_wall_speed(
        b.initial_radius,
        b.strength,
        b.polytropic_index,
        b.vapour_pressure,
        b.surface_tension,
    ) * r.scales.velocity_m_s()
}

/// `check`'s line on the estimate, and its warning above [`MACH_WARNING`].
pub fn check_lines(r: &Resolved) -> (String, Option<String>) {
    let c = r.case.liquid.sound_speed_or_default();
    let u = estimated_peak_wall_speed(r);
    let line = format!(
        "flow speed: peak wall speed ~ {} (free field, Rayleigh-Plesset energy balance) against the sound speed {c} m/s: Mach {}",
        if u.is_finite() { format!("{u:.4e} m/s") } else { "unbounded".into() },
        if u.is_finite() { format!("{:.3}", u / c) } else { "unbounded".into() },
    );
    let warning = (!u.is_finite() || u / c > MACH_WARNING).then(|| {
        format!(
            "the estimated peak wall speed {} is above Mach {MACH_WARNING} (sound speed {c} m/s): \
             the incompressible model's errors, first order in Mach, exceed ~10 % near the \
             collapse (a jet can be faster still)",
            if u.is_finite() {
                format!("{u:.4e} m/s (Mach {:.3})", u / c)
            } else {
                "(unbounded: an empty cavity's free-field collapse; near a wall or a body the \
                 run ends at the jet's impact, whose speed summary.json gives)"
                    .into()
            }
        )
    });
    (line, warning)
}

/// The run's warning: its peak wall or jet speed (m/s, from summary.json) above
/// [`MACH_WARNING`] of the sound speed `c`.
pub fn run_warning(wall_m_s: Option<f64>, jet_m_s: Option<f64>, c: f64) -> Option<String> {
    let (what, u) = [("wall", wall_m_s), ("jet", jet_m_s)]
        .into_iter()
        .filter_map(|(w, u)| u.map(|u| (w, u.abs())))
        .filter(|(_, u)| u.is_finite())
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    (u / c > MACH_WARNING).then(|| {
        format!(
            "the peak {what} speed {u:.4e} m/s is Mach {:.3}, above Mach {MACH_WARNING} (sound speed {c} m/s): \
             the incompressible model's errors, first order in Mach, exceed ~10 % there",
            u / c
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The energy balance against Rayleigh's collapse: an empty cavity (no gas) collapsing
    /// from R_max has Rdot^2 = (2/3)(R_max^3 / R^3 - 1): no bound; with gas the speed peaks
    /// and the estimate is finite; it grows with the strength as sqrt(P_g0 / rho) does.
    #[test]
    fn the_peak_wall_speed_follows_the_energy_balance() {
        assert_eq!(peak_wall_speed(1.0, 0.0, 1.4, 0.0, 0.0), f64::INFINITY);
        let weak = peak_wall_speed(0.1485, 100.0, 1.25, 0.0, 0.0);
        let strong = peak_wall_speed(0.1485 / 2.0, 800.0, 1.25, 0.0, 0.0);
        assert!(
            weak.is_finite() && weak > 1.0 && strong > 2.0 * weak,
            "{weak} {strong}"
        );
        // below sqrt(P_g0 / rho), the gas's own scale
        assert!(weak < 10.0, "{weak}");
        // the estimate at R between R0 and R_max: at R = 2 R0 for k = 1.25, by hand
        let (r0, e, k) = (0.1485_f64, 100.0, 1.25);
        let r = 2.0 * r0;
        let by_hand = ((2.0 / 3.0)
            * (e * (r0 / r).powi(3) * (1.0 - (r0 / r).powf(3.0 * (k - 1.0))) / (k - 1.0)
                - (1.0 - (r0 / r).powi(3))))
        .sqrt();
        assert!(weak >= by_hand, "{weak} {by_hand}");
        assert_eq!(run_warning(Some(100.0), Some(40.0), 1480.0), None);
        let w = run_warning(Some(100.0), Some(-400.0), 1480.0).unwrap();
        assert!(
            w.contains("peak jet speed 4.0000e2 m/s is Mach 0.270"),
            "{w}"
        );
    }
}
