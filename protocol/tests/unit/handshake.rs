//! Handshake refusals (other protocol version either way, wrong mesh size or kind) and the
//! isolation of two simultaneous runs.

use crate::common::{assert_bitwise, assert_clean};
use protocol::testing::{
    axisymmetric_arc, bit_pattern_loads, echo_expected, unique_ipc_config, EchoSolver,
};
use protocol::wire::{
    HandshakeHeader, StepReplyHeader, StepRequestHeader, MAGIC, STATUS_SHUTDOWN_ACK,
};
use protocol::{
    codec, serve, Client, ClientExpectations, ClientTransport, GeometryKind, Handshake,
    IpcClientTransport, IpcServerTransport, LoadKind, LocalTransport, ProtocolError, ReplyHandler,
    ServerTransport, StepFlags, StepRequest, PROTOCOL_VERSION,
};

/// An in-process structure that claims another protocol version in its handshake.
struct FutureStructure(LocalTransport<EchoSolver>);

impl ClientTransport for FutureStructure {
    fn handshake(
        &mut self,
        hello: &HandshakeHeader,
    ) -> Result<(HandshakeHeader, Vec<u8>), ProtocolError> {
        let (mut h, b) = self.0.handshake(hello)?;
        h.protocol_version = PROTOCOL_VERSION + 1;
        Ok((h, b))
    }
    fn exchange(
        &mut self,
        header: &StepRequestHeader,
        loads: &[f64],
        on_reply: &mut ReplyHandler<'_>,
    ) -> Result<(), ProtocolError> {
        self.0.exchange(header, loads, on_reply)
    }
    fn peer(&self) -> String {
        "future structure".into()
    }
}

#[test]
fn in_process_refuses_another_protocol_version() {
    let t = FutureStructure(LocalTransport::new(EchoSolver::new(axisymmetric_arc(5))).unwrap());
    let err = Client::connect(t, &ClientExpectations::default())
        .err()
        .unwrap();
    match err {
        ProtocolError::VersionMismatch { ours, theirs, .. } => {
            assert_eq!((ours, theirs), (PROTOCOL_VERSION, PROTOCOL_VERSION + 1))
        }
        e => panic!("expected VersionMismatch, got {e}"),
    }
}

#[test]
fn fluid_refuses_a_structure_of_another_protocol_version_over_iceoryx2() {
    let cfg = unique_ipc_config("ver_s");
    let scfg = cfg.clone();
    let server = std::thread::spawn(move || {
        let mut t = IpcServerTransport::create(&scfg).unwrap();
        let hs = Handshake {
            protocol_version: 99,
            capabilities: vec![],
            surface: axisymmetric_arc(4),
        };
        let bytes = codec::encode_handshake(&hs).unwrap();
        t.handshake(&mut |_| {
            (
                HandshakeHeader {
                    magic: MAGIC,
                    protocol_version: 99,
                    len: bytes.len() as u64,
                },
                bytes.clone(),
            )
        })
        .unwrap();
        // The refusing fluid tells us to shut down.
        let mut flags = 0;
        t.serve_step(&mut |h, _, out| {
            flags = h.flags;
            let ack = StepReplyHeader {
                magic: MAGIC,
                status: STATUS_SHUTDOWN_ACK,
                step: h.step,
                protocol_version: 99,
                ..Default::default()
            };
            out.reply(&ack, 0, &mut |_| true).map(|_| ())
        })
        .unwrap();
        flags
    });
    let t = IpcClientTransport::connect(&cfg).unwrap();
    let err = Client::connect(t, &ClientExpectations::default())
        .err()
        .unwrap();
    let text = err.to_string();
    assert!(
        matches!(err, ProtocolError::VersionMismatch { theirs: 99, .. }),
        "{text}"
    );
    assert!(text.contains("speaks protocol version 99"), "{text}");
    assert!(
        text.contains("structure node 'bubblefsi-structure'"),
        "{text}"
    );
    assert_eq!(server.join().unwrap(), StepFlags::SHUTDOWN.0);
    assert_clean(&cfg);
}

#[test]
fn structure_refuses_a_fluid_of_another_protocol_version() {
    let cfg = unique_ipc_config("ver_f");
    let scfg = cfg.clone();
    let server = std::thread::spawn(move || serve(&scfg, EchoSolver::new(axisymmetric_arc(4))));
    let mut t = IpcClientTransport::connect(&cfg).unwrap();
    let hello = HandshakeHeader {
        magic: MAGIC,
        protocol_version: 7,
        len: 0,
    };
    let (h, bytes) = t.handshake(&hello).unwrap();
    assert_eq!(h.protocol_version, PROTOCOL_VERSION);
    assert_eq!(
        codec::decode_handshake(&bytes)
            .unwrap()
            .surface
            .node_count(),
        4
    );
    drop(t); // a raw transport sends no shutdown: the lingering structure sees us leave
    let err = server.join().unwrap().unwrap_err();
    let text = err.to_string();
    assert!(
        matches!(err, ProtocolError::VersionMismatch { theirs: 7, .. }),
        "{text}"
    );
    assert!(text.contains("fluid node 'bubblefsi-fluid'"), "{text}");
    assert_clean(&cfg);
}

#[test]
fn fluid_refuses_a_mesh_of_the_wrong_size_or_kind() {
    for (expect, what) in [
        (
            ClientExpectations {
                nodes: Some(11),
                geometry: None,
            },
            "sent a wetted surface of 10 nodes, the fluid expects 11",
        ),
        (
            ClientExpectations {
                nodes: None,
                geometry: Some(GeometryKind::ThreeDimensional),
            },
            "sent a Axisymmetric wetted surface, the fluid expects ThreeDimensional",
        ),
    ] {
        // In process.
        let t = LocalTransport::new(EchoSolver::new(axisymmetric_arc(10))).unwrap();
        let err = Client::connect(t, &expect).err().unwrap();
        assert!(err.to_string().contains(what), "{err}");
        // Over iceoryx2: the structure is told to shut down and ends cleanly.
        let cfg = unique_ipc_config("mesh");
        let scfg = cfg.clone();
        let server =
            std::thread::spawn(move || serve(&scfg, EchoSolver::new(axisymmetric_arc(10))));
        let t = IpcClientTransport::connect(&cfg).unwrap();
        let err = Client::connect(t, &expect).err().unwrap();
        assert!(err.to_string().contains(what), "{err}");
        if expect.nodes.is_some() {
            assert!(matches!(
                err,
                ProtocolError::MeshSize {
                    expected: 11,
                    got: 10,
                    ..
                }
            ));
        }
        assert_eq!(server.join().unwrap().unwrap().steps, 0);
        assert_clean(&cfg);
    }
}

#[test]
fn an_inconsistent_mesh_is_refused_before_serving() {
    let mut s = axisymmetric_arc(10);
    s.structure_node.pop();
    let err = LocalTransport::new(EchoSolver::new(s)).err().unwrap();
    assert!(
        err.to_string().contains("20 coordinates for 9 nodes"),
        "{err}"
    );
}

#[test]
fn two_simultaneous_runs_with_different_prefixes_do_not_interfere() {
    // Same service base name in both runs: only the domain prefix separates them.
    let mut a = unique_ipc_config("iso_a");
    let mut b = unique_ipc_config("iso_b");
    b.service_base = a.service_base.clone();
    a.initial_max_values = 1000;
    b.initial_max_values = 1000;
    let run = |cfg: protocol::IpcConfig, n: usize, seed: u64| {
        std::thread::spawn(move || {
            let scfg = cfg.clone();
            let server =
                std::thread::spawn(move || serve(&scfg, EchoSolver::new(axisymmetric_arc(n))));
            let t = IpcClientTransport::connect(&cfg).unwrap();
            let expect = ClientExpectations {
                nodes: Some(n),
                geometry: None,
            };
            let mut client = Client::connect(t, &expect).unwrap();
            for step in 0..200u64 {
                let p = bit_pattern_loads(n, seed + step);
                let r = client
                    .step(&StepRequest {
                        step,
                        time: 0.0,
                        dt: 1.0,
                        iteration: 0,
                        flags: StepFlags::NONE,
                        load_kind: LoadKind::Pressure,
                        loads: &p,
                    })
                    .unwrap();
                let (d, v, _) = echo_expected(&p);
                assert_bitwise("displacements", &r.displacements, &d);
                assert_bitwise("velocities", &r.velocities, &v);
            }
            client.shutdown().unwrap();
            assert_eq!(server.join().unwrap().unwrap().steps, 200);
            assert_clean(&cfg);
        })
    };
    let ta = run(a, 100, 1_000);
    let tb = run(b, 150, 2_000_000);
    ta.join().unwrap();
    tb.join().unwrap();
}
