use protocol::testing::*;
use protocol::*;

#[test]
fn smoke_threads() {
    let cfg = unique_ipc_config("smoke");
    let n = 1000;
    let c2 = cfg.clone();
    let server = std::thread::spawn(move || serve(&c2, EchoSolver::new(axisymmetric_arc(n))));
    let t = IpcClientTransport::connect(&cfg).unwrap();
    let mut client = Client::connect(
        t,
        &ClientExpectations {
            nodes: Some(n),
            geometry: None,
        },
    )
    .unwrap();
    let p = bit_pattern_loads(n, 1);
    let r = client
        .step(&StepRequest {
            step: 0,
            time: 0.0,
            dt: 1e-3,
            iteration: 0,
            flags: StepFlags::NONE,
            load_kind: LoadKind::Pressure,
            loads: &p,
        })
        .unwrap();
    let (d, v, _) = echo_expected(&p);
    assert!(r
        .displacements
        .iter()
        .zip(&d)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    assert!(r
        .velocities
        .iter()
        .zip(&v)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    println!("during: {:?}", protocol::ipc::leftovers(&cfg));
    client.shutdown().unwrap();
    println!("{:?}", server.join().unwrap());
    println!("after: {:?}", protocol::ipc::leftovers(&cfg));
}
