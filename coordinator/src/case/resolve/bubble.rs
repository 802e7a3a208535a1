//! `[bubble]`: the bubble's initial state, given or from its charge (`[bubble.charge]`, by
//! similitude), the scales it sets, and its mesh (`numerics.bubble_segments`).

use super::LiquidProperties;
use crate::case::{
    invalid, non_negative, on_axis, positive, BubbleInput, CaseError, ChargeInput,
    ChargeResolution, NumericsInput, Scales,
};
use fluid_bem::rayleigh_plesset::max_radius_from_energy;
use fluid_bem::scene::BubbleSpec;
use fluid_bem::similitude;

/// The bubble at the start, SI.
pub(super) struct InitialBubble {
    /// Its centre on the axis, m.
    pub centre_z_m: f64,
    /// R0, m.
    pub radius_m: f64,
    /// P_g0, Pa.
    pub gas_pressure_pa: f64,
    /// k, in [1, 5/3].
    pub polytropic_index: f64,
    /// The charge it comes from, with what the similitude gave.
    pub charge: Option<ChargeResolution>,
}

/// Validates `[bubble]` in the liquid `liquid`.
pub(super) fn initial_bubble(
    b: &BubbleInput,
    liquid: &LiquidProperties,
) -> Result<InitialBubble, CaseError> {
    let centre_z_m = on_axis("bubble.center_m", &b.center_m)?;
    let k = b.polytropic_index;
    if !(k.is_finite() && (1.0..=5.0 / 3.0).contains(&k)) {
        return Err(invalid(
            "bubble.polytropic_index",
            format!("must lie between 1 and 5/3 (got {k})"),
        ));
    }
    let (radius_m, gas_pressure_pa, charge) = match &b.charge {
        Some(c) => {
            if b.initial_radius_m.is_some() || b.initial_gas_pressure_pa.is_some() {
                return Err(invalid("bubble.charge", "give either [bubble.charge] or initial_radius_m and initial_gas_pressure_pa, not both"));
            }
            let res = charge(c, k, liquid)?;
            (res.initial_radius_m, res.initial_gas_pressure_pa, Some(res))
        }
        None => {
            let r0 = b.initial_radius_m.ok_or_else(|| {
                invalid(
                    "bubble.initial_radius_m",
                    "missing (or give a [bubble.charge])",
                )
            })?;
            let pg = b.initial_gas_pressure_pa.ok_or_else(|| {
                invalid(
                    "bubble.initial_gas_pressure_pa",
                    "missing (or give a [bubble.charge])",
                )
            })?;
            (
                positive("bubble.initial_radius_m", r0)?,
                non_negative("bubble.initial_gas_pressure_pa", pg)?,
                None,
            )
        }
    };
    // with a charge, its mass and depth set R0 and P_g0: name the charge's keys
    let (radius_key, pressure_key) = match charge {
        Some(_) => ("bubble.charge.mass_kg", "bubble.charge.depth_m"),
        None => ("bubble.initial_radius_m", "bubble.initial_gas_pressure_pa"),
    };
    within(
        radius_key,
        "the initial radius R0",
        radius_m,
        RADIUS_RANGE_M,
        "m",
        "from a 1 um micro-bubble, where the continuum and surface tension models still hold, to 1 km, beyond the largest explosion bubbles",
    )?;
    let strength = gas_pressure_pa / liquid.ambient_pressure_pa;
    if strength > STRENGTH_MAX {
        return Err(invalid(
            pressure_key,
            format!(
                "the strength P_g0 / P_o = {gas_pressure_pa:e} Pa / {:e} Pa = {strength:.3e} is outside the accepted range [0, {STRENGTH_MAX:e}] (up to it R_max / R0 stays below ~260 and the energy balance that sets R_max is solved to double precision; the literature's and the charges' strengths are 10 to 1000)",
                liquid.ambient_pressure_pa
            ),
        ));
    }
    Ok(InitialBubble {
        centre_z_m,
        radius_m,
        gas_pressure_pa,
        polytropic_index: k,
        charge,
    })
}

/// Accepted initial radius R0, m: from a micro-bubble (1 um, where the continuum and the
/// surface tension model still hold) to 1 km (beyond the largest explosion bubbles, ~100 m).
/// Within it R0^(3k) (k <= 5/3) and the scales stay far inside double precision's range.
pub const RADIUS_RANGE_M: (f64, f64) = (1e-6, 1e3);

/// Largest strength eps = P_g0 / P_o accepted: R_max / R0 is then at most ~260 (k = 1), the
/// energy balance's bisection and the gas law (R0/R)^3k accurate to double precision; the
/// literature's strengths (and those the charges calibrate to) are 10 to 1000, and far above
/// them the incompressible model fails anyway (wall speeds ~ sqrt(P_g0 / rho) pass the sound
/// speed).
pub const STRENGTH_MAX: f64 = 1e6;

/// `v` within `range` (inclusive), or an error naming the key, the value, the range and where
/// the range comes from (`why`).
pub(super) fn within(
    key: &str,
    what: &str,
    v: f64,
    range: (f64, f64),
    unit: &str,
    why: &str,
) -> Result<f64, CaseError> {
    if v >= range.0 && v <= range.1 {
        Ok(v)
    } else {
        Err(invalid(
            key,
            format!(
                "{what} = {v:e} {unit} is outside the accepted range [{:e}, {:e}] {unit} ({why})",
                range.0, range.1
            ),
        ))
    }
}

/// `[bubble.charge]`: the initial radius and gas pressure whose free-field maximum radius and
/// period are the similitude's for that charge at that depth, with polytropic index `k`. The
/// liquid's ambient pressure must be the charge depth's (within 2 %).
fn charge(
    c: &ChargeInput,
    k: f64,
    liquid: &LiquidProperties,
) -> Result<ChargeResolution, CaseError> {
    let rho = liquid.density_kg_m3;
    let p0 = liquid.ambient_pressure_pa;
    let pv = liquid.vapour_pressure_pa;
    let g = liquid.gravity_m_s2;
    let ex = similitude::explosive_by_name(&c.explosive).ok_or_else(|| {
        invalid(
            "bubble.charge.explosive",
            format!("unknown explosive \"{}\" (known: TNT, CH-6)", c.explosive),
        )
    })?;
    let w = positive("bubble.charge.mass_kg", c.mass_kg)?;
    let depth = positive("bubble.charge.depth_m", c.depth_m)?;
    let head_pressure =
        rho * if g > 0.0 { g } else { 9.81 } * (depth + similitude::ATMOSPHERIC_HEAD_M);
    if ((head_pressure - p0) / p0).abs() > 0.02 {
        return Err(invalid(
            "liquid.ambient_pressure_pa",
            format!("{p0} Pa disagrees with the charge depth: rho g (depth + {} m) = {head_pressure:.0} Pa", similitude::ATMOSPHERIC_HEAD_M),
        ));
    }
    let (rmax, period) = similitude::free_field(&ex, w, depth);
    let t_ref = rmax * (rho / (p0 - pv)).sqrt();
    let (r0, eps) = similitude::calibrate(period / t_ref, k).ok_or_else(|| {
        invalid(
            "bubble.charge",
            format!("no initial state with polytropic index {k} reproduces the similitude period"),
        )
    })?;
    Ok(ChargeResolution {
        explosive: ex.name.into(),
        similitude_max_radius_m: rmax,
        similitude_period_s: period,
        initial_radius_m: r0 * rmax,
        initial_gas_pressure_pa: eps * (p0 - pv),
        source: ex.source.into(),
    })
}

/// The scales: R_max of the bubble in an infinite liquid from the energy balance (a cavity
/// that cannot grow starts at its maximum), P_o, and T = R_max sqrt(rho / P_o). A bubble that
/// grows but whose energy balance finds no maximum (the solve gives up past 1e12 R0), or
/// scales that are not finite positive numbers, are errors: the scene would be in wrong units.
pub(super) fn scales(
    bubble: &InitialBubble,
    liquid: &LiquidProperties,
) -> Result<Scales, CaseError> {
    let p0 = liquid.ambient_pressure_pa;
    let dp = p0 - liquid.vapour_pressure_pa;
    let (r0, pg, sigma) = (
        bubble.radius_m,
        bubble.gas_pressure_pa,
        liquid.surface_tension_n_m,
    );
    let grows = pg - dp - 2.0 * sigma / r0 > 0.0;
    let length = match max_radius_from_energy(r0, pg, dp, sigma, bubble.polytropic_index) {
        Some(r) => r,
        None if !grows => r0,
        None => {
            return Err(invalid(
                "bubble.initial_gas_pressure_pa",
                format!("the energy balance that sets R_max finds no maximum radius for R0 = {r0:e} m, P_g0 = {pg:e} Pa, P_o - P_v = {dp:e} Pa"),
            ))
        }
    };
    let scales = Scales {
        length_m: length,
        pressure_pa: p0,
        time_s: length * (liquid.density_kg_m3 / p0).sqrt(),
        density_kg_m3: liquid.density_kg_m3,
    };
    let finite = |v: f64| v.is_finite() && v > 0.0;
    if !(finite(scales.length_m)
        && finite(scales.time_s)
        && finite(scales.velocity_m_s())
        && finite(scales.energy_j()))
    {
        return Err(invalid(
            "liquid",
            format!(
                "the scales R_max = {:e} m, T = {:e} s are not finite positive numbers in double precision",
                scales.length_m, scales.time_s
            ),
        ));
    }
    Ok(scales)
}

/// `numerics.bubble_segments`: the segments of the bubble's meridian.
pub(super) fn segments(n: &NumericsInput) -> Result<usize, CaseError> {
    if n.bubble_segments < 8 || n.bubble_segments > 400 {
        return Err(invalid(
            "numerics.bubble_segments",
            "must lie between 8 and 400",
        ));
    }
    Ok(n.bubble_segments)
}

impl InitialBubble {
    /// The scene's bubble, nondimensional (`length_m` the length scale R_max, m), on
    /// `segments` meridian segments, at rest.
    pub fn spec(&self, liquid: &LiquidProperties, length_m: f64, segments: usize) -> BubbleSpec {
        let p0 = liquid.ambient_pressure_pa;
        BubbleSpec {
            initial_radius: self.radius_m / length_m,
            center_z: self.centre_z_m / length_m,
            strength: self.gas_pressure_pa / p0,
            polytropic_index: self.polytropic_index,
            vapour_pressure: liquid.vapour_pressure_pa / p0,
            surface_tension: liquid.surface_tension_n_m / (p0 * length_m),
            segments,
            initial_potential: 0.0,
        }
    }
}
