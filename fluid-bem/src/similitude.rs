//! Underwater-explosion bubble similitude (Cole 1948): the free-field maximum radius and period
//! of a charge's gas bubble, and the calibration of the Rayleigh-Plesset initial state that
//! reproduces both.
//!
//! R_max = J (W / Z)^(1/3), T = K W^(1/3) / Z^(5/6), with W the charge mass (kg) and Z the
//! hydrostatic head (depth plus the atmospheric head, m of water).

use crate::rayleigh_plesset::RayleighPlesset;

/// Atmospheric head used with Cole's constants (33 ft of water).
pub const ATMOSPHERIC_HEAD_M: f64 = 10.1;

/// Bubble constants of an explosive, SI: J in m^(4/3) kg^(-1/3), K in s m^(5/6) kg^(-1/3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Explosive {
    /// Name as case files spell it ("TNT", "CH-6").
    pub name: &'static str,
    /// J of R_max = J (W / Z)^(1/3), m^(4/3) kg^(-1/3).
    pub radius_constant: f64,
    /// K of T = K W^(1/3) / Z^(5/6), s m^(5/6) kg^(-1/3).
    pub period_constant: f64,
    /// Where the constants come from.
    pub source: &'static str,
}

/// TNT: J = 12.6 ft^(4/3) lb^(-1/3) = 3.364 m^(4/3) kg^(-1/3), K = 4.36 s ft^(5/6) lb^(-1/3) =
/// 2.108 s m^(5/6) kg^(-1/3) (Cole 1948, docs/REFERENCES.md s. 2).
pub const TNT: Explosive = Explosive {
    name: "TNT",
    radius_constant: 3.364,
    period_constant: 2.108,
    source: "Cole 1948 (TNT)",
};

/// CH-6 (RDX-based): bubble energy 1.047 times TNT's, calibrated so that 10.3 g at 166.5 ft gives
/// the seed paper's R_max = 0.62 ft (its plate standoff 0.465 ft = 0.75 R_max). Both constants
/// scale with the cube root of the energy ratio.
pub const CH6: Explosive = Explosive {
    name: "CH-6",
    radius_constant: 3.364 * 1.015_450_1,
    period_constant: 2.108 * 1.015_450_1,
    source:
        "TNT constants scaled by (1.047)^(1/3), calibrated to the seed paper's Seneca Lake shot 1",
};

/// The explosive of a name, in any case, with `_` or a space for `-` ("tnt", "ch6", "CH_6").
pub fn explosive_by_name(name: &str) -> Option<Explosive> {
    match name.to_ascii_uppercase().replace(['_', ' '], "-").as_str() {
        "TNT" => Some(TNT),
        "CH-6" | "CH6" => Some(CH6),
        _ => None,
    }
}

/// Free-field maximum radius (m) and period (s) of a charge of `mass_kg` at `depth_m`.
pub fn free_field(explosive: &Explosive, mass_kg: f64, depth_m: f64) -> (f64, f64) {
    let z = depth_m + ATMOSPHERIC_HEAD_M;
    (
        explosive.radius_constant * (mass_kg / z).cbrt(),
        explosive.period_constant * mass_kg.cbrt() / z.powf(5.0 / 6.0),
    )
}

/// Nondimensional initial state (R0 / R_max, P_g0 / P_o) for polytropic index `k` whose
/// Rayleigh-Plesset solution has R_max = 1 and first period `period_scaled` (in units of
/// R_max sqrt(rho / P_o)). Returns None if no strength in [1.01, 1e6] matches.
pub fn calibrate(period_scaled: f64, k: f64) -> Option<(f64, f64)> {
    let period = |eps: f64| {
        let r0 = initial_radius_for_strength(eps, k);
        let rp = RayleighPlesset {
            strength: eps,
            polytropic_index: k,
            initial_radius: r0,
            vapour_pressure: 0.0,
            surface_tension: 0.0,
        };
        rp.solve(4.0, 1e-11).min.map(|m| m.0).unwrap_or(f64::NAN)
    };
    // the period falls monotonically with the strength
    let (mut lo, mut hi) = (1.01_f64.ln(), 1e6_f64.ln());
    let (plo, phi) = (period(lo.exp()), period(hi.exp()));
    if !(plo >= period_scaled && phi <= period_scaled) {
        return None;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if period(mid.exp()) > period_scaled {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let eps = (0.5 * (lo + hi)).exp();
    Some((initial_radius_for_strength(eps, k), eps))
}

/// R0 in (0, 1) with eps (R0^3 - R0^(3k)) / (k - 1) = 1 - R0^3 (R_max = 1), by bisection.
pub fn initial_radius_for_strength(eps: f64, k: f64) -> f64 {
    let f = |r0: f64| RayleighPlesset::strength_for_unit_max(r0, k) - eps;
    // strength_for_unit_max decreases from +inf (r0 -> 0) to 1 (r0 -> 1)
    let (mut lo, mut hi) = (1e-8, 1.0 - 1e-12);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn seneca_shot_one_scales() {
        // 10.3 g CH-6 at 166.5 ft: R_max = 0.62 ft by construction (seed paper)
        let (rmax, _t) = free_field(&CH6, 0.0103, 166.5 * 0.3048);
        assert_relative_eq!(rmax / 0.3048, 0.62, max_relative = 2e-3);
        // with TNT's constants, 0.611 ft and about 14.9 ms (docs/REFERENCES.md s. 2)
        let (r, t) = free_field(&TNT, 0.0103, 166.5 * 0.3048);
        assert_relative_eq!(r / 0.3048, 0.611, max_relative = 3e-3);
        assert!((0.0147..0.0151).contains(&t), "{t}");
    }

    #[test]
    fn calibration_matches_the_reference_strengths() {
        // docs/REFERENCES.md s. 2: T1 / (R_max sqrt(rho/P)) of about 1.955 calibrates eps about
        // 83 (k = 1.4) and about 188 (k = 1.25)
        let (_, eps14) = calibrate(1.955, 1.4).unwrap();
        assert!((75.0..92.0).contains(&eps14), "{eps14}");
        let (r0, eps125) = calibrate(1.955, 1.25).unwrap();
        assert!((170.0..205.0).contains(&eps125), "{eps125}");
        // and the calibrated state reproduces the period
        let rp = RayleighPlesset {
            strength: eps125,
            polytropic_index: 1.25,
            initial_radius: r0,
            vapour_pressure: 0.0,
            surface_tension: 0.0,
        };
        let s = rp.solve(4.0, 1e-11);
        assert_relative_eq!(s.min.unwrap().0, 1.955, max_relative = 1e-6);
        assert_relative_eq!(s.max.unwrap().1, 1.0, max_relative = 1e-6);
    }
}
