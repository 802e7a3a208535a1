//! Three-dimensional shells: MITC4 (4-node quadrilateral, Dvorkin-Bathe assumed transverse
//! shear), MITC3 (3-node triangle, Lee-Bathe tying) and, experimental, MITC3+ (the triangle
//! with a condensed cubic rotation bubble) degenerated-continuum shell elements
//! with six degrees of freedom per node (three translations, three rotations, all in the
//! global frame), a Hughes-Brezzi-type drilling stabilisation, isotropic and orthotropic
//! plane-stress materials, consistent and lumped mass with rotary inertia, mesh generators,
//! sparse assembly with supports and loads, linear statics and natural modes.
//!
//! Units are SI throughout (m, Pa, kg/m^3, N). The formulation and the verification are in
//! `docs/SHELLS.md`.
//!
//! Per-material Rayleigh damping and the implicit integrators of [`crate::dynamics`] are in
//! [`transient`]; with the `server` feature, [`serve`] puts a shell model behind the coupling
//! protocol (`struct-fe serve`, `kind = "shell"` structure files).
//!
//! Not done yet: geometric nonlinearity, stress recovery.

mod added_mass;
pub mod element;
pub mod material;
pub mod mesh;
pub mod model;
#[cfg(feature = "server")]
pub mod serve;
pub mod transient;

pub use element::element_pressure_load_matrix;
pub use element::{
    element_mass, element_stiffness, element_stiffness_with, element_surface_load, ElementGeometry,
    MassKind, TriangleKind, DEFAULT_DRILLING_FACTOR,
};
pub use material::{ShellMaterial, ShellSection};
pub use mesh::{ShellCell, ShellMesh, SplitKind};
pub use model::{
    Assembled, Dof, ShellLoads, ShellMode, ShellModel, ShellOptions, ShellSolution, Supports,
};

use thiserror::Error;

/// Everything that can go wrong while building or solving a shell model; every message names
/// the element, node, group or value at fault.
#[derive(Debug, Error)]
pub enum ShellError {
    /// An element whose geometry is folded, inverted or collapsed: the Jacobian determinant at
    /// an integration point is not positive (relative to the product of its base vectors).
    #[error("shell element {element} is inverted or degenerate: relative Jacobian determinant {relative_det:.3e} at (r, s, t) = ({r:.3}, {s:.3}, {t:.3})")]
    DegenerateElement {
        /// Element index (or 0 for a lone element).
        element: usize,
        /// det J / (|g_r| |g_s| |g_t|).
        relative_det: f64,
        /// Natural coordinate r of the point.
        r: f64,
        /// Natural coordinate s of the point.
        s: f64,
        /// Thickness coordinate t of the point.
        t: f64,
    },
    /// An element with a number of nodes that is neither 3 nor 4, or mismatched arrays.
    #[error("shell element {element}: {detail}")]
    BadElement {
        /// Element index.
        element: usize,
        /// What is wrong.
        detail: String,
    },
    /// A nodal director that is zero or not finite.
    #[error("node {node}: director {director:?} is not a non-zero finite vector")]
    BadDirector {
        /// Node index.
        node: usize,
        /// The director given.
        director: [f64; 3],
    },
    /// A section or material property out of range.
    #[error("shell section: {property} = {value:e} is not valid ({requirement})")]
    InvalidProperty {
        /// Name of the property.
        property: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// An orthotropic material axis normal to the shell surface at some point.
    #[error(
        "orthotropic material axis {axis:?} is (nearly) normal to the shell at element {element}"
    )]
    MaterialAxisNormal {
        /// Element index.
        element: usize,
        /// The material direction 1 given.
        axis: [f64; 3],
    },
    /// An element refers to a node that does not exist.
    #[error("shell element {element} refers to node {node}, but the mesh has {node_count} nodes")]
    NodeOutOfRange {
        /// Element index.
        element: usize,
        /// The node index.
        node: usize,
        /// Number of nodes.
        node_count: usize,
    },
    /// An element refers to a section that does not exist.
    #[error("shell element {element} uses section {section}, but {count} sections are defined")]
    MissingSection {
        /// Element index.
        element: usize,
        /// Section index.
        section: usize,
        /// Number of sections.
        count: usize,
    },
    /// A node group that is not in the mesh.
    #[error("the shell mesh has no group named \"{name}\" (groups present: {available})")]
    MissingGroup {
        /// Name asked for.
        name: String,
        /// The names present.
        available: String,
    },
    /// A node used by a support or a load that does not exist.
    #[error("node {node} does not exist (the mesh has {node_count} nodes)")]
    NoSuchNode {
        /// Node index.
        node: usize,
        /// Number of nodes.
        node_count: usize,
    },
    /// A load or prescribed value that is not finite.
    #[error("{what} is not finite")]
    NonFinite {
        /// Which input.
        what: String,
    },
    /// Invalid mesh generator parameters.
    #[error("shell mesh generator: {0}")]
    InvalidGenerator(String),
    /// A node that belongs to no cell (its DOFs would have no stiffness and no mass).
    #[error("node {node} belongs to no shell element")]
    OrphanNode {
        /// Node index.
        node: usize,
    },
    /// Every degree of freedom is constrained.
    #[error("every degree of freedom is constrained: nothing to solve")]
    NoFreeDofs,
    /// A transient (time-stepping) request that cannot be honoured.
    #[error("shell transient run: {0}")]
    Transient(String),
    /// The eigen solver did not converge.
    #[error("natural modes: {0}")]
    Eigen(String),
    /// A failure of the sparse machinery shared with the axisymmetric solver (for instance a
    /// stiffness that is not positive definite: the model is not supported enough).
    #[error(transparent)]
    Struct(#[from] crate::error::StructError),
}

/// Result alias of the shell module.
pub type ShellResult<T> = std::result::Result<T, ShellError>;
