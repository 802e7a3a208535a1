//! The transport traits: how the fluid's [`crate::Client`] and the structure's
//! [`crate::serve_with`] move headers and slices, independently of the medium.
//!
//! Both implementations ([`crate::ipc`], [`crate::local`]) carry exactly the messages of
//! `docs/PROTOCOL.md`: a hello / handshake pair, then step requests each answered by one
//! reply. Payload slices are lent to closures so that the iceoryx2 implementation can read
//! and write shared memory in place.

use crate::error::ProtocolError;
use crate::wire::{HandshakeHeader, StepReplyHeader, StepRequestHeader};

/// What the client transport calls with the reply header and payload.
pub type ReplyHandler<'a> = dyn FnMut(&StepReplyHeader, &[f64]) -> Result<(), ProtocolError> + 'a;

/// What the server transport calls with a request header, its loads and a responder.
pub type RequestHandler<'a> =
    dyn FnMut(&StepRequestHeader, &[f64], &mut dyn Responder) -> Result<(), ProtocolError> + 'a;

/// The fluid's end of a transport.
pub trait ClientTransport {
    /// Sends the hello (`hello.len == 0`, no payload) and returns the structure's handshake
    /// header and payload bytes (the bincode-encoded [`crate::Handshake`]).
    fn handshake(
        &mut self,
        hello: &HandshakeHeader,
    ) -> Result<(HandshakeHeader, Vec<u8>), ProtocolError>;

    /// Sends one step request with its loads and hands the reply header and payload to
    /// `on_reply` (the payload may live in shared memory only for the duration of the call).
    fn exchange(
        &mut self,
        header: &StepRequestHeader,
        loads: &[f64],
        on_reply: &mut ReplyHandler<'_>,
    ) -> Result<(), ProtocolError>;

    /// A description of the peer for error messages ("structure node 'x' (pid 7, exe y)").
    fn peer(&self) -> String;
}

/// Writes one reply into a buffer lent by the transport.
pub trait Responder {
    /// Lends a buffer of `len` values to `fill`, then sends it behind `header` (whose `len`
    /// must equal `len`). `fill` must write every value; if it returns `false` the buffer is
    /// discarded unsent (and another reply may follow). Returns whether it was sent.
    fn reply(
        &mut self,
        header: &StepReplyHeader,
        len: usize,
        fill: &mut dyn FnMut(&mut [f64]) -> bool,
    ) -> Result<bool, ProtocolError>;
}

/// The structure's end of a transport.
pub trait ServerTransport {
    /// Waits for the fluid's hello and answers it with the header and bytes `respond` makes.
    fn handshake(
        &mut self,
        respond: &mut dyn FnMut(&HandshakeHeader) -> (HandshakeHeader, Vec<u8>),
    ) -> Result<(), ProtocolError>;

    /// Waits for the next step request and lets `handle` answer it through the responder.
    fn serve_step(&mut self, handle: &mut RequestHandler<'_>) -> Result<(), ProtocolError>;

    /// After refusing the fluid at the handshake: keeps the session open until the fluid has
    /// read the handshake and sent its next request (answered with a shutdown
    /// acknowledgement), or left, or `max` passed, so that dropping the transport does not
    /// take the handshake away unread. Default: returns at once.
    fn linger(&mut self, max: std::time::Duration) -> Result<(), ProtocolError> {
        let _ = max;
        Ok(())
    }

    /// A description of the peer for error messages.
    fn peer(&self) -> String;
}
