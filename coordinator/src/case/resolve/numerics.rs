//! `[numerics]`: tolerances, step bounds, quadrature and redistribution of the fluid's solver.

use crate::case::{invalid, non_negative, positive, CaseError, NumericsInput};
use fluid_bem::bem::QuadratureOptions;
use fluid_bem::scene::Numerics;

/// A bubble's cycle in the time scale T, rounded up: the free-field period is 1.83 T for an
/// empty cavity (twice Rayleigh's collapse time 0.915 T) and 1.99 T at the strength 100 of
/// cases/rayleigh-free-field.toml.
pub const CYCLE_T: f64 = 2.0;

/// The smallest step the fluid takes before it gives up with a step underflow, T: no step
/// bound may be below it.
pub const STEP_UNDERFLOW_T: f64 = 1e-12;

/// Validates `[numerics]` (but `bubble_segments`, the bubble's) for a run to `end_time`, T.
pub(super) fn numerics(n_in: &NumericsInput, end_time: f64) -> Result<Numerics, CaseError> {
    positive("numerics.tolerance", n_in.tolerance)?;
    if n_in.max_steps == 0 {
        return Err(invalid("numerics.max_steps", "must be at least 1"));
    }
    // a step is at most dt_max, and about dphi_max / |D phi / D t| with |D phi / D t| ~ 1
    // (P_o) over most of a cycle: a run of min(end, a cycle) needs at least that over the
    // bound steps, which must not exceed max_steps
    let span = end_time.min(CYCLE_T);
    let per_step = span / n_in.max_steps as f64;
    let (floor, origin) = if per_step >= STEP_UNDERFLOW_T {
        (
            per_step,
            format!(
                "{span:.4} T / max_steps {}: the run's length or one bubble cycle (~{CYCLE_T} T), whichever is shorter, over the steps a run may take",
                n_in.max_steps
            ),
        )
    } else {
        (
            STEP_UNDERFLOW_T,
            "the fluid's step underflow, below which it gives up".to_string(),
        )
    };
    for (key, v) in [
        ("numerics.dphi_max", n_in.dphi_max),
        ("numerics.dt_max", n_in.dt_max),
    ] {
        positive(key, v)?;
        if v < floor {
            return Err(invalid(
                key,
                format!("{v:e} is below the accepted floor {floor:e} ({origin}): with smaller steps the run could not finish"),
            ));
        }
    }
    // the whole run, at steps of at most dt_max, must fit in max_steps
    if end_time > n_in.dt_max * n_in.max_steps as f64 {
        return Err(invalid(
            "time.end_s",
            format!(
                "the run lasts {end_time:e} T (T = R_max sqrt(rho / P_o)), more than max_steps x dt_max = {} x {} T: it could never finish",
                n_in.max_steps, n_in.dt_max
            ),
        ));
    }
    positive("numerics.near_ratio", n_in.near_ratio)?;
    positive("numerics.jet_gap", n_in.jet_gap)?;
    if !(2..=32).contains(&n_in.quadrature_points) {
        return Err(invalid(
            "numerics.quadrature_points",
            "must lie between 2 and 32",
        ));
    }
    if !(2..=24).contains(&n_in.singular_quadrature_points) {
        return Err(invalid(
            "numerics.singular_quadrature_points",
            "must lie between 2 and 24",
        ));
    }
    if !n_in.redistribute_ratio.is_finite() || n_in.redistribute_ratio <= 1.0 {
        return Err(invalid(
            "numerics.redistribute_ratio",
            format!(
                "must be a finite number greater than 1 (got {}; a large one redistributes never)",
                n_in.redistribute_ratio
            ),
        ));
    }
    Ok(Numerics {
        quadrature: QuadratureOptions {
            regular_points: n_in.quadrature_points,
            singular_points: n_in.singular_quadrature_points,
            near_ratio: n_in.near_ratio,
            ..Default::default()
        },
        tolerance: n_in.tolerance,
        dphi_max: n_in.dphi_max,
        dt_max: n_in.dt_max,
        dt_initial: 1e-6,
        redistribute_ratio: n_in.redistribute_ratio,
        curvature_refinement: non_negative(
            "numerics.curvature_refinement",
            n_in.curvature_refinement,
        )?,
        max_node_density: match n_in.max_node_density {
            None => f64::INFINITY,
            Some(v) if v >= 1.0 => v,
            Some(_) => {
                return Err(invalid(
                    "numerics.max_node_density",
                    "must be at least 1 (the density of equal arc length)",
                ))
            }
        },
        smoothing_interval: n_in.smoothing_interval,
        jet_gap: n_in.jet_gap,
        max_steps: n_in.max_steps,
    })
}
