//! What a structure solver implements, and the server-side message handling shared by every
//! transport ([`ServerCore`]): version check, request validation, checkpoint flags, error
//! replies.

use crate::error::ProtocolError;
use crate::transport::Responder;
use crate::wire::{self, HandshakeHeader, LoadKind, StepFlags, StepReplyHeader, StepRequestHeader};
use crate::{codec, Handshake, WettedSurface, CAP_ACCELERATIONS, CAP_ADDED_MASS, PROTOCOL_VERSION};

/// Error a solver returns; its text travels to the fluid in an error reply.
pub type SolverError = Box<dyn std::error::Error + Send + Sync>;

/// The inputs of one advance.
#[derive(Clone, Copy, Debug)]
pub struct StepInput<'a> {
    /// Time-step (coupling window) index.
    pub step: u64,
    /// Time at the start of the step, s.
    pub time: f64,
    /// Step length, s.
    pub dt: f64,
    /// Coupling iteration within the step.
    pub iteration: u32,
    /// The request's flags (checkpoint flags are already applied when `advance` runs;
    /// [`StepFlags::INITIAL_LOADS`] is set when [`StructureSolver::initial_loads`] runs).
    pub flags: StepFlags,
    /// Pressures or tractions.
    pub load_kind: LoadKind,
    /// `components` values per wetted node, in wetted-node order, Pa.
    pub loads: &'a [f64],
    /// Values per node in `loads`.
    pub components: usize,
    /// With [`StepFlags::ADDED_MASS`]: the added-mass operator `S` (`n components` rows by
    /// `n dimension` columns, row-major, Pa per m/s^2): the loads at the end of the step are
    /// `loads - S a` with `a` the end-of-step accelerations of the wetted nodes.
    pub added_mass: Option<&'a [f64]>,
}

/// Where a solver writes its kinematics at the end of the step: `dimension` values per wetted
/// node, in wetted-node order (SI). Every value must be written; the buffers may hold the
/// previous step's values.
#[derive(Debug)]
pub struct Kinematics<'a> {
    /// Displacements from the reference configuration, m.
    pub displacements: &'a mut [f64],
    /// Velocities, m/s.
    pub velocities: &'a mut [f64],
    /// Accelerations, m/s^2, if the solver provides them.
    pub accelerations: Option<&'a mut [f64]>,
}

/// A structure solver that serves the fluid: implement this and call [`crate::serve`].
pub trait StructureSolver {
    /// The wetted surface (mesh, node mapping); asked once, before the handshake.
    fn wetted_surface(&self) -> WettedSurface;

    /// Whether every reply carries accelerations (announced as [`CAP_ACCELERATIONS`]).
    fn provides_accelerations(&self) -> bool {
        false
    }

    /// Extra capability flags for the handshake ([`crate::CAP_CHECKPOINT`],
    /// [`crate::CAP_TRACTIONS`], ...).
    fn capabilities(&self) -> Vec<String> {
        Vec::new()
    }

    /// Advances the structure by `input.dt` under `input.loads` from its current state and
    /// writes the state at the end of the step.
    fn advance(
        &mut self,
        input: &StepInput<'_>,
        out: &mut Kinematics<'_>,
    ) -> Result<(), SolverError>;

    /// A request with [`StepFlags::INITIAL_LOADS`]: `input.loads` act at `input.time` on the
    /// initial state. Set the load state (for instance the consistent initial acceleration
    /// `M a0 = f(t0) - C v0 - K u0`, or the loads the first trapezoidal step starts from) and
    /// write the current kinematics, without advancing (`input.dt` is ignored). Called at most
    /// once, before the first [`advance`](Self::advance) (again only if an earlier call
    /// failed).
    ///
    /// Required (no default): a solver whose first step uses the loads at its start must take
    /// them from here, and one that has no use for them still has to report its initial state.
    fn initial_loads(
        &mut self,
        input: &StepInput<'_>,
        out: &mut Kinematics<'_>,
    ) -> Result<(), SolverError>;

    /// Saves the current state (the start of a coupling window).
    fn checkpoint(&mut self) -> Result<(), SolverError>;

    /// Returns to the last saved state (to repeat the window with new loads).
    fn restore(&mut self) -> Result<(), SolverError>;

    /// The previous result (step `step`) was accepted; commit it (write output). Default:
    /// nothing.
    fn converged(&mut self, step: u64) -> Result<(), SolverError> {
        let _ = step;
        Ok(())
    }
}

/// What the server loop does after a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    /// Wait for the next request.
    Continue,
    /// The fluid asked to shut down; the acknowledgement was sent.
    Shutdown,
}

/// Why a step request is refused (the text of the error reply).
#[derive(Debug, thiserror::Error)]
enum InvalidRequest {
    #[error("bad magic {0:#x}")]
    Magic(u32),
    #[error("request of protocol version {0}, the structure speaks {PROTOCOL_VERSION}")]
    Version(u32),
    #[error("unknown flag bits {0:#x}")]
    UnknownFlags(u32),
    #[error("header announces {announced} values but the payload holds {held}")]
    PayloadLength { announced: u64, held: usize },
    #[error("unknown load kind {0}")]
    LoadKind(u32),
    #[error("{kind:?} loads have {expected} components per node here, the request says {got}")]
    Components {
        kind: LoadKind,
        expected: usize,
        got: u32,
    },
    #[error("an added-mass operator was sent, but this structure did not declare the '{CAP_ADDED_MASS}' and '{CAP_ACCELERATIONS}' capabilities")]
    AddedMassNotDeclared,
    #[error("{got} values for {nodes} wetted nodes x {components} load components and the {} x {} added-mass operator (expected {expected})", .nodes * .components, .nodes * .dimension)]
    AddedMassLength {
        got: usize,
        nodes: usize,
        components: usize,
        dimension: usize,
        expected: usize,
    },
    #[error("{got} load values for {nodes} wetted nodes x {components} components (expected {expected})")]
    LoadLength {
        got: usize,
        nodes: usize,
        components: usize,
        expected: usize,
    },
    /// Step length, s.
    #[error("dt = {0} is not a positive finite time")]
    TimeStep(f64),
    #[error("initial-loads can be combined only with added-mass (flags {0:#x})")]
    InitialLoadsFlags(u32),
    #[error(
        "initial-loads must be sent as step 0 iteration 0, not step {step} iteration {iteration}"
    )]
    InitialLoadsStep { step: u64, iteration: u32 },
    #[error("initial-loads after the first advance (step {step} iteration {iteration})")]
    InitialLoadsAfterAdvance { step: u64, iteration: u32 },
    #[error("initial-loads sent twice")]
    InitialLoadsTwice,
    #[error("restore-checkpoint requested but no checkpoint was written")]
    NoCheckpoint,
    #[error("step {step} iteration {iteration} does not follow step {last_step} iteration {last_iteration}")]
    OutOfOrder {
        step: u64,
        iteration: u32,
        last_step: u64,
        last_iteration: u32,
    },
}

/// The server-side protocol logic around a [`StructureSolver`], independent of the transport.
pub struct ServerCore<S> {
    solver: S,
    surface: WettedSurface,
    accelerations: bool,
    capabilities: Vec<String>,
    have_checkpoint: bool,
    last_converged: Option<u64>,
    steps_served: u64,
    last: Option<(u64, u32)>,
    initial_loads_done: bool,
}

impl<S: StructureSolver> ServerCore<S> {
    /// Asks the solver for its surface and checks it.
    pub fn new(solver: S) -> Result<Self, ProtocolError> {
        let surface = solver.wetted_surface();
        surface.validate()?;
        let accelerations = solver.provides_accelerations();
        let mut capabilities = solver.capabilities();
        if accelerations && !capabilities.iter().any(|c| c == CAP_ACCELERATIONS) {
            capabilities.push(CAP_ACCELERATIONS.to_string());
        }
        Ok(Self {
            solver,
            surface,
            accelerations,
            capabilities,
            have_checkpoint: false,
            last_converged: None,
            steps_served: 0,
            last: None,
            initial_loads_done: false,
        })
    }

    /// The solver.
    pub fn solver(&self) -> &S {
        &self.solver
    }

    /// Gives the solver back.
    pub fn into_solver(self) -> S {
        self.solver
    }

    /// Number of advances answered with kinematics (an [`StepFlags::INITIAL_LOADS`] request
    /// is not an advance and is not counted).
    pub fn steps_served(&self) -> u64 {
        self.steps_served
    }

    /// The handshake this server sends.
    pub fn handshake_message(&self) -> Handshake {
        Handshake {
            protocol_version: PROTOCOL_VERSION,
            capabilities: self.capabilities.clone(),
            surface: self.surface.clone(),
        }
    }

    /// Answers a hello: the handshake header and encoded bytes (sent whatever the fluid's
    /// version, so that the fluid can report a mismatch with both versions).
    pub fn answer_hello(&self, _hello: &HandshakeHeader) -> (HandshakeHeader, Vec<u8>) {
        let bytes = codec::encode_handshake(&self.handshake_message())
            .expect("encoding a handshake into memory cannot fail");
        (
            HandshakeHeader {
                magic: wire::MAGIC,
                protocol_version: PROTOCOL_VERSION,
                len: bytes.len() as u64,
            },
            bytes,
        )
    }

    /// Checks the fluid's hello; an error means the server must stop after answering.
    pub fn check_hello(&self, hello: &HandshakeHeader, peer: &str) -> Result<(), ProtocolError> {
        if hello.magic != wire::MAGIC {
            return Err(ProtocolError::Malformed(format!(
                "hello from {peer} has magic {:#x}, not {:#x}",
                hello.magic,
                wire::MAGIC
            )));
        }
        if hello.protocol_version != PROTOCOL_VERSION {
            return Err(ProtocolError::VersionMismatch {
                ours: PROTOCOL_VERSION,
                theirs: hello.protocol_version,
                peer: peer.to_string(),
            });
        }
        Ok(())
    }

    fn reply_header(&self, h: &StepRequestHeader, status: u32) -> StepReplyHeader {
        StepReplyHeader {
            magic: wire::MAGIC,
            status,
            step: h.step,
            iteration: h.iteration,
            fields: 0,
            components: self.surface.geometry.dimension() as u32,
            protocol_version: PROTOCOL_VERSION,
            len: 0,
            message_len: 0,
        }
    }

    fn send_error(
        &self,
        h: &StepRequestHeader,
        message: &str,
        out: &mut dyn Responder,
    ) -> Result<(), ProtocolError> {
        let mut rh = self.reply_header(h, wire::STATUS_ERROR);
        rh.message_len = message.len() as u64;
        let words = wire::message_words(message.len());
        rh.len = words as u64;
        out.reply(&rh, words, &mut |buf| {
            wire::pack_message(message, buf);
            true
        })?;
        Ok(())
    }

    /// Checks a request against the handshake; an error becomes an error reply.
    fn check_request(
        &self,
        h: &StepRequestHeader,
        loads: &[f64],
    ) -> Result<LoadKind, InvalidRequest> {
        if h.magic != wire::MAGIC {
            return Err(InvalidRequest::Magic(h.magic));
        }
        if h.protocol_version != PROTOCOL_VERSION {
            return Err(InvalidRequest::Version(h.protocol_version));
        }
        let flags = StepFlags(h.flags);
        if flags.0 & !StepFlags::ALL.0 != 0 {
            return Err(InvalidRequest::UnknownFlags(flags.0 & !StepFlags::ALL.0));
        }
        if h.len as usize != loads.len() {
            return Err(InvalidRequest::PayloadLength {
                announced: h.len,
                held: loads.len(),
            });
        }
        let kind = LoadKind::from_code(h.load_kind).ok_or(InvalidRequest::LoadKind(h.load_kind))?;
        if flags.contains(StepFlags::SHUTDOWN) {
            return Ok(kind);
        }
        let n = self.surface.node_count();
        let c = kind.components(self.surface.geometry.dimension());
        if h.components as usize != c {
            return Err(InvalidRequest::Components {
                kind,
                expected: c,
                got: h.components,
            });
        }
        let added_mass = flags.contains(StepFlags::ADDED_MASS);
        if added_mass
            && !(self.accelerations && self.capabilities.iter().any(|k| k == CAP_ADDED_MASS))
        {
            return Err(InvalidRequest::AddedMassNotDeclared);
        }
        let d = self.surface.geometry.dimension();
        let expected = if added_mass {
            n * c * (1 + n * d)
        } else {
            n * c
        };
        if loads.len() != expected {
            return Err(if added_mass {
                InvalidRequest::AddedMassLength {
                    got: loads.len(),
                    nodes: n,
                    components: c,
                    dimension: d,
                    expected,
                }
            } else {
                InvalidRequest::LoadLength {
                    got: loads.len(),
                    nodes: n,
                    components: c,
                    expected,
                }
            });
        }
        if !(h.dt > 0.0 && h.dt.is_finite()) {
            return Err(InvalidRequest::TimeStep(h.dt));
        }
        if flags.contains(StepFlags::INITIAL_LOADS) {
            if flags != StepFlags::INITIAL_LOADS
                && flags != StepFlags::INITIAL_LOADS | StepFlags::ADDED_MASS
            {
                return Err(InvalidRequest::InitialLoadsFlags(flags.0));
            }
            if h.step != 0 || h.iteration != 0 {
                return Err(InvalidRequest::InitialLoadsStep {
                    step: h.step,
                    iteration: h.iteration,
                });
            }
            if let Some((step, iteration)) = self.last {
                return Err(InvalidRequest::InitialLoadsAfterAdvance { step, iteration });
            }
            if self.initial_loads_done {
                return Err(InvalidRequest::InitialLoadsTwice);
            }
            return Ok(kind);
        }
        if flags.contains(StepFlags::RESTORE_CHECKPOINT) && !self.have_checkpoint {
            return Err(InvalidRequest::NoCheckpoint);
        }
        if let Some((s, it)) = self.last {
            let ok = h.step > s || (h.step == s && h.iteration > it);
            if !ok {
                return Err(InvalidRequest::OutOfOrder {
                    step: h.step,
                    iteration: h.iteration,
                    last_step: s,
                    last_iteration: it,
                });
            }
        }
        Ok(kind)
    }

    /// Handles one step request: validation, converged / restore / checkpoint flags, the
    /// advance, and exactly one reply (kinematics, error or shutdown acknowledgement).
    /// Solver failures are answered with an error reply and the session goes on; only
    /// transport failures are returned as errors.
    pub fn handle_step(
        &mut self,
        h: &StepRequestHeader,
        loads: &[f64],
        out: &mut dyn Responder,
    ) -> Result<Control, ProtocolError> {
        let kind = match self.check_request(h, loads) {
            Ok(k) => k,
            Err(invalid) => {
                self.send_error(h, &invalid.to_string(), out)?;
                return Ok(Control::Continue);
            }
        };
        let flags = StepFlags(h.flags);
        let prev = self.last;
        if flags.contains(StepFlags::CONVERGED) {
            if let Some((s, _)) = prev {
                if self.last_converged != Some(s) {
                    if let Err(e) = self.solver.converged(s) {
                        self.send_error(h, &format!("converged({s}) failed: {e}"), out)?;
                        return Ok(Control::Continue);
                    }
                    self.last_converged = Some(s);
                }
            }
        }
        if flags.contains(StepFlags::SHUTDOWN) {
            let rh = self.reply_header(h, wire::STATUS_SHUTDOWN_ACK);
            out.reply(&rh, 0, &mut |_| true)?;
            return Ok(Control::Shutdown);
        }
        let initial = flags.contains(StepFlags::INITIAL_LOADS);
        if !initial {
            self.last = Some((h.step, h.iteration));
        }
        if flags.contains(StepFlags::RESTORE_CHECKPOINT) {
            if let Err(e) = self.solver.restore() {
                self.send_error(h, &format!("restore failed: {e}"), out)?;
                return Ok(Control::Continue);
            }
        }
        if flags.contains(StepFlags::WRITE_CHECKPOINT) {
            if let Err(e) = self.solver.checkpoint() {
                self.send_error(h, &format!("checkpoint failed: {e}"), out)?;
                return Ok(Control::Continue);
            }
            self.have_checkpoint = true;
        }
        let n = self.surface.node_count();
        let d = self.surface.geometry.dimension();
        let block = n * d;
        let nfields = if self.accelerations { 3 } else { 2 };
        let mut rh = self.reply_header(h, wire::STATUS_OK);
        rh.fields = wire::FIELD_DISPLACEMENTS
            | wire::FIELD_VELOCITIES
            | if self.accelerations {
                wire::FIELD_ACCELERATIONS
            } else {
                0
            }
            | wire::FIELD_SOLVE_TIME;
        // the kinematic fields, then the solve time
        let values = nfields * block + 1;
        rh.len = values as u64;
        let nc = n * h.components as usize;
        let (loads, added_mass) = if flags.contains(StepFlags::ADDED_MASS) {
            let (l, s) = loads.split_at(nc);
            (l, Some(s))
        } else {
            (loads, None)
        };
        let input = StepInput {
            step: h.step,
            time: h.time,
            dt: h.dt,
            iteration: h.iteration,
            flags,
            load_kind: kind,
            loads,
            components: h.components as usize,
            added_mass,
        };
        let mut failure: Option<SolverError> = None;
        let solver = &mut self.solver;
        let accelerations = self.accelerations;
        let sent = out.reply(&rh, values, &mut |buf| {
            let started = std::time::Instant::now();
            let (fields, solve_time) = buf.split_at_mut(nfields * block);
            let (disp, rest) = fields.split_at_mut(block);
            let (vel, acc) = rest.split_at_mut(block);
            let mut k = Kinematics {
                displacements: disp,
                velocities: vel,
                accelerations: if accelerations { Some(acc) } else { None },
            };
            let result = if initial {
                solver.initial_loads(&input, &mut k)
            } else {
                solver.advance(&input, &mut k)
            };
            solve_time[0] = started.elapsed().as_secs_f64();
            match result {
                Ok(()) => true,
                Err(e) => {
                    failure = Some(e);
                    false
                }
            }
        })?;
        let what = if initial { "initial-loads" } else { "advance" };
        if !sent {
            let e = failure.map_or_else(|| format!("{what} failed"), |e| e.to_string());
            self.send_error(h, &format!("{what} failed: {e}"), out)?;
            return Ok(Control::Continue);
        }
        if initial {
            self.initial_loads_done = true;
        } else {
            self.steps_served += 1;
        }
        Ok(Control::Continue)
    }
}

/// A borrowed solver serves as well (`serve(&cfg, &mut solver)` keeps the solver's final
/// state with the caller).
impl<S: StructureSolver + ?Sized> StructureSolver for &mut S {
    fn wetted_surface(&self) -> WettedSurface {
        (**self).wetted_surface()
    }
    fn provides_accelerations(&self) -> bool {
        (**self).provides_accelerations()
    }
    fn capabilities(&self) -> Vec<String> {
        (**self).capabilities()
    }
    fn advance(
        &mut self,
        input: &StepInput<'_>,
        out: &mut Kinematics<'_>,
    ) -> Result<(), SolverError> {
        (**self).advance(input, out)
    }
    fn initial_loads(
        &mut self,
        input: &StepInput<'_>,
        out: &mut Kinematics<'_>,
    ) -> Result<(), SolverError> {
        (**self).initial_loads(input, out)
    }
    fn checkpoint(&mut self) -> Result<(), SolverError> {
        (**self).checkpoint()
    }
    fn restore(&mut self) -> Result<(), SolverError> {
        (**self).restore()
    }
    fn converged(&mut self, step: u64) -> Result<(), SolverError> {
        (**self).converged(step)
    }
}
