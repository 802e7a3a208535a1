//! `[numerics]`: tolerances, step bounds, quadrature and redistribution of the fluid's solver.

use crate::case::{invalid, non_negative, positive, CaseError, NumericsInput};
use fluid_bem::bem::QuadratureOptions;
use fluid_bem::scene::Numerics;

/// Validates `[numerics]` (but `bubble_segments`, the bubble's).
pub(super) fn numerics(n_in: &NumericsInput) -> Result<Numerics, CaseError> {
    positive("numerics.tolerance", n_in.tolerance)?;
    positive("numerics.dphi_max", n_in.dphi_max)?;
    positive("numerics.dt_max", n_in.dt_max)?;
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
    if n_in.redistribute_ratio.is_nan() || n_in.redistribute_ratio <= 1.0 {
        return Err(invalid(
            "numerics.redistribute_ratio",
            "must be greater than 1",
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
