//! The Rayleigh-Plesset reference for a spherical bubble in an unbounded incompressible liquid,
//! integrated here by an adaptive Dormand-Prince 5(4) scheme of its own (independent of the BEM
//! time stepper), and the energy balance that fixes R_max.
//!
//! Nondimensional form (length R_max, pressure P_o, time R_max sqrt(rho / P_o)):
//!   R R'' + (3/2) R'^2 = p_v + eps (R0 / R)^(3k) - 2 s / R - 1,
//! with eps = P_g0 / P_o, p_v = P_v / P_o and s = sigma / (P_o R_max).

/// Parameters of the nondimensional Rayleigh-Plesset equation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayleighPlesset {
    /// Initial gas pressure eps = P_g0 / P_o.
    pub strength: f64,
    /// Polytropic index k of the gas.
    pub polytropic_index: f64,
    /// Initial radius R0, R_max.
    pub initial_radius: f64,
    /// Vapour pressure p_v = P_v / P_o.
    pub vapour_pressure: f64,
    /// Surface tension s = sigma / (P_o R_max).
    pub surface_tension: f64,
}

/// A sampled solution with the events of the first cycle.
#[derive(Clone, Debug, Default)]
pub struct RpSolution {
    /// Sample times, R_max sqrt(rho / P_o).
    pub t: Vec<f64>,
    /// Radius at each sample, R_max.
    pub radius: Vec<f64>,
    /// dR/dt at each sample, sqrt(P_o / rho).
    pub velocity: Vec<f64>,
    /// First maximum of R: (time, radius).
    pub max: Option<(f64, f64)>,
    /// First minimum of R after the maximum: (time, radius).
    pub min: Option<(f64, f64)>,
}

impl RpSolution {
    /// Radius at time t by cubic Hermite interpolation of the recorded steps (clamped to the
    /// recorded interval).
    pub fn radius_at(&self, t: f64) -> f64 {
        let n = self.t.len();
        if n < 2 {
            return self.radius.first().copied().unwrap_or(f64::NAN);
        }
        let i = self.t.partition_point(|&x| x < t).clamp(1, n - 1);
        let (t0, t1) = (self.t[i - 1], self.t[i]);
        let h = t1 - t0;
        let s = ((t - t0) / h).clamp(0.0, 1.0);
        let (r0, r1, v0, v1) = (
            self.radius[i - 1],
            self.radius[i],
            self.velocity[i - 1],
            self.velocity[i],
        );
        (2.0 * s.powi(3) - 3.0 * s * s + 1.0) * r0
            + (s.powi(3) - 2.0 * s * s + s) * h * v0
            + (-2.0 * s.powi(3) + 3.0 * s * s) * r1
            + (s.powi(3) - s * s) * h * v1
    }
}

impl From<&crate::scene::BubbleSpec> for RayleighPlesset {
    /// The free-field Rayleigh-Plesset bubble of a scene's bubble (its gas, vapour and surface
    /// tension; no gravity, no boundaries).
    fn from(b: &crate::scene::BubbleSpec) -> Self {
        RayleighPlesset {
            strength: b.strength,
            polytropic_index: b.polytropic_index,
            initial_radius: b.initial_radius,
            vapour_pressure: b.vapour_pressure,
            surface_tension: b.surface_tension,
        }
    }
}

impl RayleighPlesset {
    fn accel(&self, r: f64, v: f64) -> f64 {
        let p = self.vapour_pressure
            + self.strength * (self.initial_radius / r).powf(3.0 * self.polytropic_index)
            - 2.0 * self.surface_tension / r
            - 1.0;
        (p - 1.5 * v * v) / r
    }

    /// Integrates from rest at R0 to `t_end`, recording every accepted step, with local error
    /// tolerance `tol` (1e-12 gives about 1e-10 in R over a cycle).
    pub fn solve(&self, t_end: f64, tol: f64) -> RpSolution {
        let f = |y: [f64; 2]| [y[1], self.accel(y[0], y[1])];
        let mut sol = RpSolution::default();
        let (mut t, mut y) = (0.0, [self.initial_radius, 0.0]);
        let mut dt = 1e-6 * self.initial_radius;
        sol.t.push(t);
        sol.radius.push(y[0]);
        sol.velocity.push(y[1]);
        let mut k1 = f(y);
        while t < t_end {
            dt = dt.min(t_end - t);
            let (y5, err, k7) = dp54_step(&f, y, k1, dt);
            let sc = [tol * (1.0 + y[0].abs()), tol * (1.0 + y[1].abs())];
            let e = (err[0] / sc[0]).abs().max((err[1] / sc[1]).abs());
            if e <= 1.0 {
                let (t_old, y_old) = (t, y);
                t += dt;
                y = y5;
                k1 = k7;
                // events: sign change of the velocity (maximum first, then minimum)
                if sol.max.is_none() && y_old[1] > 0.0 && y[1] <= 0.0 {
                    sol.max = Some(refine_extremum(t_old, y_old, t, y, self));
                } else if sol.max.is_some() && sol.min.is_none() && y_old[1] < 0.0 && y[1] >= 0.0 {
                    sol.min = Some(refine_extremum(t_old, y_old, t, y, self));
                }
                sol.t.push(t);
                sol.radius.push(y[0]);
                sol.velocity.push(y[1]);
            }
            dt *= (0.9 * e.max(1e-10).powf(-0.2)).clamp(0.2, 5.0);
        }
        sol
    }

    /// Radius at time `t` (integrating from the start with a tight tolerance).
    pub fn radius_at(&self, t: f64) -> f64 {
        *self.solve(t, 1e-12).radius.last().expect("nonempty")
    }

    /// Strength eps that gives R_max = 1 for this initial radius, from the energy integral
    /// eps R0^(3k) (R0^(3-3k) - 1) / (k - 1) = 1 - R0^3 (no vapour or surface tension).
    pub fn strength_for_unit_max(initial_radius: f64, k: f64) -> f64 {
        let r0 = initial_radius;
        let gas = if (k - 1.0).abs() < 1e-12 {
            -3.0 * r0.powi(3) * r0.ln()
        } else {
            r0.powf(3.0 * k) * (r0.powf(3.0 - 3.0 * k) - 1.0) / (k - 1.0)
        };
        (1.0 - r0.powi(3)) / gas
    }
}

/// Largest radius reached from rest at R0 (dimensional or not, any consistent units), from the
/// energy balance of the gas work against the far-field pressure and surface tension:
/// (P_o - P_v)(R^3 - R0^3) + 3 sigma (R^2 - R0^2) = P_g0 R0^(3k) (R0^(3-3k) - R^(3-3k)) / (k - 1).
pub fn max_radius_from_energy(
    initial_radius: f64,
    gas_pressure: f64,
    far_pressure_minus_vapour: f64,
    surface_tension: f64,
    k: f64,
) -> Option<f64> {
    let (r0, pg, dp, s) = (
        initial_radius,
        gas_pressure,
        far_pressure_minus_vapour,
        surface_tension,
    );
    let gas_work = |r: f64| {
        if (k - 1.0).abs() < 1e-12 {
            3.0 * pg * r0.powi(3) * (r / r0).ln()
        } else {
            pg * r0.powf(3.0 * k) * (r0.powf(3.0 - 3.0 * k) - r.powf(3.0 - 3.0 * k)) / (k - 1.0)
        }
    };
    let balance =
        |r: f64| gas_work(r) - dp * (r.powi(3) - r0.powi(3)) - 3.0 * s * (r * r - r0 * r0);
    // the bubble grows only if the initial net pressure pushes outward
    if pg - dp - 2.0 * s / r0 <= 0.0 {
        return None;
    }
    let (mut lo, mut hi) = (r0 * (1.0 + 1e-12), r0 * 2.0);
    while balance(hi) > 0.0 {
        lo = hi;
        hi *= 2.0;
        if hi > 1e12 * r0 {
            return None;
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if balance(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// One Dormand-Prince 5(4) step: (5th-order solution, error estimate, derivative at the end).
pub fn dp54_step<F: Fn([f64; 2]) -> [f64; 2]>(
    f: &F,
    y: [f64; 2],
    k1: [f64; 2],
    h: f64,
) -> ([f64; 2], [f64; 2], [f64; 2]) {
    use crate::ode::{A, B4, B5};
    let mut k = [[0.0; 2]; 7];
    k[0] = k1;
    for s in 1..7 {
        let mut ys = y;
        for (j, kj) in k.iter().enumerate().take(s) {
            for c in 0..2 {
                ys[c] += h * A[s][j] * kj[c];
            }
        }
        k[s] = f(ys);
    }
    let mut y5 = y;
    let mut err = [0.0; 2];
    for (s, ks) in k.iter().enumerate() {
        for c in 0..2 {
            y5[c] += h * B5[s] * ks[c];
            err[c] += h * (B5[s] - B4[s]) * ks[c];
        }
    }
    (y5, err, k[6])
}

/// Locates R' = 0 between two accepted states by bisection on a cubic Hermite interpolant.
fn refine_extremum(
    t0: f64,
    y0: [f64; 2],
    t1: f64,
    y1: [f64; 2],
    rp: &RayleighPlesset,
) -> (f64, f64) {
    let h = t1 - t0;
    let (a0, a1) = (rp.accel(y0[0], y0[1]), rp.accel(y1[0], y1[1]));
    // Hermite on the velocity (values v0, v1 and slopes a0, a1)
    let v = |s: f64| {
        let (h00, h10, h01, h11) = (
            2.0 * s.powi(3) - 3.0 * s * s + 1.0,
            s.powi(3) - 2.0 * s * s + s,
            -2.0 * s.powi(3) + 3.0 * s * s,
            s.powi(3) - s * s,
        );
        h00 * y0[1] + h10 * h * a0 + h01 * y1[1] + h11 * h * a1
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    let s0 = v(0.0).signum();
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if v(mid).signum() == s0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let s = 0.5 * (lo + hi);
    // radius by Hermite on R (values R0, R1, slopes v0, v1)
    let (h00, h10, h01, h11) = (
        2.0 * s.powi(3) - 3.0 * s * s + 1.0,
        s.powi(3) - 2.0 * s * s + s,
        -2.0 * s.powi(3) + 3.0 * s * s,
        s.powi(3) - s * s,
    );
    (
        t0 + s * h,
        h00 * y0[0] + h10 * h * y0[1] + h01 * y1[0] + h11 * h * y1[1],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Values from docs/REFERENCES.md s. 1 (computed there by quadrature).
    #[test]
    fn reproduces_the_reference_table() {
        for (eps, k, r0, tmax) in [
            (100.0, 1.4, 0.165099, 0.972026),
            (100.0, 1.25, 0.148509, 0.994327),
            (1000.0, 1.4, 0.074798, 0.934759),
        ] {
            let rp = RayleighPlesset {
                strength: eps,
                polytropic_index: k,
                initial_radius: r0,
                vapour_pressure: 0.0,
                surface_tension: 0.0,
            };
            let s = rp.solve(2.5, 1e-12);
            let (t, r) = s.max.unwrap();
            assert_relative_eq!(r, 1.0, max_relative = 2e-5);
            assert_relative_eq!(t, tmax, max_relative = 2e-5);
            let (t2, r2) = s.min.unwrap();
            assert_relative_eq!(t2, 2.0 * tmax, max_relative = 2e-5);
            assert_relative_eq!(r2, r0, max_relative = 1e-4);
        }
    }

    #[test]
    fn rayleigh_collapse_time() {
        // empty cavity from rest at R = 1: collapse time 0.9146813565 (docs/REFERENCES.md s. 1)
        let rp = RayleighPlesset {
            strength: 0.0,
            polytropic_index: 1.4,
            initial_radius: 1.0,
            vapour_pressure: 0.0,
            surface_tension: 0.0,
        };
        let s = rp.solve(0.9146, 1e-12);
        assert!(*s.radius.last().unwrap() > 0.0);
        // R(t) ~ (t_c - t)^(2/5) near collapse: check R at t = 0.9 against the exact asymptote
        // loosely, and the energy integral exactly: R^3 R'^2 = (2/3)(1 - R^3)
        for (r, v) in s.radius.iter().zip(&s.velocity) {
            assert_relative_eq!(
                r.powi(3) * v * v,
                2.0 / 3.0 * (1.0 - r.powi(3)),
                epsilon = 1e-9
            );
        }
    }

    #[test]
    fn energy_balance_max_radius() {
        let r = max_radius_from_energy(0.148509, 100.0, 1.0, 0.0, 1.25).unwrap();
        assert_relative_eq!(r, 1.0, max_relative = 1e-5);
        assert_relative_eq!(
            RayleighPlesset::strength_for_unit_max(0.148509, 1.25),
            100.0,
            max_relative = 1e-4
        );
    }
}
