//! Boundary-element solver for a gas bubble in a potential-flow liquid near rigid, moving or
//! (through the coupling protocol) deformable bodies.
//!
//! The bubble's dynamics (`dynamics`: physics, integrator, events, energies) are written once
//! against the `dynamics::Discretisation` of the liquid's boundary, which the axisymmetric
//! boundary-element method (`axisym`, on `mesh`, `bem`, `spline`) implements, and the
//! three-dimensional one on triangulated surfaces (`triangulated`: so far the bubble alone,
//! with symmetry planes, the wall and gravity).
//!
//! Numerical kernels (`elliptic`, `quadrature`, `spline`, `kernels`, `mesh`, `bem`, `dynamics`,
//! `axisym`, `triangulated`, `rayleigh_plesset`) do no I/O; files are read and written only by
//! `io` and the binary.
//!
//! # Embedding the solver
//!
//! A scene built in code (lengths in R_max, pressures in P_o, times in R_max sqrt(rho / P_o)),
//! run to its end time, and its numbers read: here the free-field bubble of
//! `docs/REFERENCES.md` s. 1 (P_g0 = 100 P_o, k = 1.25, R0 = 0.148509 R_max) on a coarse
//! 16-segment meridian, against the independent Rayleigh-Plesset integration.
//!
//! ```
//! use fluid_bem::{drive, BubbleSpec, NoObserver, Numerics, RayleighPlesset, Scene, Simulation};
//! use fluid_bem::{Stop, Tracker, Wall};
//!
//! let bubble = BubbleSpec {
//!     initial_radius: 0.148509,
//!     center_z: 0.0,
//!     strength: 100.0,
//!     polytropic_index: 1.25,
//!     vapour_pressure: 0.0,
//!     surface_tension: 0.0,
//!     segments: 16,
//!     initial_potential: 0.0,
//! };
//! let scene = Scene {
//!     bubble: bubble.clone(),
//!     gravity: 0.0,
//!     wall: Wall::None,
//!     bodies: Vec::new(),
//!     probes: Vec::new(),
//!     numerics: Numerics::default(),
//!     end_time: 1.2,
//! };
//! let mut sim = Simulation::new(scene)?;
//! let (outcome, tracker) = drive(&mut sim, &mut NoObserver);
//! assert_eq!(outcome?, Stop::EndTime);
//! let (t_max, v_max) = tracker.max_volume.expect("the bubble grew to a maximum");
//!
//! let reference = RayleighPlesset {
//!     strength: bubble.strength,
//!     polytropic_index: bubble.polytropic_index,
//!     initial_radius: bubble.initial_radius,
//!     vapour_pressure: bubble.vapour_pressure,
//!     surface_tension: bubble.surface_tension,
//! }
//! .solve(1.2, 1e-12);
//! let (t_ref, r_ref) = reference.max.expect("a maximum");
//! assert!((Tracker::radius_of(v_max) / r_ref - 1.0).abs() < 1e-3);
//! assert!((t_max / t_ref - 1.0).abs() < 1e-3);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]
// Index loops over nodes read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod axisym;
pub mod bem;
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
pub mod scales;
pub mod scene;
pub mod similitude;
pub mod spline;
pub mod summary;
pub mod triangulated;

pub use axisym::Axisymmetric;
pub use bem::Wall;
pub use driver::{
    drive, drive_coupled, NoObserver, Observer, ObserverError, RunError, Stop, Tracker,
};
pub use dynamics::{Diagnostics, Discretisation, Event, SimError, Simulation};
pub use rayleigh_plesset::{RayleighPlesset, RpSolution};
pub use scene::{Body, BodyGeometry, BodyMotion, BubbleSpec, Numerics, Probe, Scene};
pub use summary::{RunStatus, Summary};
