//! The coordinator's studies and coupled validations, one binary: flexible bodies, stability of the
//! coupling schemes, error against run time.
//!
//! Grouped in one binary so that the workspace links a handful of test executables, not forty;
//! each module is one former test file.

#[path = "../common/mod.rs"]
mod common;

mod flexible;
mod stability;
mod study;
mod study_coupled;
