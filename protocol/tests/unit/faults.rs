//! Faults: a structure killed with SIGKILL mid-exchange, a hung structure, a structure that
//! fails a step; afterwards nothing of the run remains in /dev/shm or the iceoryx2 root.

use std::time::{Duration, Instant};

use crate::common::{assert_clean, spawn_structure, wait_child};
use protocol::testing::{bit_pattern_loads, unique_ipc_config};
use protocol::{
    Client, ClientExpectations, IpcClientTransport, LoadKind, ProtocolError, StepFlags, StepRequest,
};

fn request(step: u64, loads: &[f64]) -> StepRequest<'_> {
    StepRequest {
        step,
        time: step as f64 * 1e-4,
        dt: 1e-4,
        iteration: 0,
        flags: StepFlags::NONE,
        load_kind: LoadKind::Pressure,
        loads,
    }
}

#[test]
fn killed_structure_is_detected_and_named_within_2_s() {
    let cfg = unique_ipc_config("kill");
    let mut child = spawn_structure(&cfg, &["--nodes", "1000", "--mode", "hang:2"]);
    let pid = child.id();
    let t = IpcClientTransport::connect(&cfg).unwrap();
    let mut client = Client::connect(t, &ClientExpectations::default()).unwrap();
    let p = bit_pattern_loads(1000, 0);
    client.step(&request(0, &p)).unwrap();
    client.step(&request(1, &p)).unwrap();
    // Step 2 hangs in the peer; kill it while we wait for the reply.
    let killer = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(300));
        let at = Instant::now();
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        at
    });
    let err = client.step(&request(2, &p)).unwrap_err();
    let noticed = Instant::now();
    let killed_at = killer.join().unwrap();
    let latency = noticed.duration_since(killed_at);
    println!("kill detected after {latency:?}: {err}");
    assert!(
        latency < Duration::from_secs(2),
        "detected after {latency:?}"
    );
    match &err {
        ProtocolError::PeerDied { peer, .. } => {
            assert!(peer.contains(&format!("pid {pid}")), "{peer}");
            assert!(peer.contains("protocol-test-structure"), "{peer}");
        }
        e => panic!("expected PeerDied, got {e}"),
    }
    assert!(err.to_string().contains("died"), "{err}");
    drop(client);
    assert_clean(&cfg);
}

#[test]
fn hung_structure_hits_the_step_timeout() {
    let mut cfg = unique_ipc_config("hang");
    cfg.step_timeout = Duration::from_millis(800);
    let mut child = spawn_structure(&cfg, &["--nodes", "100", "--mode", "hang:1"]);
    let t = IpcClientTransport::connect(&cfg).unwrap();
    let mut client = Client::connect(t, &ClientExpectations::default()).unwrap();
    let p = bit_pattern_loads(100, 0);
    client.step(&request(0, &p)).unwrap();
    let start = Instant::now();
    let err = client.step(&request(1, &p)).unwrap_err();
    let waited = start.elapsed();
    println!("timed out after {waited:?}: {err}");
    assert!(
        matches!(err, ProtocolError::StepTimeout { step: 1, .. }),
        "expected StepTimeout, got {err}"
    );
    assert!(waited >= Duration::from_millis(800) && waited < Duration::from_millis(1500));
    assert!(
        err.to_string().contains("alive but did not answer step 1"),
        "{err}"
    );
    // The hung process is then killed (what a driver would do); our drop cleans up after it.
    child.kill().unwrap();
    child.wait().unwrap();
    drop(client);
    assert_clean(&cfg);
}

#[test]
fn solver_failure_is_an_error_reply_and_the_session_goes_on() {
    let cfg = unique_ipc_config("fail");
    let child = spawn_structure(&cfg, &["--nodes", "50", "--mode", "fail:1"]);
    let t = IpcClientTransport::connect(&cfg).unwrap();
    let mut client = Client::connect(t, &ClientExpectations::default()).unwrap();
    let p = bit_pattern_loads(50, 0);
    client.step(&request(0, &p)).unwrap();
    let err = client.step(&request(1, &p)).unwrap_err();
    match &err {
        ProtocolError::PeerError {
            step: 1, message, ..
        } => assert!(message.contains("scripted failure at step 1"), "{message}"),
        e => panic!("expected PeerError, got {e}"),
    }
    client.step(&request(2, &p)).unwrap();
    client.shutdown().unwrap();
    let (code, err) = wait_child(child);
    assert_eq!(code, Some(0), "{err}");
    assert_clean(&cfg);
}

#[test]
fn no_structure_is_a_connect_timeout() {
    let mut cfg = unique_ipc_config("nopeer");
    cfg.connect_timeout = Duration::from_millis(300);
    let err = IpcClientTransport::connect(&cfg).err().unwrap();
    assert!(matches!(err, ProtocolError::ConnectTimeout { .. }), "{err}");
    assert!(
        err.to_string().contains("no structure server appeared"),
        "{err}"
    );
    assert_clean(&cfg);
}

#[test]
fn clean_domain_removes_what_a_crash_without_survivor_left() {
    let cfg = unique_ipc_config("orphan");
    let mut child = spawn_structure(&cfg, &["--nodes", "100"]);
    // Wait until the structure has created its services, then kill it: nobody survives.
    let start = Instant::now();
    while protocol::ipc::leftovers(&cfg).len() < 10 {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "the peer created nothing"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(100));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!protocol::ipc::leftovers(&cfg).is_empty());
    assert_eq!(protocol::ipc::clean_domain(&cfg).unwrap(), 1);
    assert_clean(&cfg);
}
