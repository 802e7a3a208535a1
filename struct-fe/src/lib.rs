//! `struct-fe`: axisymmetric implicit structural dynamics for bubblefsi.
//!
//! 4-node axisymmetric continuum elements in (r, z) (incompatible modes by default, mean
//! dilatation and plain as options), linear elastic materials with Rayleigh damping, Newmark /
//! HHT-alpha / generalised-alpha time integration with variable steps and a reused symbolic
//! sparse Cholesky factorisation, wetted-surface pressure loads with the axisymmetric r
//! weighting, preload from uniform pressures, modal analysis, energy bookkeeping.
//!
//! Everything is SI: metres, pascals, kilograms, seconds, newtons (forces and masses include
//! the full circumference, 2 pi r). Numerical kernels do no I/O; only [`io`] touches files.
//!
//! The entry point for a coupling server is [`CoupledStructure`], implemented by
//! [`dynamics::TransientSolver`]; with the `server` feature, `server` adapts it and
//! [`rigid::RigidBody`] to the coupling protocol, and `config` builds either from a structure
//! file (`docs/STRUCTURE.md`). Three-dimensional shells are in [`shell`]: their transient
//! solver `shell::transient::ShellTransient` and, with `server`, `shell::serve::ShellServer`
//! (`kind = "shell"` files, `config::load_served`).

#![warn(missing_docs)]
// Index loops over DOF components and equations mirror the formulas; iterator chains would not.
#![allow(clippy::needless_range_loop)]

pub mod dynamics;
pub mod element;
pub mod error;
pub mod io;
pub mod material;
pub mod mesh;
pub mod model;
pub mod modes;
pub mod sparse;

pub use dynamics::{EnergyBalance, InitialState, StepState, TimeScheme, TransientSolver};
pub use element::{Formulation, MassMatrix};
pub use error::{Result, StructError};
pub use material::{Elasticity, Material};
pub use mesh::{Element, Mesh, PlateMesh, SphereMesh};
pub use model::{EdgePressure, Model, ModelSpec, Support, WettedMeridian};
pub use modes::{natural_modes, Mode};

/// What a fluid-structure coupling server needs from a structure, in process (`server` adapts
/// it to `protocol::StructureSolver`): its wetted meridian, one implicit step under the wetted pressures at the end of the step, and a checkpoint to
/// repeat a step (strong coupling iterations, rejected fluid steps).
pub trait CoupledStructure {
    /// The wetted meridian handed to the fluid (nodes, edges, structure node ids).
    fn wetted_meridian(&self) -> WettedMeridian;
    /// Advances by `dt` seconds with the wetted nodal pressures (Pa) at the end of the step;
    /// returns the motion of the wetted nodes at the end of the step.
    fn advance(&mut self, dt: f64, nodal_pressures_pa: &[f64]) -> Result<StepState>;
    /// Saves the current state (time, displacements, velocities, accelerations, energies).
    fn checkpoint(&mut self);
    /// Returns to the last checkpoint (kept, so it can be restored again).
    fn restore(&mut self) -> Result<()>;
}
#[cfg(feature = "server")]
pub mod config;
pub mod rigid;
#[cfg(feature = "server")]
pub mod server;
pub mod shell;
