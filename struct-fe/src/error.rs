//! Errors of the structure solver: every message names the element, group, node or value at
//! fault so that a user can find it in the mesh or the case file.

use thiserror::Error;

/// Everything that can go wrong while building or running a structural model.
#[derive(Debug, Error)]
pub enum StructError {
    /// An element whose corner Jacobians change sign (folded, bow-tie) or vanish.
    #[error("element {element} (mesh tag {tag}) is inverted or degenerate: Jacobian determinant {det_jacobian:.3e} m^2 at its corner {corner}")]
    InvertedElement {
        /// Element index.
        element: usize,
        /// The element's mesh tag.
        tag: usize,
        /// The corner (0 to 3) where the Jacobian fails.
        corner: usize,
        /// The Jacobian determinant there, m^2.
        det_jacobian: f64,
    },
    /// A node left of the symmetry axis.
    #[error(
        "node {node} (mesh tag {tag}) has r = {r_m:.6e} m < 0: axisymmetric meshes need x = r >= 0"
    )]
    NegativeRadius {
        /// Node index.
        node: usize,
        /// The node's mesh tag.
        tag: usize,
        /// Its radial coordinate, m.
        r_m: f64,
    },
    /// An element refers to a node index that does not exist.
    #[error("element {element} refers to node {node}, but the mesh has {node_count} nodes")]
    NodeOutOfRange {
        /// Element index.
        element: usize,
        /// The node index it names.
        node: usize,
        /// Nodes of the mesh.
        node_count: usize,
    },
    /// A node that belongs to no element (it would have no stiffness and no mass).
    #[error("node {node} (mesh tag {tag}) belongs to no element")]
    OrphanNode {
        /// Node index.
        node: usize,
        /// The node's mesh tag.
        tag: usize,
    },
    /// A named node or edge set that the model asks for is not in the mesh.
    #[error("the mesh has no group named \"{name}\" (groups present: {available})")]
    MissingGroup {
        /// The group asked for.
        name: String,
        /// The groups the mesh has, for the message.
        available: String,
    },
    /// An edge of a load or wetted group that is not a side of any element.
    #[error("edge ({a}, {b}) of group \"{group}\" is not a side of any element")]
    EdgeNotOnElement {
        /// The group.
        group: String,
        /// First node index of the edge.
        a: usize,
        /// Second node index of the edge.
        b: usize,
    },
    /// A material property out of range.
    #[error("material \"{material}\": {property} = {value:e} is not valid ({requirement})")]
    InvalidMaterial {
        /// The material's name.
        material: String,
        /// The property, as the file names it.
        property: &'static str,
        /// Its value, in the property's unit.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// An element refers to a material that was not defined.
    #[error("element {element} uses material {material}, but only {count} materials are defined")]
    MissingMaterial {
        /// Element index.
        element: usize,
        /// The material index it names.
        material: usize,
        /// Materials defined.
        count: usize,
    },
    /// A time-integration parameter out of its stable range.
    #[error("time integration: {0}")]
    InvalidScheme(String),
    /// A time step that is not a positive finite number.
    #[error("time step dt = {0:e} s is not a positive finite number")]
    InvalidTimeStep(f64),
    /// A pressure vector whose length does not match the wetted surface.
    #[error("{got} nodal pressures given, the wetted surface has {expected} nodes")]
    PressureLength {
        /// Wetted nodes.
        expected: usize,
        /// Pressures given.
        got: usize,
    },
    /// A non-finite nodal pressure.
    #[error("nodal pressure {index} is {value}: pressures must be finite")]
    NonFinitePressure {
        /// Wetted-node index.
        index: usize,
        /// The value given, Pa.
        value: f64,
    },
    /// A static load on a part that can translate freely along the axis.
    #[error("the model is unconstrained under static load: part {part} (containing node {node}) is free to translate along z and carries a net axial force {net_force_n:.6e} N; fix a z displacement on it")]
    UnconstrainedStatic {
        /// Index of the free part.
        part: usize,
        /// A node of the part.
        node: usize,
        /// Net axial force on the part, N.
        net_force_n: f64,
    },
    /// No free degrees of freedom are left.
    #[error("every degree of freedom is constrained: nothing to solve")]
    NoFreeDofs,
    /// The sparse or dense factorisation failed.
    #[error("factorisation of the {matrix} failed: {detail}")]
    Factorisation {
        /// Which matrix ("dense mass matrix", ...).
        matrix: &'static str,
        /// The factorisation's own message.
        detail: String,
    },
    /// A model too large for the dense eigen solver.
    #[error("modal analysis is dense: {dofs} free degrees of freedom exceed the limit of {limit}")]
    TooLargeForDenseModes {
        /// Free degrees of freedom of the model.
        dofs: usize,
        /// The solver's limit.
        limit: usize,
    },
    /// Invalid mesh generator parameters.
    #[error("mesh generator: {0}")]
    InvalidGenerator(String),
    /// A malformed Gmsh file: line number (1-based) and what was expected.
    #[error("{file}:{line}: {message}")]
    Gmsh {
        /// The file.
        file: String,
        /// Line number, from 1.
        line: usize,
        /// What was expected.
        message: String,
    },
    /// A malformed structure case file.
    #[error("case file: {0}")]
    Case(String),
    /// File input or output.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// Initial loads set after the run started.
    #[error("initial loads can only be set before the first step ({steps} steps done)")]
    InitialLoadsAfterStart {
        /// Steps already taken.
        steps: usize,
    },
    /// restore() without a checkpoint.
    #[error("restore() called without a prior checkpoint()")]
    NoCheckpoint,
    /// A body force that is not a finite acceleration.
    #[error("gravity: {0}")]
    InvalidGravity(String),
    /// A malformed added-mass operator (size, non-finite entries, a model without a wetted
    /// surface, an augmented mass that is not symmetric).
    #[error("added-mass operator: {0}")]
    AddedMass(String),
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, StructError>;
