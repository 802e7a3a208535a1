//! `[coupling]`: how the fluid iterates with its structures, and how long a structure may take.

use crate::case::{
    invalid, non_negative, positive, AccelerationKind, CaseError, CouplingInput, CouplingSchemeKind,
};
use fluid_bem::coupling::{Acceleration, CouplingOptions, Scheme};

/// The fluid's coupling options (`length_m` the length scale, m: the structure tolerance is
/// nondimensional there).
pub(super) fn coupling_options(
    c: &CouplingInput,
    length_m: f64,
) -> Result<CouplingOptions, CaseError> {
    let omega = positive("coupling.relaxation", c.relaxation)?;
    if omega > 1.0 {
        return Err(invalid("coupling.relaxation", "must lie in (0, 1]"));
    }
    let scheme = match c.scheme {
        CouplingSchemeKind::Explicit => Scheme::Explicit,
        CouplingSchemeKind::Implicit => Scheme::Implicit(match c.acceleration {
            AccelerationKind::IqnIls => Acceleration::IqnIls {
                initial_omega: omega,
                reuse: c.reuse,
            },
            AccelerationKind::Aitken => Acceleration::Aitken {
                initial_omega: omega,
            },
            AccelerationKind::Constant => Acceleration::Constant { omega },
        }),
    };
    if c.max_iterations == 0 {
        return Err(invalid("coupling.max_iterations", "must be at least 1"));
    }
    Ok(CouplingOptions {
        scheme,
        relative_tolerance: positive("coupling.relative_tolerance", c.relative_tolerance)?,
        absolute_tolerance: non_negative("coupling.absolute_tolerance", c.absolute_tolerance)?,
        max_iterations: c.max_iterations,
        non_convergence_retries: c.non_convergence_retries,
        added_mass: c.added_mass,
        structure_tolerance: match c.structure_tolerance_m {
            Some(v) => positive("coupling.structure_tolerance_m", v)? / length_m,
            None => CouplingOptions::default().structure_tolerance,
        },
    })
}

/// `[coupling] step_timeout_s`, s.
pub(super) fn step_timeout_s(c: &CouplingInput) -> Result<f64, CaseError> {
    positive("coupling.step_timeout_s", c.step_timeout_s)
}

/// `[coupling] stop_grace_s`, s (zero: SIGKILL right after SIGTERM).
pub(super) fn stop_grace_s(c: &CouplingInput) -> Result<f64, CaseError> {
    non_negative("coupling.stop_grace_s", c.stop_grace_s)
}
