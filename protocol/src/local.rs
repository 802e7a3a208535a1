//! The in-process transport: the structure solver runs in the fluid's process and is called
//! directly, through the same [`ServerCore`] message handling as a served solver (same
//! validation, flags, error replies and shutdown). For tests and fluid-alone runs.

use crate::error::ProtocolError;
use crate::solver::{Control, ServerCore, StructureSolver};
use crate::transport::{ClientTransport, ReplyHandler, Responder};
use crate::wire::{HandshakeHeader, StepReplyHeader, StepRequestHeader};

/// A [`ClientTransport`] that owns the structure solver.
pub struct LocalTransport<S> {
    core: ServerCore<S>,
    buffer: Vec<f64>,
    shut_down: bool,
}

impl<S: StructureSolver> LocalTransport<S> {
    /// Wraps a solver (asks it for its wetted surface and checks it).
    pub fn new(solver: S) -> Result<Self, ProtocolError> {
        Ok(Self {
            core: ServerCore::new(solver)?,
            buffer: Vec::new(),
            shut_down: false,
        })
    }

    /// The solver.
    pub fn solver(&self) -> &S {
        self.core.solver()
    }

    /// Gives the solver back.
    pub fn into_solver(self) -> S {
        self.core.into_solver()
    }
}

struct BufferResponder<'a> {
    buffer: &'a mut Vec<f64>,
    header: Option<StepReplyHeader>,
}

impl Responder for BufferResponder<'_> {
    fn reply(
        &mut self,
        header: &StepReplyHeader,
        len: usize,
        fill: &mut dyn FnMut(&mut [f64]) -> bool,
    ) -> Result<bool, ProtocolError> {
        if self.header.is_some() {
            return Err(ProtocolError::Malformed(
                "a second reply to one request".into(),
            ));
        }
        // Reused between steps like an iceoryx2 chunk: only grows, keeps old values.
        if self.buffer.len() < len {
            self.buffer.resize(len, 0.0);
        }
        if !fill(&mut self.buffer[..len]) {
            return Ok(false);
        }
        let mut h = *header;
        h.len = len as u64;
        self.header = Some(h);
        Ok(true)
    }
}

impl<S: StructureSolver> ClientTransport for LocalTransport<S> {
    fn handshake(
        &mut self,
        hello: &HandshakeHeader,
    ) -> Result<(HandshakeHeader, Vec<u8>), ProtocolError> {
        Ok(self.core.answer_hello(hello))
    }

    fn exchange(
        &mut self,
        header: &StepRequestHeader,
        loads: &[f64],
        on_reply: &mut ReplyHandler<'_>,
    ) -> Result<(), ProtocolError> {
        if self.shut_down {
            return Err(ProtocolError::ShutDown);
        }
        let mut responder = BufferResponder {
            buffer: &mut self.buffer,
            header: None,
        };
        let control = self.core.handle_step(header, loads, &mut responder)?;
        let h = responder.header.ok_or_else(|| {
            ProtocolError::Malformed("the in-process structure sent no reply".into())
        })?;
        if control == Control::Shutdown {
            self.shut_down = true;
        }
        on_reply(&h, &self.buffer[..h.len as usize])
    }

    fn peer(&self) -> String {
        "in-process structure solver".to_string()
    }
}
