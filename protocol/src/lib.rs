//! Wire types shared by the bubblefsi fluid process (the master) and structure processes.
//!
//! This crate starts small: the protocol version, the handshake message and its codec. The
//! per-step exchange over iceoryx2 shared memory (pressures out, displacements and velocities
//! back, as `[f64]` slices with `#[repr(C)]` headers) is specified in `docs/PROTOCOL.md` when
//! it lands. Only this crate defines types that cross a process boundary.

pub mod codec;

use serde::{Deserialize, Serialize};

/// Version of the wire protocol; a peer with another version is refused at the handshake.
pub const PROTOCOL_VERSION: u32 = 1;

/// Kind of wetted-surface geometry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum GeometryKind {
    /// Meridian segments in the (r, z) half plane.
    Axisymmetric,
    /// Triangles and quadrilaterals in 3D.
    ThreeDimensional,
}

/// The structure side's description of its wetted surface, sent once at the handshake.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Handshake {
    pub protocol_version: u32,
    pub geometry: GeometryKind,
    /// Node coordinates, 2 per node (r, z) or 3 per node (x, y, z), in metres.
    pub node_coordinates_m: Vec<f64>,
    /// Which structure node each wetted node is.
    pub structure_node: Vec<u64>,
    /// Capability flags (for instance "added-mass").
    pub capabilities: Vec<String>,
}
