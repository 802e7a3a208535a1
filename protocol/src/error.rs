//! The one error type of both ends of the protocol.

use std::time::Duration;

use crate::codec::CodecError;

/// Everything that can go wrong on either end of the coupling; each message names the cause
/// and, where there is one, the peer.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ProtocolError {
    /// The peer speaks another protocol version.
    #[error("{peer} speaks protocol version {theirs}, this build speaks version {ours}: rebuild both sides from the same release")]
    VersionMismatch {
        /// Our version.
        ours: u32,
        /// The peer's version.
        theirs: u32,
        /// The peer, as described by its node.
        peer: String,
    },
    /// The structure's wetted surface does not have the number of nodes the fluid expects.
    #[error("{peer} sent a wetted surface of {got} nodes, the fluid expects {expected}")]
    MeshSize {
        /// Nodes the fluid expects.
        expected: usize,
        /// Nodes the structure sent.
        got: usize,
        /// The peer.
        peer: String,
    },
    /// The structure's wetted surface has another geometry kind than the fluid expects.
    #[error("{peer} sent a {got:?} wetted surface, the fluid expects {expected:?}")]
    GeometryMismatch {
        /// Expected kind.
        expected: crate::GeometryKind,
        /// Received kind.
        got: crate::GeometryKind,
        /// The peer.
        peer: String,
    },
    /// The wetted surface is internally inconsistent.
    #[error("invalid wetted surface: {0}")]
    InvalidMesh(String),
    /// The handshake bytes could not be decoded.
    #[error("handshake from {peer}: {source}")]
    Codec {
        /// The decoding failure.
        #[source]
        source: CodecError,
        /// The peer.
        peer: String,
    },
    /// The peer's process died (its iceoryx2 node is dead); its resources were cleaned up.
    #[error("{peer} died (its node is dead){during}; its shared-memory resources were cleaned up")]
    PeerDied {
        /// The peer.
        peer: String,
        /// What we were doing (" while waiting for the reply to step 3 iteration 0").
        during: String,
    },
    /// The peer left without a shutdown (its node or ports are gone).
    #[error("{peer} left without a shutdown{during}")]
    PeerGone {
        /// The peer.
        peer: String,
        /// What we were doing.
        during: String,
    },
    /// The peer is alive but did not answer within the step timeout.
    #[error("{peer} is alive but did not answer step {step} iteration {iteration} within {timeout:?} (step timeout)")]
    StepTimeout {
        /// The peer.
        peer: String,
        /// Step of the unanswered request.
        step: u64,
        /// Iteration of the unanswered request.
        iteration: u32,
        /// The timeout.
        timeout: Duration,
    },
    /// No peer showed up, or the handshake was not answered, in time.
    #[error("{what} within {timeout:?}")]
    ConnectTimeout {
        /// What did not happen ("no structure server appeared on service 'x'").
        what: String,
        /// The timeout.
        timeout: Duration,
    },
    /// The fluid (master) sent nothing within the structure's idle timeout.
    #[error("{peer} sent no request within {timeout:?} (idle timeout)")]
    IdleTimeout {
        /// The peer.
        peer: String,
        /// The timeout.
        timeout: Duration,
    },
    /// The structure answered a step with an error reply.
    #[error("{peer} failed step {step} iteration {iteration}: {message}")]
    PeerError {
        /// The peer.
        peer: String,
        /// Step.
        step: u64,
        /// Iteration.
        iteration: u32,
        /// The structure's message.
        message: String,
    },
    /// The structure's reply holds a NaN or an infinity.
    #[error("{peer} replied to step {step} iteration {iteration} with a non-finite {field} ({value}) at wetted node {node}, component {component}")]
    NonFiniteReply {
        /// The peer.
        peer: String,
        /// Step.
        step: u64,
        /// Iteration.
        iteration: u32,
        /// "displacement", "velocity" or "acceleration".
        field: &'static str,
        /// The first offending wetted node (0-based, the handshake's order).
        node: usize,
        /// Its component (0-based: r, z axisymmetric; x, y, z in 3D).
        component: usize,
        /// The value.
        value: f64,
    },
    /// A message broke the protocol (bad magic, lengths, flags, order).
    #[error("protocol violation: {0}")]
    Malformed(String),
    /// The structure solver failed (server side).
    #[error("structure solver failed at step {step} iteration {iteration}: {message}")]
    Solver {
        /// Step.
        step: u64,
        /// Iteration.
        iteration: u32,
        /// The solver's error.
        message: String,
    },
    /// A SIGINT / SIGTERM ended the wait (`IpcConfig::interrupt`).
    #[error("interrupted (SIGINT or SIGTERM){during}")]
    Interrupted {
        /// What we were waiting for (" while waiting for the reply of ... to step 3 ...").
        during: String,
    },
    /// The session was already shut down.
    #[error("the coupling session is shut down")]
    ShutDown,
    /// An iceoryx2 call failed.
    #[error("iceoryx2: cannot {what}: {detail}")]
    Ipc {
        /// What we tried ("create the node", "open service 'x'").
        what: String,
        /// iceoryx2's error.
        detail: String,
    },
}

impl ProtocolError {
    /// Shorthand for an [`ProtocolError::Ipc`] from any debuggable iceoryx2 error.
    pub(crate) fn ipc(what: impl Into<String>, e: impl std::fmt::Debug) -> Self {
        ProtocolError::Ipc {
            what: what.into(),
            detail: format!("{e:?}"),
        }
    }
}
