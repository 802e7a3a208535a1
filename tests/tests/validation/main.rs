//! Cross-crate validation against analytic and published values, one binary (a module per scene).
//!
//! Grouped in one binary so that the workspace links a handful of test executables, not forty;
//! each module is one former test file.

mod breathing_sphere;
mod coupled_energy;
mod coupled_rigid;
mod extreme;
mod free_field;
mod neutral_buoyancy;
mod plate_flexible;
mod seed_cases;
mod seed_scenes;
mod sphere_3d;
mod sphere_modes;
mod sphere_trends;
mod walls;
mod wetted_plate;
