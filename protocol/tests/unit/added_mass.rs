//! The added-mass operator on the wire (`StepFlags::ADDED_MASS`, capability `added-mass`):
//! it reaches a solver that declared it intact and split from the loads, in process and over
//! iceoryx2; the client refuses to send it to a structure that did not declare it, and the
//! structure side refuses a request that carries it without the capability.

use crate::common::assert_clean;
use protocol::testing::{axisymmetric_arc, unique_ipc_config, EchoSolver};
use protocol::wire::{self, StepRequestHeader};
use protocol::{
    serve, Client, ClientExpectations, ClientTransport, IpcClientTransport, Kinematics, LoadKind,
    LocalTransport, ProtocolError, SolverError, StepFlags, StepInput, StepRequest, StructureSolver,
    WettedSurface, CAP_ADDED_MASS, PROTOCOL_VERSION,
};

/// Replies with the sums of each operator row as displacements and the loads as velocities,
/// so that the test sees what arrived.
struct OperatorProbe {
    surface: WettedSurface,
}

impl OperatorProbe {
    fn write(&self, input: &StepInput<'_>, out: &mut Kinematics<'_>) -> Result<(), SolverError> {
        let n = self.surface.node_count();
        let op = input.added_mass.ok_or("no operator")?;
        if input.loads.len() != n || op.len() != n * 2 * n {
            return Err(
                format!("{} loads, {} operator values", input.loads.len(), op.len()).into(),
            );
        }
        for i in 0..n {
            let row: f64 = op[i * 2 * n..(i + 1) * 2 * n].iter().sum();
            out.displacements[2 * i] = row;
            out.displacements[2 * i + 1] = op[i * 2 * n];
            out.velocities[2 * i] = input.loads[i];
            out.velocities[2 * i + 1] = 0.0;
            if let Some(a) = out.accelerations.as_deref_mut() {
                a[2 * i] = 0.0;
                a[2 * i + 1] = 0.0;
            }
        }
        Ok(())
    }
}

impl StructureSolver for OperatorProbe {
    fn wetted_surface(&self) -> WettedSurface {
        self.surface.clone()
    }
    fn provides_accelerations(&self) -> bool {
        true
    }
    fn capabilities(&self) -> Vec<String> {
        vec![CAP_ADDED_MASS.into()]
    }
    fn advance(
        &mut self,
        input: &StepInput<'_>,
        out: &mut Kinematics<'_>,
    ) -> Result<(), SolverError> {
        self.write(input, out)
    }
    fn initial_loads(
        &mut self,
        input: &StepInput<'_>,
        out: &mut Kinematics<'_>,
    ) -> Result<(), SolverError> {
        self.write(input, out)
    }
    fn checkpoint(&mut self) -> Result<(), SolverError> {
        Ok(())
    }
    fn restore(&mut self) -> Result<(), SolverError> {
        Ok(())
    }
}

/// Loads followed by an operator with entries i + j / 1000 (row i, column j).
fn payload(n: usize) -> Vec<f64> {
    let mut v: Vec<f64> = (0..n).map(|i| 1e5 + i as f64).collect();
    for i in 0..n {
        for j in 0..2 * n {
            v.push(i as f64 + j as f64 / 1000.0);
        }
    }
    v
}

fn check_reply<T: ClientTransport>(client: &mut Client<T>, n: usize, flags: StepFlags) {
    assert!(client.accepts_added_mass());
    let p = payload(n);
    let r = client
        .step(&StepRequest {
            step: 0,
            time: 0.0,
            dt: 1e-4,
            iteration: 0,
            flags: flags | StepFlags::ADDED_MASS,
            load_kind: LoadKind::Pressure,
            loads: &p,
        })
        .unwrap();
    for i in 0..n {
        let expected: f64 = (0..2 * n).map(|j| i as f64 + j as f64 / 1000.0).sum();
        assert_eq!(r.displacements[2 * i], expected);
        assert_eq!(r.displacements[2 * i + 1], i as f64);
        assert_eq!(r.velocities[2 * i], 1e5 + i as f64);
    }
}

#[test]
fn operator_reaches_a_solver_that_declared_it() {
    let n = 65;
    let t = LocalTransport::new(OperatorProbe {
        surface: axisymmetric_arc(n),
    })
    .unwrap();
    let mut client = Client::connect(t, &ClientExpectations::default()).unwrap();
    // with the initial loads too
    check_reply(&mut client, n, StepFlags::INITIAL_LOADS);
    client.shutdown().unwrap();

    // over iceoryx2, with a payload larger than the service's initial slice
    let mut cfg = unique_ipc_config("added_mass");
    cfg.initial_max_values = 4 * n;
    let scfg = cfg.clone();
    let server = std::thread::spawn(move || {
        serve(
            &scfg,
            OperatorProbe {
                surface: axisymmetric_arc(n),
            },
        )
    });
    let t = IpcClientTransport::connect(&cfg).unwrap();
    let mut client = Client::connect(t, &ClientExpectations::default()).unwrap();
    check_reply(&mut client, n, StepFlags::WRITE_CHECKPOINT);
    client.shutdown().unwrap();
    server.join().unwrap().unwrap();
    assert_clean(&cfg);
}

#[test]
fn operator_is_refused_without_the_capability() {
    let n = 8;
    let mut echo = EchoSolver::new(axisymmetric_arc(n));
    echo.accelerations = true;
    let t = LocalTransport::new(echo).unwrap();
    let mut client = Client::connect(t, &ClientExpectations::default()).unwrap();
    assert!(!client.accepts_added_mass());
    let p = payload(n);
    let err = client
        .step(&StepRequest {
            step: 0,
            time: 0.0,
            dt: 1e-4,
            iteration: 0,
            flags: StepFlags::ADDED_MASS,
            load_kind: LoadKind::Pressure,
            loads: &p,
        })
        .unwrap_err();
    assert!(
        matches!(&err, ProtocolError::Malformed(m) if m.contains(CAP_ADDED_MASS)),
        "{err}"
    );
    // a raw request with the flag, past the client's check, gets an error reply
    let _ = client.abort().unwrap();
    let mut echo = EchoSolver::new(axisymmetric_arc(n));
    echo.accelerations = true;
    let mut t2 = LocalTransport::new(echo).unwrap();
    let header = StepRequestHeader {
        magic: wire::MAGIC,
        protocol_version: PROTOCOL_VERSION,
        step: 0,
        time: 0.0,
        dt: 1e-4,
        iteration: 0,
        flags: StepFlags::ADDED_MASS.0,
        load_kind: LoadKind::Pressure.code(),
        components: 1,
        len: p.len() as u64,
    };
    let mut status = None;
    let mut text = String::new();
    t2.exchange(&header, &p, &mut |rh, payload| {
        status = Some(rh.status);
        text = wire::unpack_message(payload, rh.message_len as usize);
        Ok(())
    })
    .unwrap();
    assert_eq!(status, Some(wire::STATUS_ERROR));
    assert!(text.contains("added-mass"), "{text}");
}
