//! The fixed-layout parts of the wire: `#[repr(C)]` headers that travel as iceoryx2 user
//! headers in front of `[u8]` (handshake) or `[f64]` (per-step) slices, their flags and status
//! codes, the type names other languages must declare, event ids and service names.
//!
//! Every header is little-endian (the native order of the machines we run on), has an explicit
//! `type_name` and a layout pinned by a test (`layout_is_pinned`); `docs/PROTOCOL.md` lists the
//! byte offsets.

use iceoryx2::prelude::*;

/// "BFSI" as a little-endian u32: the first field of every header.
pub const MAGIC: u32 = u32::from_le_bytes(*b"BFSI");

/// iceoryx2 type name of [`HandshakeHeader`].
pub const HANDSHAKE_HEADER_TYPE_NAME: &str = "bubblefsi::HandshakeHeader";
/// iceoryx2 type name of [`StepRequestHeader`].
pub const STEP_REQUEST_HEADER_TYPE_NAME: &str = "bubblefsi::StepRequestHeader";
/// iceoryx2 type name of [`StepReplyHeader`].
pub const STEP_REPLY_HEADER_TYPE_NAME: &str = "bubblefsi::StepReplyHeader";

/// Event id the fluid notifies on the fluid-to-structure event service after sending a
/// request (hello or step).
pub const EVENT_REQUEST_SENT: usize = 1;
/// Event id the structure notifies on the structure-to-fluid event service after sending a
/// response.
pub const EVENT_RESPONSE_SENT: usize = 2;
/// Event id both event services emit when a dead peer's notifier is cleaned up.
pub const EVENT_NOTIFIER_DEAD: usize = 3;
/// Largest event id of both event services.
pub const EVENT_ID_MAX: usize = 15;

/// Suffix of the handshake request-response service (`[u8]` both ways).
pub const SERVICE_HANDSHAKE: &str = "handshake";
/// Suffix of the per-step request-response service (`[f64]` both ways).
pub const SERVICE_STEP: &str = "step";
/// Suffix of the fluid-to-structure event service (the structure listens).
pub const SERVICE_WAKE_STRUCTURE: &str = "wake-structure";
/// Suffix of the structure-to-fluid event service (the fluid listens).
pub const SERVICE_WAKE_FLUID: &str = "wake-fluid";

/// The four iceoryx2 service names of a run whose base name is `base`
/// (`<base>/handshake`, `<base>/step`, `<base>/wake-structure`, `<base>/wake-fluid`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ServiceNames {
    /// Handshake request-response service.
    pub handshake: String,
    /// Per-step request-response service.
    pub step: String,
    /// Fluid-to-structure event service.
    pub wake_structure: String,
    /// Structure-to-fluid event service.
    pub wake_fluid: String,
}

impl ServiceNames {
    /// The service names under `base`.
    pub fn new(base: &str) -> Self {
        Self {
            handshake: format!("{base}/{SERVICE_HANDSHAKE}"),
            step: format!("{base}/{SERVICE_STEP}"),
            wake_structure: format!("{base}/{SERVICE_WAKE_STRUCTURE}"),
            wake_fluid: format!("{base}/{SERVICE_WAKE_FLUID}"),
        }
    }
}

/// Header of both handshake messages (16 bytes). The hello request (fluid to structure)
/// carries the fluid's version and no payload; the response carries the structure's version
/// and `len` bytes of the bincode-encoded [`crate::Handshake`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("bubblefsi::HandshakeHeader")]
#[repr(C)]
pub struct HandshakeHeader {
    /// [`MAGIC`].
    pub magic: u32,
    /// The sender's protocol version.
    pub protocol_version: u32,
    /// Payload length in bytes.
    pub len: u64,
}

/// Header of a step request (56 bytes), fluid to structure; the payload is `len` f64 loads,
/// `components` per wetted node in wetted-node order.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[type_name("bubblefsi::StepRequestHeader")]
#[repr(C)]
pub struct StepRequestHeader {
    /// [`MAGIC`].
    pub magic: u32,
    /// The fluid's protocol version.
    pub protocol_version: u32,
    /// Time-step (coupling window) index, from 0.
    pub step: u64,
    /// Time at the start of the step, seconds.
    pub time: f64,
    /// Step length, seconds.
    pub dt: f64,
    /// Coupling iteration within the step, from 0.
    pub iteration: u32,
    /// [`StepFlags`] bits.
    pub flags: u32,
    /// [`LoadKind`] code.
    pub load_kind: u32,
    /// Load values per node: 1 for pressures, the geometry's dimension for tractions; 0 for a
    /// shutdown.
    pub components: u32,
    /// Number of f64 in the payload (`nodes * components`; 0 for a shutdown).
    pub len: u64,
}

/// Header of a step reply (48 bytes), structure to fluid. With status [`STATUS_OK`] the
/// payload is `len` f64: displacements, then velocities, then (if `fields` has
/// [`FIELD_ACCELERATIONS`]) accelerations, each `nodes * components` values. With status
/// [`STATUS_ERROR`] the payload holds `message_len` bytes of UTF-8 text packed into
/// `len = ceil(message_len / 8)` f64 words.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("bubblefsi::StepReplyHeader")]
#[repr(C)]
pub struct StepReplyHeader {
    /// [`MAGIC`].
    pub magic: u32,
    /// [`STATUS_OK`], [`STATUS_ERROR`] or [`STATUS_SHUTDOWN_ACK`].
    pub status: u32,
    /// The step of the request answered.
    pub step: u64,
    /// The iteration of the request answered.
    pub iteration: u32,
    /// Bits [`FIELD_DISPLACEMENTS`], [`FIELD_VELOCITIES`], [`FIELD_ACCELERATIONS`],
    /// [`FIELD_SOLVE_TIME`].
    pub fields: u32,
    /// Values per node of each field (the geometry's dimension).
    pub components: u32,
    /// The structure's protocol version.
    pub protocol_version: u32,
    /// Number of f64 in the payload.
    pub len: u64,
    /// Bytes of the error message (status [`STATUS_ERROR`]), else 0.
    pub message_len: u64,
}

/// The step was advanced; kinematics follow.
pub const STATUS_OK: u32 = 0;
/// The structure could not answer; an error message follows.
pub const STATUS_ERROR: u32 = 1;
/// The structure acknowledges a shutdown request and stops serving.
pub const STATUS_SHUTDOWN_ACK: u32 = 2;

/// Reply field bit: displacements (always set with [`STATUS_OK`]).
pub const FIELD_DISPLACEMENTS: u32 = 1;
/// Reply field bit: velocities (always set with [`STATUS_OK`]).
pub const FIELD_VELOCITIES: u32 = 2;
/// Reply field bit: accelerations (set when the structure has them).
pub const FIELD_ACCELERATIONS: u32 = 4;
/// Reply field bit: one value after the kinematic fields, the structure's own wall time for
/// this request (its solve, without the transport), s. Optional: a structure that does not
/// set it is fine; the fluid then cannot split a round trip into solve and exchange.
pub const FIELD_SOLVE_TIME: u32 = 8;

/// What the load values of a step request are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LoadKind {
    /// One pressure per node, Pa, positive in compression: the force per unit area on the
    /// structure is `-p n`, `n` the unit normal pointing out of the structure into the liquid.
    Pressure,
    /// One traction vector per node (2 or 3 components), Pa, the force per unit area on the
    /// structure.
    Traction,
}

impl LoadKind {
    /// Wire code (0 pressure, 1 traction).
    pub fn code(self) -> u32 {
        match self {
            LoadKind::Pressure => 0,
            LoadKind::Traction => 1,
        }
    }

    /// From a wire code.
    pub fn from_code(code: u32) -> Option<Self> {
        match code {
            0 => Some(LoadKind::Pressure),
            1 => Some(LoadKind::Traction),
            _ => None,
        }
    }

    /// Values per node for a surface of dimension `dimension`.
    pub fn components(self, dimension: usize) -> usize {
        match self {
            LoadKind::Pressure => 1,
            LoadKind::Traction => dimension,
        }
    }
}

/// The flags of a step request (bit set).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct StepFlags(pub u32);

impl StepFlags {
    /// No flag: advance from the current state (explicit coupling, or a later iteration that
    /// does not roll back).
    pub const NONE: StepFlags = StepFlags(0);
    /// Save the current state before advancing (first iteration of an implicit window).
    pub const WRITE_CHECKPOINT: StepFlags = StepFlags(1);
    /// Restore the last saved state before advancing (a repeated iteration of the window).
    pub const RESTORE_CHECKPOINT: StepFlags = StepFlags(2);
    /// The previous request's result was accepted as converged: the structure may commit it
    /// (write output). Applied before the checkpoint flags.
    pub const CONVERGED: StepFlags = StepFlags(4);
    /// Stop: do not advance, acknowledge and end the session.
    pub const SHUTDOWN: StepFlags = StepFlags(8);
    /// The loads are those acting at `time` on the initial state: the structure sets its load
    /// state (e.g. a consistent initial acceleration) and replies with its current kinematics
    /// without advancing (`dt` must be > 0 as always and is ignored). Sent at most once, alone,
    /// as the first step request (step 0, iteration 0), before the first advance; it takes no
    /// part in the step / iteration ordering (the first advance is step 0, iteration 0 again).
    pub const INITIAL_LOADS: StepFlags = StepFlags(16);
    /// The payload carries, after the `n c` load values, the liquid's added-mass operator `S`
    /// on the wetted surface: `n c` rows by `n d` columns, row-major (`d` = the geometry's
    /// dimension), so that the loads at the end of the step are `loads - S a` with `a` the
    /// structure's end-of-step accelerations of the wetted nodes (node-major, m/s^2) and `S`
    /// in Pa per m/s^2. Only for a structure that declared [`crate::CAP_ADDED_MASS`]; may be
    /// combined with the checkpoint flags and with [`StepFlags::INITIAL_LOADS`].
    pub const ADDED_MASS: StepFlags = StepFlags(32);
    /// Every defined bit.
    pub const ALL: StepFlags = StepFlags(63);

    /// Whether every bit of `other` is set.
    pub fn contains(self, other: StepFlags) -> bool {
        self.0 & other.0 == other.0
    }
}

impl std::ops::BitOr for StepFlags {
    type Output = StepFlags;
    fn bitor(self, rhs: StepFlags) -> StepFlags {
        StepFlags(self.0 | rhs.0)
    }
}

/// Packs UTF-8 text into f64 words (little-endian, zero padded) for an error reply.
pub fn pack_message(message: &str, out: &mut [f64]) {
    let bytes = message.as_bytes();
    for (k, word) in out.iter_mut().enumerate() {
        let mut b = [0u8; 8];
        let lo = (8 * k).min(bytes.len());
        let hi = (8 * k + 8).min(bytes.len());
        b[..hi - lo].copy_from_slice(&bytes[lo..hi]);
        *word = f64::from_le_bytes(b);
    }
}

/// Number of f64 words that carry `message_len` bytes.
pub fn message_words(message_len: usize) -> usize {
    message_len.div_ceil(8)
}

/// Unpacks `message_len` bytes of text from f64 words (invalid UTF-8 is replaced).
pub fn unpack_message(words: &[f64], message_len: usize) -> String {
    let mut bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    bytes.truncate(message_len);
    String::from_utf8_lossy(&bytes).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{align_of, offset_of, size_of};

    #[test]
    fn layout_is_pinned() {
        assert_eq!(size_of::<HandshakeHeader>(), 16);
        assert_eq!(align_of::<HandshakeHeader>(), 8);
        assert_eq!(offset_of!(HandshakeHeader, protocol_version), 4);
        assert_eq!(offset_of!(HandshakeHeader, len), 8);

        assert_eq!(size_of::<StepRequestHeader>(), 56);
        assert_eq!(align_of::<StepRequestHeader>(), 8);
        assert_eq!(offset_of!(StepRequestHeader, protocol_version), 4);
        assert_eq!(offset_of!(StepRequestHeader, step), 8);
        assert_eq!(offset_of!(StepRequestHeader, time), 16);
        assert_eq!(offset_of!(StepRequestHeader, dt), 24);
        assert_eq!(offset_of!(StepRequestHeader, iteration), 32);
        assert_eq!(offset_of!(StepRequestHeader, flags), 36);
        assert_eq!(offset_of!(StepRequestHeader, load_kind), 40);
        assert_eq!(offset_of!(StepRequestHeader, components), 44);
        assert_eq!(offset_of!(StepRequestHeader, len), 48);

        assert_eq!(size_of::<StepReplyHeader>(), 48);
        assert_eq!(align_of::<StepReplyHeader>(), 8);
        assert_eq!(offset_of!(StepReplyHeader, status), 4);
        assert_eq!(offset_of!(StepReplyHeader, step), 8);
        assert_eq!(offset_of!(StepReplyHeader, iteration), 16);
        assert_eq!(offset_of!(StepReplyHeader, fields), 20);
        assert_eq!(offset_of!(StepReplyHeader, components), 24);
        assert_eq!(offset_of!(StepReplyHeader, protocol_version), 28);
        assert_eq!(offset_of!(StepReplyHeader, len), 32);
        assert_eq!(offset_of!(StepReplyHeader, message_len), 40);

        assert_eq!(MAGIC, 0x4953_4642);
    }

    #[test]
    fn type_names_are_explicit() {
        unsafe {
            assert_eq!(HandshakeHeader::type_name(), HANDSHAKE_HEADER_TYPE_NAME);
            assert_eq!(
                StepRequestHeader::type_name(),
                STEP_REQUEST_HEADER_TYPE_NAME
            );
            assert_eq!(StepReplyHeader::type_name(), STEP_REPLY_HEADER_TYPE_NAME);
        }
    }

    #[test]
    fn messages_round_trip_through_words() {
        for text in ["", "a", "exactly8", "the structure solver diverged: ü"] {
            let mut w = vec![0.0; message_words(text.len())];
            pack_message(text, &mut w);
            assert_eq!(unpack_message(&w, text.len()), text);
        }
    }
}
