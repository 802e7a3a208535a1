//! struct-fe's validation tests against analytic and published values (continuum, plate, sphere,
//! shell elements, integrators, added mass), one binary.
//!
//! Grouped in one binary so that the workspace links a handful of test executables, not forty;
//! each module is one former test file.

#[path = "../common/mod.rs"]
mod common;

mod added_mass;
mod dynamics;
mod plate;
mod shell_dynamics;
mod shells;
mod sphere;
