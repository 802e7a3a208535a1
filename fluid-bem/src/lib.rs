//! Axisymmetric boundary-element solver for a gas bubble in a potential-flow liquid near rigid,
//! moving or (through the coupling protocol) deformable bodies.
//!
//! The bubble's dynamics (`dynamics`: physics, integrator, events, energies) are written once
//! against the `dynamics::Discretisation` of the liquid's boundary, which the axisymmetric
//! boundary-element method (`axisym`, on `mesh`, `bem`, `spline`) implements.
//!
//! Numerical kernels (`elliptic`, `quadrature`, `spline`, `kernels`, `mesh`, `bem`, `dynamics`,
//! `axisym`, `rayleigh_plesset`) do no I/O; files are read and written only by `io` and the
//! binary.

// Index loops over nodes read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod axisym;
pub mod bem;
pub mod case;
pub mod coupling;
pub mod driver;
pub mod dynamics;
pub mod elliptic;
pub mod input;
pub mod io;
pub mod kernels;
pub mod link;
pub mod mesh;
pub mod ode;
pub mod quadrature;
pub mod rayleigh_plesset;
pub mod scene;
pub mod similitude;
pub mod spline;
pub mod summary;
