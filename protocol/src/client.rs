//! The fluid's end: [`Client`] does the handshake (refusing a peer of another protocol version
//! or a mesh of the wrong size), then one [`Client::step`] per coupling iteration, then
//! [`Client::shutdown`].

use crate::error::ProtocolError;
use crate::transport::ClientTransport;
use crate::wire::{self, HandshakeHeader, LoadKind, StepFlags, StepReplyHeader, StepRequestHeader};
use crate::{
    codec, GeometryKind, Handshake, CAP_ACCELERATIONS, CAP_ADDED_MASS, CAP_TRACTIONS,
    PROTOCOL_VERSION,
};

/// What the fluid requires of the structure's wetted surface.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ClientExpectations {
    /// The number of wetted nodes the fluid discretised, if it depends on it.
    pub nodes: Option<usize>,
    /// The geometry kind the fluid solves.
    pub geometry: Option<GeometryKind>,
}

/// One step request (one coupling iteration of one time window).
#[derive(Clone, Copy, Debug)]
pub struct StepRequest<'a> {
    /// Time-step (window) index.
    pub step: u64,
    /// Time at the start of the step, s.
    pub time: f64,
    /// Step length, s.
    pub dt: f64,
    /// Coupling iteration within the step (0 for the first).
    pub iteration: u32,
    /// Checkpoint / converged flags ([`StepFlags::SHUTDOWN`] is sent by
    /// [`Client::shutdown`], not here).
    pub flags: StepFlags,
    /// Pressures or tractions.
    pub load_kind: LoadKind,
    /// One pressure per wetted node, or one traction vector per wetted node, Pa; with
    /// [`StepFlags::ADDED_MASS`] followed by the added-mass operator (`n c` rows by `n d`
    /// columns, row-major, Pa per m/s^2).
    pub loads: &'a [f64],
}

/// A step reply copied out of the transport.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepReply {
    /// The step answered.
    pub step: u64,
    /// The iteration answered.
    pub iteration: u32,
    /// Displacements, `dimension` per wetted node, m.
    pub displacements: Vec<f64>,
    /// Velocities, m/s.
    pub velocities: Vec<f64>,
    /// Accelerations, m/s^2, if the structure provides them.
    pub accelerations: Option<Vec<f64>>,
    /// The structure's own wall time for the request (its solve), s, if it reports it
    /// ([`wire::FIELD_SOLVE_TIME`]).
    pub solve_seconds: Option<f64>,
}

impl StepReply {
    /// The first NaN or infinity among the reply's displacements, velocities and
    /// accelerations, as [`ProtocolError::NonFiniteReply`] naming `peer`, the step, the
    /// iteration, the field, the wetted node and the component (`dimension` values per node).
    /// [`Client`] moves any bit pattern faithfully; a fluid calls this on every reply it uses.
    pub fn check_finite(&self, peer: &str, dimension: usize) -> Result<(), ProtocolError> {
        let fields = [
            ("displacement", Some(&self.displacements)),
            ("velocity", Some(&self.velocities)),
            ("acceleration", self.accelerations.as_ref()),
        ];
        for (field, values) in fields {
            let Some(values) = values else { continue };
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                return Err(ProtocolError::NonFiniteReply {
                    peer: peer.to_string(),
                    step: self.step,
                    iteration: self.iteration,
                    field,
                    node: i / dimension,
                    component: i % dimension,
                    value: values[i],
                });
            }
        }
        Ok(())
    }
}

/// A step reply borrowed from the transport (shared memory for iceoryx2), valid inside the
/// closure given to [`Client::step_with`].
#[derive(Clone, Copy, Debug)]
pub struct ReplyView<'a> {
    /// The step answered.
    pub step: u64,
    /// The iteration answered.
    pub iteration: u32,
    /// Displacements, `dimension` per wetted node, m.
    pub displacements: &'a [f64],
    /// Velocities, m/s.
    pub velocities: &'a [f64],
    /// Accelerations, m/s^2, if the structure provides them.
    pub accelerations: Option<&'a [f64]>,
    /// The structure's own wall time for the request, s, if it reports it.
    pub solve_seconds: Option<f64>,
}

/// The fluid's end of a coupling session over any [`ClientTransport`].
pub struct Client<T: ClientTransport> {
    transport: T,
    handshake: Handshake,
    peer: String,
    shut_down: bool,
}

impl<T: ClientTransport> Client<T> {
    /// Does the handshake over `transport` and checks the structure against `expect`.
    /// A refused structure (other protocol version, wrong mesh size or kind, invalid mesh) is
    /// told to shut down and the refusal is returned.
    pub fn connect(mut transport: T, expect: &ClientExpectations) -> Result<Self, ProtocolError> {
        let hello = HandshakeHeader {
            magic: wire::MAGIC,
            protocol_version: PROTOCOL_VERSION,
            len: 0,
        };
        let (header, bytes) = transport.handshake(&hello)?;
        let peer = transport.peer();
        match Self::check_handshake(&header, &bytes, expect, &peer) {
            Ok(handshake) => Ok(Self {
                transport,
                handshake,
                peer,
                shut_down: false,
            }),
            Err(e) => {
                // Best effort: let the structure stop cleanly instead of waiting for us.
                let _ = send_shutdown(&mut transport, 0, StepFlags::SHUTDOWN, &peer);
                Err(e)
            }
        }
    }

    fn check_handshake(
        header: &HandshakeHeader,
        bytes: &[u8],
        expect: &ClientExpectations,
        peer: &str,
    ) -> Result<Handshake, ProtocolError> {
        if header.magic != wire::MAGIC {
            return Err(ProtocolError::Malformed(format!(
                "handshake from {peer} has magic {:#x}, not {:#x}",
                header.magic,
                wire::MAGIC
            )));
        }
        if header.protocol_version != PROTOCOL_VERSION {
            return Err(ProtocolError::VersionMismatch {
                ours: PROTOCOL_VERSION,
                theirs: header.protocol_version,
                peer: peer.to_string(),
            });
        }
        if header.len as usize != bytes.len() {
            return Err(ProtocolError::Malformed(format!(
                "handshake header from {peer} announces {} bytes, the payload holds {}",
                header.len,
                bytes.len()
            )));
        }
        let hs = codec::decode_handshake(bytes).map_err(|source| ProtocolError::Codec {
            source,
            peer: peer.to_string(),
        })?;
        if hs.protocol_version != PROTOCOL_VERSION {
            return Err(ProtocolError::VersionMismatch {
                ours: PROTOCOL_VERSION,
                theirs: hs.protocol_version,
                peer: peer.to_string(),
            });
        }
        hs.surface.validate()?;
        if let Some(g) = expect.geometry {
            if g != hs.surface.geometry {
                return Err(ProtocolError::GeometryMismatch {
                    expected: g,
                    got: hs.surface.geometry,
                    peer: peer.to_string(),
                });
            }
        }
        if let Some(n) = expect.nodes {
            if n != hs.surface.node_count() {
                return Err(ProtocolError::MeshSize {
                    expected: n,
                    got: hs.surface.node_count(),
                    peer: peer.to_string(),
                });
            }
        }
        Ok(hs)
    }

    /// The structure's handshake (capabilities, wetted surface).
    pub fn handshake(&self) -> &Handshake {
        &self.handshake
    }

    /// The peer, as error messages name it.
    pub fn peer(&self) -> &str {
        &self.peer
    }

    /// The transport.
    pub fn transport(&self) -> &T {
        &self.transport
    }

    /// Number of wetted nodes.
    pub fn nodes(&self) -> usize {
        self.handshake.surface.node_count()
    }

    /// Whether the structure takes the added-mass operator ([`StepFlags::ADDED_MASS`]): it
    /// declared [`CAP_ADDED_MASS`] and provides accelerations.
    pub fn accepts_added_mass(&self) -> bool {
        self.handshake.has_capability(CAP_ADDED_MASS)
            && self.handshake.has_capability(CAP_ACCELERATIONS)
    }

    /// Values per node of each kinematic field (2 axisymmetric, 3 in 3D).
    pub fn dimension(&self) -> usize {
        self.handshake.surface.geometry.dimension()
    }

    fn request_header(&self, req: &StepRequest<'_>) -> Result<StepRequestHeader, ProtocolError> {
        if self.shut_down {
            return Err(ProtocolError::ShutDown);
        }
        if req.flags.contains(StepFlags::SHUTDOWN) {
            return Err(ProtocolError::Malformed(
                "the shutdown flag is sent by Client::shutdown, not in a step".into(),
            ));
        }
        if req.load_kind == LoadKind::Traction && !self.handshake.has_capability(CAP_TRACTIONS) {
            return Err(ProtocolError::Malformed(format!(
                "{} does not accept tractions (no '{CAP_TRACTIONS}' capability)",
                self.peer
            )));
        }
        let c = req.load_kind.components(self.dimension());
        let n = self.nodes();
        if req.flags.contains(StepFlags::ADDED_MASS) {
            if !self.accepts_added_mass() {
                return Err(ProtocolError::Malformed(format!(
                    "{} does not take an added-mass operator (it needs the '{CAP_ADDED_MASS}' and '{CAP_ACCELERATIONS}' capabilities)",
                    self.peer
                )));
            }
            let expected = n * c * (1 + n * self.dimension());
            if req.loads.len() != expected {
                return Err(ProtocolError::Malformed(format!(
                    "{} values for {n} wetted nodes x {c} load components and the added-mass operator (expected {expected})",
                    req.loads.len()
                )));
            }
        } else if req.loads.len() != n * c {
            return Err(ProtocolError::Malformed(format!(
                "{} load values for {n} wetted nodes x {c} components",
                req.loads.len()
            )));
        }
        Ok(StepRequestHeader {
            magic: wire::MAGIC,
            protocol_version: PROTOCOL_VERSION,
            step: req.step,
            time: req.time,
            dt: req.dt,
            iteration: req.iteration,
            flags: req.flags.0,
            load_kind: req.load_kind.code(),
            components: c as u32,
            len: req.loads.len() as u64,
        })
    }

    /// Sends one step request and lends the reply to `f` without copying it (for iceoryx2 it
    /// is read in shared memory). Error replies come back as [`ProtocolError::PeerError`].
    pub fn step_with<R>(
        &mut self,
        req: &StepRequest<'_>,
        f: impl FnOnce(ReplyView<'_>) -> R,
    ) -> Result<R, ProtocolError> {
        let header = self.request_header(req)?;
        let block = self.nodes() * self.dimension();
        let peer = &self.peer;
        let mut f = Some(f);
        let mut out = None;
        self.transport
            .exchange(&header, req.loads, &mut |rh, payload| {
                check_reply(rh, payload, &header, block, peer)?;
                let has_acc = rh.fields & wire::FIELD_ACCELERATIONS != 0;
                let nfields = if has_acc { 3 } else { 2 };
                let solve_seconds =
                    (rh.fields & wire::FIELD_SOLVE_TIME != 0).then(|| payload[nfields * block]);
                let view = ReplyView {
                    solve_seconds,
                    step: rh.step,
                    iteration: rh.iteration,
                    displacements: &payload[..block],
                    velocities: &payload[block..2 * block],
                    accelerations: has_acc.then(|| &payload[2 * block..3 * block]),
                };
                if let Some(f) = f.take() {
                    out = Some(f(view));
                }
                Ok(())
            })?;
        out.ok_or_else(|| ProtocolError::Malformed(format!("{peer} sent no reply")))
    }

    /// Sends one step request and copies the reply into `reply` (reusing its buffers).
    pub fn step_into(
        &mut self,
        req: &StepRequest<'_>,
        reply: &mut StepReply,
    ) -> Result<(), ProtocolError> {
        self.step_with(req, |v| {
            reply.step = v.step;
            reply.iteration = v.iteration;
            copy_into(&mut reply.displacements, v.displacements);
            copy_into(&mut reply.velocities, v.velocities);
            match v.accelerations {
                Some(a) => copy_into(reply.accelerations.get_or_insert_with(Vec::new), a),
                None => reply.accelerations = None,
            }
            reply.solve_seconds = v.solve_seconds;
        })
    }

    /// Sends one step request and returns the reply.
    pub fn step(&mut self, req: &StepRequest<'_>) -> Result<StepReply, ProtocolError> {
        let mut r = StepReply::default();
        self.step_into(req, &mut r)?;
        Ok(r)
    }

    /// Ends the session normally: the last reply is accepted (the converged flag goes with
    /// the shutdown) and the structure acknowledges and stops. Returns the transport (for the
    /// in-process one, the solver can be taken back from it).
    pub fn shutdown(mut self) -> Result<T, ProtocolError> {
        self.finish(StepFlags::SHUTDOWN | StepFlags::CONVERGED)?;
        Ok(self.transport)
    }

    /// Ends the session without accepting the last reply.
    pub fn abort(mut self) -> Result<T, ProtocolError> {
        self.finish(StepFlags::SHUTDOWN)?;
        Ok(self.transport)
    }

    fn finish(&mut self, flags: StepFlags) -> Result<(), ProtocolError> {
        if self.shut_down {
            return Err(ProtocolError::ShutDown);
        }
        self.shut_down = true;
        send_shutdown(&mut self.transport, u64::MAX, flags, &self.peer)
    }

    /// Gives the transport back (after [`Client::shutdown`] it has nothing left to say).
    pub fn into_transport(self) -> T {
        self.transport
    }
}

fn copy_into(dst: &mut Vec<f64>, src: &[f64]) {
    dst.clear();
    dst.extend_from_slice(src);
}

fn send_shutdown<T: ClientTransport>(
    transport: &mut T,
    step: u64,
    flags: StepFlags,
    peer: &str,
) -> Result<(), ProtocolError> {
    let header = StepRequestHeader {
        magic: wire::MAGIC,
        protocol_version: PROTOCOL_VERSION,
        step,
        time: 0.0,
        dt: 0.0,
        iteration: 0,
        flags: flags.0,
        load_kind: LoadKind::Pressure.code(),
        components: 0,
        len: 0,
    };
    transport.exchange(&header, &[], &mut |rh, payload| {
        if rh.magic != wire::MAGIC {
            return Err(ProtocolError::Malformed(format!(
                "shutdown reply from {peer} has magic {:#x}",
                rh.magic
            )));
        }
        match rh.status {
            wire::STATUS_SHUTDOWN_ACK => Ok(()),
            wire::STATUS_ERROR => Err(ProtocolError::PeerError {
                peer: peer.to_string(),
                step,
                iteration: 0,
                message: wire::unpack_message(payload, rh.message_len as usize),
            }),
            s => Err(ProtocolError::Malformed(format!(
                "{peer} answered the shutdown with status {s}"
            ))),
        }
    })
}

fn check_reply(
    rh: &StepReplyHeader,
    payload: &[f64],
    req: &StepRequestHeader,
    block: usize,
    peer: &str,
) -> Result<(), ProtocolError> {
    let bad = |m: String| Err(ProtocolError::Malformed(format!("reply from {peer}: {m}")));
    if rh.magic != wire::MAGIC {
        return bad(format!("magic {:#x}", rh.magic));
    }
    if rh.len as usize != payload.len() {
        return bad(format!(
            "header announces {} values, the payload holds {}",
            rh.len,
            payload.len()
        ));
    }
    if rh.step != req.step || rh.iteration != req.iteration {
        return bad(format!(
            "answers step {} iteration {} to a request for step {} iteration {}",
            rh.step, rh.iteration, req.step, req.iteration
        ));
    }
    match rh.status {
        wire::STATUS_OK => {}
        wire::STATUS_ERROR => {
            let len = rh.message_len as usize;
            if wire::message_words(len) > payload.len() {
                return bad(format!(
                    "error message of {len} bytes in {} words",
                    payload.len()
                ));
            }
            return Err(ProtocolError::PeerError {
                peer: peer.to_string(),
                step: rh.step,
                iteration: rh.iteration,
                message: wire::unpack_message(payload, len),
            });
        }
        s => return bad(format!("status {s} to a step request")),
    }
    let need = wire::FIELD_DISPLACEMENTS | wire::FIELD_VELOCITIES;
    let known = need | wire::FIELD_ACCELERATIONS | wire::FIELD_SOLVE_TIME;
    if rh.fields & need != need || rh.fields & !known != 0 {
        return bad(format!("fields {:#x}", rh.fields));
    }
    let nfields = if rh.fields & wire::FIELD_ACCELERATIONS != 0 {
        3
    } else {
        2
    };
    let timing = usize::from(rh.fields & wire::FIELD_SOLVE_TIME != 0);
    if payload.len() != nfields * block + timing {
        return bad(format!(
            "{} values for {nfields} fields of {block} values{}",
            payload.len(),
            if timing == 1 {
                " and the solve time"
            } else {
                ""
            }
        ));
    }
    Ok(())
}
