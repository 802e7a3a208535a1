//! The coupling protocol between the bubblefsi fluid process (the master, boundary elements)
//! and a structure process (finite elements or rigid bodies), and both ends of it.
//!
//! - [`Handshake`] and [`WettedSurface`]: what the structure announces once (protocol version,
//!   capabilities, geometry kind, symmetry planes, the wetted-surface mesh it owns), encoded
//!   with bincode in [`codec`] (the only place bincode is used).
//! - [`wire`]: the `#[repr(C)]` headers of every message, flags, status codes, type names,
//!   event ids and service names; per-step arrays travel as `[f64]` slices behind them.
//! - [`transport`]: the [`ClientTransport`] / [`ServerTransport`] traits, with two
//!   implementations: [`ipc`] (iceoryx2 shared memory, two processes) and [`local`] (the
//!   structure solver called in the same process, for tests and fluid-alone runs).
//! - [`Client`]: the fluid side (handshake, then [`Client::step`], then [`Client::shutdown`]).
//! - [`StructureSolver`] and [`serve`]: what someone who brings their own structure solver
//!   implements and calls.
//!
//! The complete wire specification, enough to write a structure process in another language,
//! is `docs/PROTOCOL.md`. Only this crate defines types that cross a process boundary.
//!
//! Units on the wire are SI (metres, pascals, seconds): the fluid converts from its
//! nondimensional variables at this boundary.

#![warn(missing_docs)]

pub mod client;
pub mod codec;
pub mod conformance;
pub mod error;
pub mod ipc;
pub mod local;
pub mod server;
pub mod solver;
pub mod testing;
pub mod transport;
pub mod wire;

pub use client::{Client, ClientExpectations, ReplyView, StepReply, StepRequest};
pub use error::ProtocolError;
pub use ipc::{IpcClientTransport, IpcConfig, IpcServerTransport};
pub use local::LocalTransport;
pub use server::{serve, serve_with, ServeSummary};
pub use solver::{Kinematics, SolverError, StepInput, StructureSolver};
pub use transport::{ClientTransport, ReplyHandler, RequestHandler, Responder, ServerTransport};
pub use wire::{LoadKind, StepFlags};

use serde::{Deserialize, Serialize};

/// Version of the wire protocol; a peer with another version is refused at the handshake.
///
/// It is carried in every header (`wire::*Header::protocol_version` or the handshake header),
/// so a peer speaking another version is recognised before any payload is decoded.
pub const PROTOCOL_VERSION: u32 = 1;

/// Capability announced by a structure that fills accelerations in every step reply.
pub const CAP_ACCELERATIONS: &str = "accelerations";
/// Capability announced by a structure that can write and restore checkpoints (implicit
/// coupling iterations).
pub const CAP_CHECKPOINT: &str = "checkpoint";
/// Capability announced by a structure that accepts traction vectors as well as pressures.
pub const CAP_TRACTIONS: &str = "tractions";
/// Capability announced by a structure that takes the liquid's added-mass operator into its
/// implicit solve ([`StepFlags::ADDED_MASS`]); it must provide accelerations as well.
pub const CAP_ADDED_MASS: &str = "added-mass";

/// Kind of wetted-surface geometry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum GeometryKind {
    /// Axisymmetric: nodes in the (r, z) meridian half plane, elements are segments.
    Axisymmetric,
    /// Three-dimensional: nodes in (x, y, z), elements are triangles and quadrilaterals.
    ThreeDimensional,
}

impl GeometryKind {
    /// Coordinates (and displacement / velocity components) per node: 2 or 3.
    pub fn dimension(self) -> usize {
        match self {
            GeometryKind::Axisymmetric => 2,
            GeometryKind::ThreeDimensional => 3,
        }
    }
}

/// A plane of symmetry of the structure and of the loads; the fluid mirrors across it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SymmetryPlane {
    /// The plane x = 0 (3D only).
    X,
    /// The plane y = 0 (3D only).
    Y,
    /// The plane z = 0 (3D, or the equatorial plane of an axisymmetric surface).
    Z,
}

/// The wetted surface of the structure, owned by the structure side and sent at the handshake.
///
/// Node `i` has coordinates `node_coordinates_m[d*i .. d*i + d]` with `d =
/// geometry.dimension()`; element arrays are flat lists of 0-based wetted-node indices.
/// The node order is the order of every per-step array (loads out, kinematics back).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WettedSurface {
    /// Axisymmetric or 3D.
    pub geometry: GeometryKind,
    /// Symmetry planes the fluid must mirror across (empty: none).
    pub symmetry_planes: Vec<SymmetryPlane>,
    /// Node coordinates, 2 per node (r, z) or 3 per node (x, y, z), in metres.
    pub node_coordinates_m: Vec<f64>,
    /// Axisymmetric meridian segments, 2 node indices each (empty in 3D).
    pub segments: Vec<u32>,
    /// Triangles, 3 node indices each, counter-clockwise seen from the liquid (3D only).
    pub triangles: Vec<u32>,
    /// Quadrilaterals, 4 node indices each, counter-clockwise seen from the liquid (3D only).
    pub quads: Vec<u32>,
    /// For each wetted node, the id of the structure node it is (the structure's own
    /// numbering; used in its output and error messages).
    pub structure_node: Vec<u64>,
}

impl WettedSurface {
    /// Number of wetted nodes.
    pub fn node_count(&self) -> usize {
        self.structure_node.len()
    }

    /// Checks the internal consistency of the mesh: coordinate count, element arity, node
    /// indices in range, elements of the right kind for the geometry, finite coordinates.
    pub fn validate(&self) -> Result<(), ProtocolError> {
        let bad = |m: String| Err(ProtocolError::InvalidMesh(m));
        let n = self.node_count();
        let d = self.geometry.dimension();
        if n == 0 {
            return bad("the wetted surface has no nodes".into());
        }
        if self.node_coordinates_m.len() != d * n {
            return bad(format!(
                "{} coordinates for {n} nodes of a {:?} surface (expected {})",
                self.node_coordinates_m.len(),
                self.geometry,
                d * n
            ));
        }
        if let Some(i) = self.node_coordinates_m.iter().position(|x| !x.is_finite()) {
            return bad(format!(
                "coordinate {} of node {} is not finite",
                i % d,
                i / d
            ));
        }
        for (name, list, arity) in [
            ("segments", &self.segments, 2usize),
            ("triangles", &self.triangles, 3),
            ("quads", &self.quads, 4),
        ] {
            if list.len() % arity != 0 {
                return bad(format!(
                    "{name} holds {} indices, not a multiple of {arity}",
                    list.len()
                ));
            }
            if let Some(k) = list.iter().position(|&j| j as usize >= n) {
                return bad(format!(
                    "{name}: element {} refers to node {} of {n}",
                    k / arity,
                    list[k]
                ));
            }
        }
        match self.geometry {
            GeometryKind::Axisymmetric => {
                if !self.triangles.is_empty() || !self.quads.is_empty() {
                    return bad("an axisymmetric surface has segments only".into());
                }
                if self.segments.is_empty() && n > 1 {
                    return bad("an axisymmetric surface of several nodes has no segments".into());
                }
                if self.symmetry_planes.iter().any(|p| *p != SymmetryPlane::Z) {
                    return bad("an axisymmetric surface can only be symmetric about z = 0".into());
                }
            }
            GeometryKind::ThreeDimensional => {
                if !self.segments.is_empty() {
                    return bad("a 3D surface has triangles and quads, not segments".into());
                }
                if self.triangles.is_empty() && self.quads.is_empty() {
                    return bad("a 3D surface has no triangles or quads".into());
                }
            }
        }
        Ok(())
    }
}

/// The structure side's description of itself, sent once at the handshake.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Handshake {
    /// The protocol version the structure speaks (also in the handshake header).
    pub protocol_version: u32,
    /// Capability flags ([`CAP_ACCELERATIONS`], [`CAP_CHECKPOINT`], [`CAP_TRACTIONS`], or
    /// others the peers agree on).
    pub capabilities: Vec<String>,
    /// The wetted-surface mesh.
    pub surface: WettedSurface,
}

impl Handshake {
    /// Whether the structure announced capability `cap`.
    pub fn has_capability(&self, cap: &str) -> bool {
        self.capabilities.iter().any(|c| c == cap)
    }
}
