//! The in-process and the iceoryx2 transports give identical results for the same scripted
//! exchange (initial loads, implicit coupling with checkpoints, a traction step, error
//! replies).

use crate::common::assert_clean;
use protocol::testing::{axisymmetric_arc, bit_pattern_loads, unique_ipc_config, EchoSolver};
use protocol::{
    serve, Client, ClientExpectations, ClientTransport, IpcClientTransport, LoadKind,
    LocalTransport, ProtocolError, StepFlags, StepReply, StepRequest,
};

const NODES: usize = 200;

fn solver() -> EchoSolver {
    let mut s = EchoSolver::new(axisymmetric_arc(NODES));
    s.accelerations = true;
    s.count_in_reply = true;
    s
}

/// What one scripted request gave: a reply, or the structure's error message.
#[derive(Debug, PartialEq)]
enum Outcome {
    Reply(Vec<u64>),
    Error(String),
}

fn bits(r: &StepReply) -> Vec<u64> {
    let mut v = vec![r.step, r.iteration as u64];
    v.extend(r.displacements.iter().map(|x| x.to_bits()));
    v.extend(r.velocities.iter().map(|x| x.to_bits()));
    v.extend(
        r.accelerations
            .as_ref()
            .unwrap()
            .iter()
            .map(|x| x.to_bits()),
    );
    v
}

fn script<T: ClientTransport>(client: &mut Client<T>) -> Vec<Outcome> {
    let mut out = Vec::new();
    let mut record = |r: Result<StepReply, ProtocolError>| {
        out.push(match r {
            Ok(r) => Outcome::Reply(bits(&r)),
            Err(ProtocolError::PeerError { message, .. }) => Outcome::Error(message),
            Err(e) => panic!("transport failure: {e}"),
        })
    };
    let p0 = bit_pattern_loads(NODES, 99);
    // A restore before any checkpoint is refused with an error reply.
    record(client.step(&StepRequest {
        step: 0,
        time: 0.0,
        dt: 1e-3,
        iteration: 0,
        flags: StepFlags::RESTORE_CHECKPOINT,
        load_kind: LoadKind::Pressure,
        loads: &p0,
    }));
    // Initial loads combined with another flag are refused; alone they are answered.
    let pi = bit_pattern_loads(NODES, 77);
    for flags in [
        StepFlags::INITIAL_LOADS | StepFlags::WRITE_CHECKPOINT,
        StepFlags::INITIAL_LOADS,
    ] {
        record(client.step(&StepRequest {
            step: 0,
            time: 0.0,
            dt: 1e-3,
            iteration: 0,
            flags,
            load_kind: LoadKind::Pressure,
            loads: &pi,
        }));
    }
    for step in 0..5u64 {
        for iteration in 0..3u32 {
            let flags = if iteration == 0 {
                StepFlags::WRITE_CHECKPOINT
                    | if step > 0 {
                        StepFlags::CONVERGED
                    } else {
                        StepFlags::NONE
                    }
            } else {
                StepFlags::RESTORE_CHECKPOINT
            };
            let p = bit_pattern_loads(NODES, 10 * step + iteration as u64);
            record(client.step(&StepRequest {
                step,
                time: step as f64 * 1e-3,
                dt: 1e-3,
                iteration,
                flags,
                load_kind: LoadKind::Pressure,
                loads: &p,
            }));
        }
    }
    // Initial loads after the first advance are refused.
    record(client.step(&StepRequest {
        step: 0,
        time: 0.0,
        dt: 1e-3,
        iteration: 0,
        flags: StepFlags::INITIAL_LOADS,
        load_kind: LoadKind::Pressure,
        loads: &pi,
    }));
    // An out-of-order request is refused.
    record(client.step(&StepRequest {
        step: 1,
        time: 0.0,
        dt: 1e-3,
        iteration: 0,
        flags: StepFlags::NONE,
        load_kind: LoadKind::Pressure,
        loads: &p0,
    }));
    // An explicit traction step (2 components per node) without checkpoints.
    let t = bit_pattern_loads(2 * NODES, 5);
    record(client.step(&StepRequest {
        step: 5,
        time: 5e-3,
        dt: 1e-3,
        iteration: 0,
        flags: StepFlags::CONVERGED,
        load_kind: LoadKind::Traction,
        loads: &t,
    }));
    out
}

#[test]
fn in_process_and_iceoryx2_agree_bitwise() {
    // In process.
    let mut local = Client::connect(
        LocalTransport::new(solver()).unwrap(),
        &ClientExpectations::default(),
    )
    .unwrap();
    let local_outcomes = script(&mut local);
    let local_handshake = local.handshake().clone();
    let local_solver = local.shutdown().unwrap().into_solver();

    // Over iceoryx2, the structure in another thread.
    let cfg = unique_ipc_config("equiv");
    let scfg = cfg.clone();
    let server = std::thread::spawn(move || {
        let mut s = solver();
        let summary = serve(&scfg, &mut s).unwrap();
        (summary, s)
    });
    let t = IpcClientTransport::connect(&cfg).unwrap();
    let mut ipc = Client::connect(t, &ClientExpectations::default()).unwrap();
    assert_eq!(ipc.handshake(), &local_handshake);
    let ipc_outcomes = script(&mut ipc);
    ipc.shutdown().unwrap();
    let (summary, served) = server.join().unwrap();
    assert_clean(&cfg);

    assert_eq!(local_outcomes.len(), 21);
    // The initial-loads reply is the echo of its loads with the counter still at 0.
    let (d, v, a) = protocol::testing::echo_expected(&bit_pattern_loads(NODES, 77));
    let mut want = vec![0u64, 0];
    want.extend(d.iter().chain(&v).chain(&a).map(|x| x.to_bits()));
    assert_eq!(local_outcomes[2], Outcome::Reply(want));
    assert_eq!(local_outcomes, ipc_outcomes);
    let errors: Vec<_> = local_outcomes
        .iter()
        .filter_map(|o| match o {
            Outcome::Error(m) => Some(m.as_str()),
            _ => None,
        })
        .collect();
    assert_eq!(errors.len(), 4, "{errors:?}");
    assert!(
        errors[0].contains("no checkpoint was written"),
        "{}",
        errors[0]
    );
    assert!(
        errors[1].contains("can be combined only with added-mass"),
        "{}",
        errors[1]
    );
    assert!(
        errors[2].contains("initial-loads after the first advance"),
        "{}",
        errors[2]
    );
    assert!(
        errors[3].contains("does not follow step 4 iteration 2"),
        "{}",
        errors[3]
    );
    // 15 implicit iterations + 1 traction step advanced; the CONVERGED flags reached the
    // solver once per window, the shutdown's for the last step.
    assert_eq!(summary.steps, 16);
    assert_eq!(served.converged, vec![0, 1, 2, 3, 4, 5]);
    // Restores rolled the counter back: 5 windows keep one advance each, plus the traction
    // step.
    assert_eq!(served.counter, 6);
    assert_eq!(served.advances, 16);
    assert_eq!(served.initial_loads, 1);
    assert_eq!(local_solver.initial_loads, 1);
    assert_eq!(local_solver.converged, served.converged);
    assert_eq!(local_solver.counter, served.counter);
    assert_eq!(local_solver.advances, served.advances);
}
