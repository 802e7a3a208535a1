//! Round trips over iceoryx2 between two threads and between two processes, for 100, 10^4
//! and 10^6 values, with bitwise-equal payloads; and the triangulated sphere through the
//! handshake.

use crate::common::{assert_bitwise, assert_clean, spawn_structure, wait_child};
use protocol::testing::{
    axisymmetric_arc, bit_pattern_loads, echo_expected, icosphere, unique_ipc_config, EchoSolver,
};
use protocol::{
    serve, Client, ClientExpectations, GeometryKind, IpcClientTransport, LoadKind, StepFlags,
    StepRequest,
};

const SIZES: [usize; 3] = [100, 10_000, 1_000_000];

fn exchange_steps<T: protocol::ClientTransport>(client: &mut Client<T>, n: usize, steps: u64) {
    for step in 0..steps {
        let p = bit_pattern_loads(n, step);
        let r = client
            .step(&StepRequest {
                step,
                time: step as f64 * 1e-4,
                dt: 1e-4,
                iteration: 0,
                flags: StepFlags::NONE,
                load_kind: LoadKind::Pressure,
                loads: &p,
            })
            .unwrap();
        let (d, v, _) = echo_expected(&p);
        assert_eq!((r.step, r.iteration), (step, 0));
        assert_bitwise("displacements", &r.displacements, &d);
        assert_bitwise("velocities", &r.velocities, &v);
        assert!(r.accelerations.is_none());
    }
}

#[test]
fn threads_round_trip_is_bitwise() {
    for n in SIZES {
        let mut cfg = unique_ipc_config("rt_threads");
        cfg.initial_max_values = 4 * n;
        let scfg = cfg.clone();
        let server = std::thread::spawn(move || serve(&scfg, EchoSolver::new(axisymmetric_arc(n))));
        let t = IpcClientTransport::connect(&cfg).unwrap();
        let expect = ClientExpectations {
            nodes: Some(n),
            geometry: Some(GeometryKind::Axisymmetric),
        };
        let mut client = Client::connect(t, &expect).unwrap();
        assert_eq!(client.handshake().surface, axisymmetric_arc(n));
        exchange_steps(&mut client, n, 3);
        client.shutdown().unwrap();
        let summary = server.join().unwrap().unwrap();
        assert_eq!(summary.steps, 3);
        assert_clean(&cfg);
    }
}

#[test]
fn processes_round_trip_is_bitwise() {
    for n in SIZES {
        let mut cfg = unique_ipc_config("rt_procs");
        cfg.initial_max_values = 4 * n;
        let child = spawn_structure(&cfg, &["--nodes", &n.to_string()]);
        let pid = child.id();
        let t = IpcClientTransport::connect(&cfg).unwrap();
        let mut client = Client::connect(t, &ClientExpectations::default()).unwrap();
        assert!(
            client.peer().contains(&format!("pid {pid}")),
            "peer named {}",
            client.peer()
        );
        assert_eq!(client.handshake().surface, axisymmetric_arc(n));
        exchange_steps(&mut client, n, 3);
        client.shutdown().unwrap();
        let (code, err) = wait_child(child);
        assert_eq!(code, Some(0), "peer stderr: {err}");
        assert!(err.contains("served 3 steps"), "peer stderr: {err}");
        assert_clean(&cfg);
    }
}

#[test]
fn triangulated_sphere_goes_through_the_handshake_intact() {
    let sphere = icosphere(0.5, 3);
    assert_eq!(sphere.node_count(), 642);
    assert_eq!(sphere.triangles.len(), 3 * 1280);
    sphere.validate().unwrap();
    let cfg = unique_ipc_config("sphere");
    let child = spawn_structure(&cfg, &["--sphere", "3"]);
    let t = IpcClientTransport::connect(&cfg).unwrap();
    let expect = ClientExpectations {
        nodes: Some(642),
        geometry: Some(GeometryKind::ThreeDimensional),
    };
    let mut client = Client::connect(t, &expect).unwrap();
    // The peer built a unit sphere; compare with the same mesh, bitwise.
    let want = icosphere(1.0, 3);
    let got = &client.handshake().surface;
    assert_eq!(got.triangles, want.triangles);
    assert_eq!(got.structure_node, want.structure_node);
    assert_eq!(got.symmetry_planes, want.symmetry_planes);
    assert_bitwise(
        "sphere coordinates",
        &got.node_coordinates_m,
        &want.node_coordinates_m,
    );
    // Every node is on the unit sphere.
    for x in got.node_coordinates_m.chunks(3) {
        assert!(((x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt() - 1.0).abs() < 1e-12);
    }
    // A 3D traction step: 3 values per node out, 3 per node and field back.
    let loads = bit_pattern_loads(3 * 642, 7);
    let r = client
        .step(&StepRequest {
            step: 0,
            time: 0.0,
            dt: 1e-5,
            iteration: 0,
            flags: StepFlags::NONE,
            load_kind: LoadKind::Traction,
            loads: &loads,
        })
        .unwrap();
    assert_eq!(r.displacements.len(), 3 * 642);
    let flip = |k: usize, x: f64| if k & 1 == 0 { x } else { -x };
    let want_d: Vec<f64> = loads
        .iter()
        .enumerate()
        .map(|(i, &x)| flip(i % 3, x))
        .collect();
    assert_bitwise("sphere displacements", &r.displacements, &want_d);
    client.shutdown().unwrap();
    assert_eq!(wait_child(child).0, Some(0));
    assert_clean(&cfg);
}
