//! Structures reached through the coupling protocol (`protocol::Client`): over iceoryx2 (a
//! structure process, [`connect_ipc`]) or in this process ([`local_link`]), with the same
//! messages either way. Converts between the fluid's nondimensional variables and the wire's
//! SI, and checks that a structure serves the body's own wetted nodes.

use crate::coupling::{InterfaceState, LinkError, StructureLink, SubsetLink};
use crate::input::{IpcEndpoint, StructureEndpoint};
use crate::scales::Scales;
use protocol::{
    Client, ClientExpectations, ClientTransport, GeometryKind, IpcClientTransport, IpcConfig,
    LoadKind, LocalTransport, ProtocolError, StepFlags, StepReply, StepRequest,
};
use std::time::{Duration, Instant};

/// Why a structure link could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum ConnectError {
    /// The fluid's input gives the structure no iceoryx2 endpoint.
    #[error("structure {structure}: no iceoryx2 endpoint")]
    NoIpcEndpoint {
        /// The structure's label.
        structure: String,
    },
    /// The caller's `abort` ended the wait for the structure, for this reason.
    #[error("{0}")]
    Aborted(String),
    /// Connecting, or the handshake, failed.
    #[error("structure {structure}: {source}")]
    Protocol {
        /// The structure's label (or its link's name).
        structure: String,
        /// What failed.
        source: ProtocolError,
    },
    /// The in-process transport refused the solver (its wetted surface is invalid).
    #[error(transparent)]
    InProcess(ProtocolError),
    /// The structure serves another number of nodes, or a surface that is not axisymmetric.
    #[error("structure {link}: serves {served} wetted nodes of a {geometry:?} surface; body {body} has {nodes} axisymmetric nodes")]
    SurfaceMismatch {
        /// The link's name.
        link: String,
        /// Wetted nodes the structure serves.
        served: usize,
        /// The structure's geometry kind.
        geometry: GeometryKind,
        /// The body's label.
        body: String,
        /// Nodes of the body the structure moves.
        nodes: usize,
    },
    /// A wetted node of the structure is not where the body's node is.
    #[error("structure {link}: wetted node {node} (structure node {structure_node}) is at (r, z) = ({r_m:e}, {z_m:e}) m, but node {node} of body {body} is at ({body_r_m:e}, {body_z_m:e}) m: the structure must serve the body's own nodes, in the body's order (top axis point to bottom), within {tolerance_m:.1e} m")]
    NodeMismatch {
        /// The link's name.
        link: String,
        /// Index of the wetted node (and of the body's node).
        node: usize,
        /// The structure's id of the node.
        structure_node: u64,
        /// The structure's node position, m.
        r_m: f64,
        /// The structure's node position, m.
        z_m: f64,
        /// The body's label.
        body: String,
        /// The body's node position, m.
        body_r_m: f64,
        /// The body's node position, m.
        body_z_m: f64,
        /// The distance allowed, m.
        tolerance_m: f64,
    },
    /// The link failed before it was handed over (its session ended, a bad wetted-node list).
    #[error(transparent)]
    Link(#[from] LinkError),
}

/// The iceoryx2 settings of an endpoint (timeouts in full; the connection is tried in
/// shorter attempts by [`connect_ipc`]).
pub fn ipc_config(endpoint: &IpcEndpoint) -> IpcConfig {
    let mut cfg = IpcConfig::new(endpoint.prefix.clone(), endpoint.service.clone());
    cfg.root_path = endpoint.root.clone();
    cfg.step_timeout = Duration::from_secs_f64(endpoint.step_timeout_s);
    cfg.connect_timeout = Duration::from_secs_f64(endpoint.connect_timeout_s);
    cfg
}

/// Connects to the structure of `structure` over iceoryx2 and checks its wetted nodes. The
/// connection is tried in attempts of at most 0.5 s until the endpoint's connect timeout;
/// between attempts `abort` may end the wait with its reason (the structure's process has
/// exited, the run is interrupted). `interrupt`, the flag a SIGINT / SIGTERM handler sets,
/// ends every wait of the link within a slice and `protocol::ipc::INTERRUPT_GRACE`
/// ([`IpcConfig::interrupt`]).
pub fn connect_ipc(
    structure: &StructureEndpoint,
    scales: Scales,
    abort: &mut dyn FnMut() -> Option<String>,
    interrupt: Option<&'static std::sync::atomic::AtomicBool>,
) -> Result<Box<dyn StructureLink>, ConnectError> {
    let endpoint = structure
        .ipc
        .as_ref()
        .ok_or_else(|| ConnectError::NoIpcEndpoint {
            structure: structure.label.clone(),
        })?;
    let mut cfg = ipc_config(endpoint);
    cfg.interrupt = interrupt;
    let total = cfg.connect_timeout;
    cfg.connect_timeout = total.min(Duration::from_millis(500));
    let started = Instant::now();
    let transport = loop {
        match IpcClientTransport::connect(&cfg) {
            Ok(t) => break t,
            Err(e) => {
                if let Some(why) = abort() {
                    return Err(ConnectError::Aborted(why));
                }
                let interrupted = matches!(e, ProtocolError::Interrupted { .. });
                if interrupted || started.elapsed() >= total {
                    let source = match e {
                        // the attempts' timeout is not what the run waited
                        ProtocolError::ConnectTimeout { what, .. } => {
                            ProtocolError::ConnectTimeout {
                                what,
                                timeout: round_ms(started.elapsed()),
                            }
                        }
                        e => e,
                    };
                    return Err(ConnectError::Protocol {
                        structure: structure.label.clone(),
                        source,
                    });
                }
            }
        }
    };
    checked(
        ProtocolLink::connect(transport, structure.label.clone(), structure, scales)?,
        structure,
    )
}

/// A duration to the millisecond (for messages: "60.012s", not "60.012345678s").
fn round_ms(d: Duration) -> Duration {
    Duration::from_millis(d.as_millis() as u64)
}

/// A structure solver in this process, behind the in-process transport; `what` says what it
/// is in messages ("rigid body", "finite elements").
pub fn local_link<S: protocol::StructureSolver + 'static>(
    solver: S,
    what: &str,
    structure: &StructureEndpoint,
    scales: Scales,
) -> Result<Box<dyn StructureLink>, ConnectError> {
    let transport = LocalTransport::new(solver).map_err(ConnectError::InProcess)?;
    let name = format!("{} (in-process {what})", structure.label);
    checked(
        ProtocolLink::connect(transport, name, structure, scales)?,
        structure,
    )
}

/// The link once its wetted nodes are checked against the body's (a refused link ends its
/// session when dropped); a structure that moves part of its body goes behind a
/// [`SubsetLink`].
fn checked<T: ClientTransport + 'static>(
    link: ProtocolLink<T>,
    structure: &StructureEndpoint,
) -> Result<Box<dyn StructureLink>, ConnectError> {
    let client = link.client.as_ref().ok_or(LinkError::SessionEnded)?;
    check_wetted_nodes(&client.handshake().surface, structure, &link.name)?;
    let body_node_count = link.body_node_count;
    let whole = structure.body_nodes.len() == body_node_count
        && structure
            .body_nodes
            .iter()
            .enumerate()
            .all(|(k, &j)| k == j);
    if whole {
        Ok(Box::new(link))
    } else {
        // a plate in a disk: the structure moves part of the body
        Ok(Box::new(SubsetLink::new(
            Box::new(link),
            structure.body_nodes.clone(),
            body_node_count,
        )?))
    }
}

/// Refuses a structure whose wetted nodes are not the body's nodes (same order, within 1e-9
/// of the body's size): the fluid moves its own nodes by the structure's replies, node by node.
fn check_wetted_nodes(
    surface: &protocol::WettedSurface,
    structure: &StructureEndpoint,
    link: &str,
) -> Result<(), ConnectError> {
    let size = structure
        .nodes_m
        .iter()
        .map(|n| n[0].abs().max((n[1] - structure.centre_z_m).abs()))
        .fold(0.0, f64::max);
    let tol = 1e-9 * size;
    let c = &surface.node_coordinates_m;
    let nodes = &structure.nodes_m;
    if surface.geometry != GeometryKind::Axisymmetric || c.len() != 2 * nodes.len() {
        return Err(ConnectError::SurfaceMismatch {
            link: link.to_string(),
            served: surface.node_count(),
            geometry: surface.geometry,
            body: structure.label.clone(),
            nodes: nodes.len(),
        });
    }
    for (i, n) in nodes.iter().enumerate() {
        let (r, z) = (c[2 * i], c[2 * i + 1]);
        if (r - n[0]).hypot(z - n[1]) > tol {
            return Err(ConnectError::NodeMismatch {
                link: link.to_string(),
                node: i,
                structure_node: surface.structure_node.get(i).copied().unwrap_or(i as u64),
                r_m: r,
                z_m: z,
                body: structure.label.clone(),
                body_r_m: n[0],
                body_z_m: n[1],
                tolerance_m: tol,
            });
        }
    }
    Ok(())
}

/// A structure reached through the protocol.
pub struct ProtocolLink<T: ClientTransport> {
    client: Option<Client<T>>,
    name: String,
    scales: Scales,
    reply: StepReply,
    loads: Vec<f64>,
    /// The number of the body's nodes (the structure may serve part of them).
    body_node_count: usize,
    /// The last window was accepted: say so with the next request.
    converged_pending: bool,
    round_trip_s: f64,
    /// The structure's own solve time as it reports it (None once a reply lacks it).
    solve_s: Option<f64>,
}

impl<T: ClientTransport> ProtocolLink<T> {
    fn connect(
        transport: T,
        name: String,
        structure: &StructureEndpoint,
        scales: Scales,
    ) -> Result<Self, ConnectError> {
        let nodes = structure.nodes_m.len();
        let client = Client::connect(
            transport,
            &ClientExpectations {
                nodes: Some(nodes),
                geometry: Some(GeometryKind::Axisymmetric),
            },
        )
        .map_err(|source| ConnectError::Protocol {
            structure: name.clone(),
            source,
        })?;
        let body_node_count = structure.body_node_count;
        Ok(ProtocolLink {
            client: Some(client),
            name,
            scales,
            reply: StepReply::default(),
            loads: vec![0.0; nodes],
            body_node_count,
            converged_pending: false,
            round_trip_s: 0.0,
            solve_s: Some(0.0),
        })
    }

    /// Puts the loads (and the added-mass operator after them) into the request buffer, SI;
    /// returns the flags with [`StepFlags::ADDED_MASS`] when the operator goes along.
    fn pack_loads(
        &mut self,
        flags: StepFlags,
        pressures: &[f64],
        added_mass: Option<&[f64]>,
    ) -> StepFlags {
        let s = self.scales;
        let n = pressures.len();
        let flags = match added_mass {
            Some(op) => {
                // the operator follows the loads: n rows by 2 n columns, Pa per m/s^2
                let scale = s.added_mass_pa_s2_m();
                self.loads.resize(n + op.len(), 0.0);
                for (l, v) in self.loads[n..].iter_mut().zip(op) {
                    *l = v * scale;
                }
                flags | StepFlags::ADDED_MASS
            }
            None => {
                self.loads.truncate(n);
                flags
            }
        };
        for (l, p) in self.loads.iter_mut().zip(pressures) {
            *l = p * s.pressure_pa;
        }
        flags
    }

    /// One request with the packed loads, and its reply in the fluid's units.
    fn exchange(
        &mut self,
        step: u64,
        t: f64,
        dt: f64,
        iteration: u32,
        flags: StepFlags,
    ) -> Result<InterfaceState, LinkError> {
        let s = self.scales;
        let req = StepRequest {
            step,
            time: t * s.time_s,
            dt: dt * s.time_s,
            iteration,
            flags,
            load_kind: LoadKind::Pressure,
            loads: &self.loads,
        };
        let client = self.client.as_mut().ok_or(LinkError::SessionEnded)?;
        let start = Instant::now();
        let result = client.step_into(&req, &mut self.reply);
        self.round_trip_s += start.elapsed().as_secs_f64();
        result?;
        self.reply.check_finite(client.peer(), client.dimension())?;
        self.solve_s = match (self.solve_s, self.reply.solve_seconds) {
            (Some(total), Some(s)) => Some(total + s),
            _ => None,
        };
        let (l, v, a) = (s.length_m, s.velocity_m_s(), s.acceleration_m_s2());
        Ok(InterfaceState {
            displacement: self.reply.displacements.iter().map(|x| x / l).collect(),
            velocity: self.reply.velocities.iter().map(|x| x / v).collect(),
            acceleration: self
                .reply
                .accelerations
                .as_ref()
                .map(|acc| acc.iter().map(|x| x / a).collect()),
        })
    }
}

impl<T: ClientTransport> StructureLink for ProtocolLink<T> {
    fn initialize(
        &mut self,
        pressures: &[f64],
        added_mass: Option<&[f64]>,
    ) -> Result<InterfaceState, LinkError> {
        // dt must be positive on the wire; it is ignored with INITIAL_LOADS
        let flags = self.pack_loads(StepFlags::INITIAL_LOADS, pressures, added_mass);
        self.exchange(0, 0.0, 1.0, 0, flags)
    }

    fn advance(
        &mut self,
        step: u64,
        t: f64,
        dt: f64,
        iteration: u32,
        pressures: &[f64],
        added_mass: Option<&[f64]>,
    ) -> Result<InterfaceState, LinkError> {
        let mut flags = if iteration == 0 {
            StepFlags::WRITE_CHECKPOINT
        } else {
            StepFlags::RESTORE_CHECKPOINT
        };
        if iteration == 0 && self.converged_pending {
            flags = StepFlags(flags.0 | StepFlags::CONVERGED.0);
        }
        self.converged_pending = false;
        let flags = self.pack_loads(flags, pressures, added_mass);
        self.exchange(step, t, dt, iteration, flags)
    }

    fn accepts_added_mass(&self) -> bool {
        self.client.as_ref().is_some_and(|c| c.accepts_added_mass())
    }

    fn accept(&mut self, _step: u64) -> Result<(), LinkError> {
        self.converged_pending = true;
        Ok(())
    }

    fn name(&self) -> String {
        self.name.clone()
    }

    fn round_trip_seconds(&self) -> f64 {
        self.round_trip_s
    }

    fn solve_seconds(&self) -> Option<f64> {
        self.solve_s
    }

    /// Ends the session. After an accepted window (a normal end) the structure commits it
    /// (`SHUTDOWN | CONVERGED`); otherwise (a failure during a window, a refused or
    /// non-finite reply, an interrupt) it is told to stop without committing (`SHUTDOWN`
    /// alone: docs/PROTOCOL.md).
    fn finish(&mut self) -> Result<(), LinkError> {
        let accepted = std::mem::take(&mut self.converged_pending);
        match self.client.take() {
            Some(c) if accepted => Ok(c.shutdown().map(|_| ())?),
            Some(c) => Ok(c.abort().map(|_| ())?),
            None => Ok(()),
        }
    }
}

impl<T: ClientTransport> Drop for ProtocolLink<T> {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::testing::axisymmetric_arc;
    use protocol::{Kinematics, SolverError, StepInput, StructureSolver, WettedSurface};
    use std::sync::{Arc, Mutex};

    /// A body held in place that records the steps it commits.
    struct Recorder {
        surface: WettedSurface,
        commits: Arc<Mutex<Vec<u64>>>,
    }

    /// Zero displacements and velocities: the body does not move.
    fn held_in_place(out: &mut Kinematics<'_>) {
        out.displacements.fill(0.0);
        out.velocities.fill(0.0);
    }

    impl StructureSolver for Recorder {
        fn wetted_surface(&self) -> WettedSurface {
            self.surface.clone()
        }
        fn advance(
            &mut self,
            _: &StepInput<'_>,
            out: &mut Kinematics<'_>,
        ) -> Result<(), SolverError> {
            held_in_place(out);
            Ok(())
        }
        fn initial_loads(
            &mut self,
            _: &StepInput<'_>,
            out: &mut Kinematics<'_>,
        ) -> Result<(), SolverError> {
            held_in_place(out);
            Ok(())
        }
        fn checkpoint(&mut self) -> Result<(), SolverError> {
            Ok(())
        }
        fn restore(&mut self) -> Result<(), SolverError> {
            Ok(())
        }
        fn converged(&mut self, step: u64) -> Result<(), SolverError> {
            self.commits.lock().unwrap().push(step);
            Ok(())
        }
    }

    /// An in-process link to a [`Recorder`] of four wetted nodes, and its commits.
    fn recorded_link() -> (Box<dyn StructureLink>, Arc<Mutex<Vec<u64>>>) {
        let surface = axisymmetric_arc(4);
        let nodes_m: Vec<[f64; 2]> = surface
            .node_coordinates_m
            .chunks(2)
            .map(|c| [c[0], c[1]])
            .collect();
        let endpoint = StructureEndpoint {
            body: 0,
            label: "'held'".into(),
            body_nodes: (0..nodes_m.len()).collect(),
            body_node_count: nodes_m.len(),
            nodes_m,
            centre_z_m: 0.0,
            ipc: None,
        };
        let scales = Scales {
            length_m: 1.0,
            pressure_pa: 1e5,
            time_s: 0.1,
            density_kg_m3: 1000.0,
        };
        let commits = Arc::new(Mutex::new(Vec::new()));
        let solver = Recorder {
            surface,
            commits: commits.clone(),
        };
        (
            local_link(solver, "recorder", &endpoint, scales).unwrap(),
            commits,
        )
    }

    #[test]
    fn an_accepted_last_window_is_committed_at_the_end() {
        let (mut link, commits) = recorded_link();
        let p = [1.0; 4];
        link.initialize(&p, None).unwrap();
        link.advance(1, 0.0, 0.01, 0, &p, None).unwrap();
        link.advance(1, 0.0, 0.01, 1, &p, None).unwrap();
        link.accept(1).unwrap();
        link.advance(2, 0.01, 0.01, 0, &p, None).unwrap();
        link.accept(2).unwrap();
        link.finish().unwrap();
        assert_eq!(*commits.lock().unwrap(), [1, 2]);
    }

    #[test]
    fn a_window_cut_short_by_a_failure_is_not_committed() {
        let (mut link, commits) = recorded_link();
        let p = [1.0; 4];
        link.initialize(&p, None).unwrap();
        link.advance(1, 0.0, 0.01, 0, &p, None).unwrap();
        link.accept(1).unwrap();
        // window 2 is under way (its first request carries window 1's commit) when the run
        // fails: the link is dropped, as a failing run drops it
        link.advance(2, 0.01, 0.01, 0, &p, None).unwrap();
        drop(link);
        assert_eq!(*commits.lock().unwrap(), [1]);
    }
}
