//! The bubble's dynamics, written once against the [`Discretisation`] of the liquid's
//! boundary: the physics at the bubble surface (gas law, vapour, surface tension, gravity, the
//! Bernoulli update of the potential, [`physics`]), the adaptive Dormand-Prince 5(4) integrator
//! and its step control, body work, events and energies ([`stepper`]). The axisymmetric
//! boundary-element method ([`crate::axisym::Axisymmetric`]) implements the trait; a bubble
//! that stays a sphere ([`sphere::SphericalBubble`], one mode, closed-form boundary-value
//! problem) tests the core on its own against Rayleigh-Plesset.
//!
//! The state vector the integrator carries is laid out in blocks of `n` (the bubble's node
//! count): the `d` position components of every node, block by block, then the surface
//! potential; its derivative is the node velocities, block by block, then D phi / D t.

pub mod physics;
pub mod sphere;
pub mod stepper;

pub use stepper::{Attempt, Simulation, Snapshot};

use crate::scene::{Scene, SurfaceKinematics};

/// Why a run cannot go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The meridian cannot be splined (coincident or non-finite nodes).
    #[error("at t = {t:.6} T: {source}")]
    Geometry {
        /// Time, R_max sqrt(rho / P_o).
        t: f64,
        /// What is wrong with the meridian.
        source: crate::mesh::GeometryError,
    },
    /// A node of a triangulated surface cannot be fitted (its neighbours do not determine a
    /// quadratic surface: a tangled or collapsed mesh).
    #[error("at t = {t:.6} T: bubble node {node}: {source}")]
    SurfaceFit {
        /// Time, R_max sqrt(rho / P_o).
        t: f64,
        /// The node.
        node: usize,
        /// Why it cannot be fitted.
        source: crate::triangulated::fit::FitError,
    },
    /// The boundary-element system cannot be solved.
    #[error("at t = {t:.6} T: {source}")]
    Solve {
        /// Time, R_max sqrt(rho / P_o).
        t: f64,
        /// Why the solve failed.
        source: crate::bem::SolveError,
    },
    /// The scene has what this discretisation does not model (a triangulated body in the
    /// axisymmetric method).
    #[error("{0}")]
    Unsupported(String),
    /// A NaN or infinity in the solution.
    #[error("non-finite value (NaN or infinity) in the solution at t = {t:.6} T, node {node}")]
    NotFinite {
        /// Time, R_max sqrt(rho / P_o).
        t: f64,
        /// Global id of the node.
        node: usize,
    },
    /// The step controller shrank the step below 1e-12 T without an acceptable step.
    #[error(
        "time step underflow at t = {t:.6} T (dt = {dt:.3e} T): {surface}; last problem: {reason}"
    )]
    StepUnderflow {
        /// Time, R_max sqrt(rho / P_o).
        t: f64,
        /// The last step tried, R_max sqrt(rho / P_o).
        dt: f64,
        /// What the bubble's surface shows (`Simulation::surface_diagnosis`).
        surface: String,
        /// Why the last attempt was rejected.
        reason: String,
    },
    /// `numerics.max_steps` accepted steps without reaching the end.
    #[error("maximum number of steps ({steps}) reached at t = {t:.6} T")]
    MaxSteps {
        /// Steps taken.
        steps: usize,
        /// Time, R_max sqrt(rho / P_o).
        t: f64,
    },
    /// The bubble's volume became zero or negative.
    #[error("the bubble volume became non-positive at t = {t:.6} T")]
    Volume {
        /// Time, R_max sqrt(rho / P_o).
        t: f64,
    },
}

impl SimError {
    /// The (nondimensional) time the error names.
    pub fn time(&self) -> f64 {
        match self {
            SimError::Geometry { t, .. }
            | SimError::SurfaceFit { t, .. }
            | SimError::Solve { t, .. }
            | SimError::NotFinite { t, .. }
            | SimError::StepUnderflow { t, .. }
            | SimError::MaxSteps { t, .. }
            | SimError::Volume { t } => *t,
            SimError::Unsupported(_) => 0.0,
        }
    }
}

/// A discrete event that ends the first-cycle simulation.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// The re-entrant jet meets the far side of the bubble (axial gap closed).
    JetImpact {
        /// Time, R_max sqrt(rho / P_o).
        time: f64,
        /// Speed of the jet tip at impact, sqrt(P_o / rho).
        jet_speed: f64,
        /// Potential at the jet tip minus potential at the impact point, R_max sqrt(P_o / rho).
        circulation: f64,
        /// 0: the jet comes from the top pole (downwards), 1: from the bottom pole.
        from_bottom: bool,
    },
    /// The bubble surface touched the wall or a body.
    Contact {
        /// Time, R_max sqrt(rho / P_o).
        time: f64,
        /// What it touched ("the wall", "body 'name'").
        what: String,
    },
    /// An interior node reached the axis (pinch-off of a neck).
    PinchOff {
        /// Time, R_max sqrt(rho / P_o).
        time: f64,
        /// Index of the node on the bubble.
        node: usize,
    },
}

/// Per-step diagnostics (nondimensional: lengths R_max, times R_max sqrt(rho / P_o),
/// velocities sqrt(P_o / rho), potentials R_max sqrt(P_o / rho), pressures P_o, energies
/// P_o R_max^3).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Diagnostics {
    /// Time.
    pub t: f64,
    /// The step that led here (0 at the initial state).
    pub dt: f64,
    /// Bubble volume, R_max^3.
    pub volume: f64,
    /// dV/dt, the flux of the normal velocity through the bubble surface.
    pub volume_rate: f64,
    /// Equivalent radius (3 V / 4 pi)^(1/3).
    pub equivalent_radius: f64,
    /// Height of the top pole.
    pub z_top: f64,
    /// Height of the bottom pole.
    pub z_bottom: f64,
    /// Axial velocity of the top pole.
    pub uz_top: f64,
    /// Axial velocity of the bottom pole.
    pub uz_bottom: f64,
    /// Potential at the top pole.
    pub phi_top: f64,
    /// Potential at the bottom pole.
    pub phi_bottom: f64,
    /// Axial Kelvin impulse, integral of phi n_z over the bubble with n into the bubble.
    pub kelvin_impulse_z: f64,
    /// Kinetic energy of the liquid.
    pub kinetic_energy: f64,
    /// (1 - p_v) V: work against the ambient pressure less the vapour's.
    pub ambient_work: f64,
    /// Energy stored in the gas, p_g V / (k - 1) (`-eps V0 ln(V / V0)` for an isothermal gas).
    pub gas_energy: f64,
    /// Surface energy, s times the bubble's area.
    pub surface_energy: f64,
    /// Potential energy in the hydrostatic field of the liquid the bubble and the bodies
    /// displace, `-gravity` times their first moment about the initial centre.
    pub gravity_energy: f64,
    /// Work done on the liquid by moving bodies since t = 0.
    pub body_work: f64,
    /// Total energy (conserved up to the integrator's error).
    pub total_energy: f64,
    /// Largest deviation of the node distances from the centroid, relative to R_eq (0 for a
    /// sphere).
    pub sphericity_error: f64,
    /// Gas pressure in the bubble.
    pub gas_pressure: f64,
    /// Liquid pressure at each probe, in scene order.
    pub probe_pressures: Vec<f64>,
}

/// Pressures (nondimensional) on the bodies' nodes and at the liquid probes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Pressures {
    /// Per body, per node.
    pub bodies: Vec<Vec<f64>>,
    /// At each probe, in scene order.
    pub probes: Vec<f64>,
    /// Axial force on each body (from the liquid).
    pub forces_z: Vec<f64>,
    /// Power delivered to the liquid by each body.
    pub powers: Vec<f64>,
}

/// The bubble surface's motion at one solved state, node by node: what the Bernoulli update
/// at the surface needs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SurfaceMotion {
    /// The nodes' velocities (the nodes move with the liquid), laid out as the state's
    /// positions: one block of `n` per component.
    pub velocity: Vec<f64>,
    /// Sum of the two principal curvatures at each node, positive where the surface is convex
    /// towards the liquid (2 / R on a sphere of radius R).
    pub curvature: Vec<f64>,
    /// Height of each node (for the hydrostatic pressure).
    pub z: Vec<f64>,
}

/// A point of the bubble on the vertical through its centre (a pole of the axisymmetric
/// meridian): height, vertical velocity and potential.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pole {
    /// Height, R_max.
    pub z: f64,
    /// Axial velocity, sqrt(P_o / rho).
    pub uz: f64,
    /// Potential, R_max sqrt(P_o / rho).
    pub phi: f64,
}

/// The integrals over the liquid's boundary that the energy balance and the diagnostics need
/// at one state (nondimensional: energies in P_o R_max^3).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SurfaceIntegrals {
    /// Kinetic energy of the liquid, `-1/2 int phi dphi/dn dS` over every surface (n into the
    /// liquid).
    pub kinetic_energy: f64,
    /// dV/dt, the flux of the normal velocity through the bubble surface.
    pub volume_rate: f64,
    /// Axial Kelvin impulse, `int phi n_z dS` over the bubble with n into the bubble.
    pub kelvin_impulse_z: f64,
    /// First moment `int (z - z_c) dV` of the bubble's volume about its initial centre.
    pub first_moment: f64,
    /// Volume the bodies displace.
    pub body_volume: f64,
    /// First moment of the bodies' volume about the bubble's initial centre.
    pub body_first_moment: f64,
    /// Top of the bubble.
    pub top: Pole,
    /// Bottom of the bubble.
    pub bottom: Pole,
}

/// The liquid's boundary discretised: the bubble surface's nodes (carried by the integrator)
/// and the bodies', with the boundary-value problem solved on them. What the bubble physics,
/// the integrator, the coupling and the diagnostics ask of a discretisation; they are written
/// once against it ([`Simulation`]).
///
/// Scene and body kinematics are the core's: the discretisation is handed them.
pub trait Discretisation: Sized {
    /// Everything solved at one state (geometry, factorised operator, potential and normal
    /// velocity on every surface), reused for the pressures and the added mass.
    type Solution;

    /// Number of bubble nodes `n`; the state vector holds `d + 1` blocks of `n`.
    fn bubble_nodes(&self) -> usize;
    /// The initial state vector: the scene's spherical bubble and its initial potential.
    fn initial_state(&self, scene: &Scene) -> Vec<f64>;
    /// Imposes the state's constraints on a Runge-Kutta stage (axis nodes stay on the axis).
    fn constrain(&self, y: &mut [f64]);
    /// Solves the mixed boundary-value problem at `(t, y)` with the bodies at `bodies`
    /// (potential given on the bubble, normal velocity on the bodies).
    fn solve(
        &self,
        scene: &Scene,
        t: f64,
        y: &[f64],
        bodies: &[SurfaceKinematics],
    ) -> Result<Self::Solution, SimError>;
    /// The bubble's volume.
    fn volume(&self, solution: &Self::Solution) -> f64;
    /// The bubble's surface area.
    fn area(&self, solution: &Self::Solution) -> f64;
    /// Velocity, curvature and height of every bubble node.
    fn surface_motion(&self, scene: &Scene, solution: &Self::Solution) -> SurfaceMotion;
    /// Body and probe pressures at a solved state: solves for phi_t with the factorised
    /// operator (its Dirichlet data on the bubble `bubble_phi_t`, phi_t = D phi/Dt - |u|^2)
    /// and forms `p = 1 - gravity (z - z_c) - phi_t - |grad phi|^2 / 2`.
    fn pressures(
        &self,
        scene: &Scene,
        snap: &Snapshot<Self>,
        bubble_phi_t: Vec<f64>,
    ) -> Result<Pressures, SimError>;
    /// The liquid's added-mass operator on body `b`'s nodes: `S[i][2 j + c] = d phi_t_i /
    /// d a_{j,c}`, row-major, `n` rows by `2 n` columns (the bubble held at phi_t = 0).
    fn added_mass_operator(
        &self,
        scene: &Scene,
        snap: &Snapshot<Self>,
        b: usize,
    ) -> Result<Vec<f64>, SimError>;
    /// Added mass of each body for rigid axial translation.
    fn added_mass_z(&self, scene: &Scene, snap: &Snapshot<Self>) -> Result<Vec<f64>, SimError>;
    /// The boundary integrals of the energy balance and the poles.
    fn integrals(&self, scene: &Scene, snap: &Snapshot<Self>, y: &[f64]) -> SurfaceIntegrals;
    /// Largest deviation of the bubble nodes' distances from the centroid `(0, z_centroid)`
    /// from `radius`, relative to `radius`.
    fn sphericity_error(&self, y: &[f64], z_centroid: f64, radius: f64) -> f64;
    /// The event that ends the run at this committed state (jet impact, contact, pinch-off).
    fn detect_event(&self, scene: &Scene, snap: &Snapshot<Self>, y: &[f64]) -> Option<Event>;
    /// A redistributed (remeshed, smoothed) state after accepted step number `steps`, or
    /// `None` when the nodes are left as they are.
    fn redistribute(
        &self,
        scene: &Scene,
        steps: usize,
        snap: &Snapshot<Self>,
        y: &[f64],
    ) -> Option<Vec<f64>>;
    /// What the bubble's surface shows (a fold, a pinch) at state `y`, for the error of a run
    /// whose steps have collapsed.
    fn surface_diagnosis(&self, y: &[f64]) -> Option<String>;
}
