//! fluid-bem's validation tests against analytic values, one binary.
//!
//! Grouped in one binary so that the workspace links a handful of test executables, not forty;
//! each module is one former test file.

mod bodies_3d;
mod body_pressure;
mod free_field_3d;
mod sphere_harmonics;
mod wall_3d;
