//! The structure's end: [`serve`] runs a [`StructureSolver`] behind the iceoryx2 transport
//! until the fluid shuts the session down; [`serve_with`] does the same over any
//! [`ServerTransport`].

use crate::error::ProtocolError;
use crate::ipc::{IpcConfig, IpcServerTransport};
use crate::solver::{Control, ServerCore, StructureSolver};
use crate::transport::ServerTransport;

/// How a served session ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ServeSummary {
    /// Step requests answered with kinematics.
    pub steps: u64,
}

/// Serves `solver` over iceoryx2 with the run's `config` (domain prefix, service base name,
/// timeouts) until the fluid sends a shutdown; the run's shared memory is cleaned up on
/// return, whatever the outcome.
///
/// Returns an error naming the cause when the fluid speaks another protocol version, dies,
/// leaves without a shutdown, or stays silent beyond `config.idle_timeout`.
pub fn serve<S: StructureSolver>(
    config: &IpcConfig,
    solver: S,
) -> Result<ServeSummary, ProtocolError> {
    let mut transport = IpcServerTransport::create(config)?;
    serve_with(&mut transport, solver)
}

/// Serves `solver` over `transport` until the fluid sends a shutdown.
pub fn serve_with<T: ServerTransport, S: StructureSolver>(
    transport: &mut T,
    solver: S,
) -> Result<ServeSummary, ProtocolError> {
    let mut core = ServerCore::new(solver)?;
    let mut hello = None;
    transport.handshake(&mut |h| {
        hello = Some(*h);
        core.answer_hello(h)
    })?;
    if let Some(h) = hello {
        // The handshake went out whatever the version, so that the fluid can report both;
        // a structure refusing the fluid stops here.
        if let Err(e) = core.check_hello(&h, &transport.peer()) {
            transport.linger(std::time::Duration::from_secs(2))?;
            return Err(e);
        }
    }
    loop {
        let mut control = Control::Continue;
        transport.serve_step(&mut |h, loads, out| {
            control = core.handle_step(h, loads, out)?;
            Ok(())
        })?;
        if control == Control::Shutdown {
            return Ok(ServeSummary {
                steps: core.steps_served(),
            });
        }
    }
}
