//! The Python structure peer (`protocol/examples/python/mass_spring_structure.py`, written from
//! `docs/PROTOCOL.md` alone) against the Rust fluid client over iceoryx2: a scripted exchange
//! of 50 coupling windows (explicit windows, implicit windows with restored iterations,
//! pressures and tractions) compared with the same model integrated here, error replies for
//! invalid requests, a protocol-version refusal, the fluid leaving, the peer killed, the
//! round-trip time; afterwards nothing of the run remains in /dev/shm or the iceoryx2 root.
//!
//! Needs `python3` with `iceoryx2==0.10.0` and `numpy` (`.ci/run` installs them). Without them
//! the tests fail when `CI` is set and print a skip message and pass otherwise.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{assert_clean, wait_child};
use protocol::testing::unique_ipc_config;
use protocol::wire::{
    self, HandshakeHeader, StepReplyHeader, StepRequestHeader, MAGIC, STATUS_ERROR, STATUS_OK,
    STATUS_SHUTDOWN_ACK,
};
use protocol::{
    codec, Client, ClientExpectations, ClientTransport, GeometryKind, IpcClientTransport,
    IpcConfig, LoadKind, ProtocolError, StepFlags, StepRequest, CAP_ACCELERATIONS, CAP_CHECKPOINT,
    CAP_TRACTIONS, PROTOCOL_VERSION,
};

pub(crate) fn script() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/python/mass_spring_structure.py")
}

/// Whether python3 with iceoryx2 0.10.0 and numpy is available; panics when it is not and
/// `CI` is set.
pub(crate) fn python_available() -> bool {
    let probe = Command::new("python3")
        .args([
            "-c",
            "import importlib.metadata as m, iceoryx2, numpy; \
             assert m.version('iceoryx2') == '0.10.0', m.version('iceoryx2')",
        ])
        .stdin(Stdio::null())
        .output();
    let problem = match probe {
        Ok(o) if o.status.success() => return true,
        Ok(o) => format!(
            "python3 cannot import iceoryx2 0.10.0 and numpy: {}",
            String::from_utf8_lossy(&o.stderr).trim()
        ),
        Err(e) => format!("python3 not found: {e}"),
    };
    if std::env::var_os("CI").is_some() {
        panic!("{problem} (CI is set: `python3 -m pip install iceoryx2==0.10.0 numpy`)");
    }
    eprintln!("SKIPPED: {problem}");
    false
}

/// The model parameters of a session (passed to the peer and used by the Rust model).
#[derive(Clone, Copy, Debug)]
struct Params {
    nodes: usize,
    radius: f64,
    mass: f64,
    stiffness: f64,
    damping: f64,
    u0: f64,
    v0: f64,
    initial_force: f64,
}

impl Params {
    fn args(&self) -> Vec<String> {
        let mut a = vec![];
        for (k, v) in [
            ("--radius", self.radius),
            ("--mass", self.mass),
            ("--stiffness", self.stiffness),
            ("--damping", self.damping),
            ("--u0", self.u0),
            ("--v0", self.v0),
            ("--initial-force", self.initial_force),
        ] {
            // `--k=v`: argparse would take a negative value for an option.
            a.push(format!("{k}={v:e}"));
        }
        a.push("--nodes".into());
        a.push(self.nodes.to_string());
        a
    }
}

const DEFAULT: Params = Params {
    nodes: 21,
    radius: 0.5,
    mass: 2.0,
    stiffness: 3.0e3,
    damping: 1.5,
    u0: 1.0e-3,
    v0: -0.02,
    initial_force: 0.7,
};

fn spawn_peer(cfg: &IpcConfig, params: &Params, extra: &[&str]) -> Child {
    Command::new("python3")
        .arg(script())
        .args(["--prefix", &cfg.prefix, "--service", &cfg.service_base])
        .args(["--slice-ms", &cfg.slice.as_millis().to_string()])
        .args(["--idle-timeout-s", "60", "--connect-timeout-s", "20"])
        .args(params.args())
        .args(extra)
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn python3 mass_spring_structure.py")
}

/// Connects to the peer; if it does not come up, shows why.
fn connect(cfg: &IpcConfig, child: &mut Child) -> IpcClientTransport {
    match IpcClientTransport::connect(cfg) {
        Ok(t) => t,
        Err(e) => {
            let _ = child.kill();
            let _ = child.wait();
            let mut err = String::new();
            if let Some(mut s) = child.stderr.take() {
                use std::io::Read;
                let _ = s.read_to_string(&mut err);
            }
            panic!("cannot connect to the Python peer: {e}; its stderr: {err}");
        }
    }
}

/// The peer's model, integrated the same way (see the script's docstring for the formulas).
#[derive(Clone, Debug)]
struct Model {
    r: Vec<f64>,
    z: Vec<f64>,
    m: f64,
    k: f64,
    c: f64,
    u: f64,
    v: f64,
    a: f64,
    saved: Option<(f64, f64, f64)>,
}

impl Model {
    fn new(coords: &[f64], p: &Params) -> Self {
        let r = coords.iter().step_by(2).copied().collect();
        let z = coords.iter().skip(1).step_by(2).copied().collect();
        Self {
            r,
            z,
            m: p.mass,
            k: p.stiffness,
            c: p.damping,
            u: p.u0,
            v: p.v0,
            a: (p.initial_force - p.damping * p.v0 - p.stiffness * p.u0) / p.mass,
            saved: None,
        }
    }

    /// Axial force of nodal loads interpolated linearly per segment, integrated exactly over
    /// the surface of revolution; segments summed in order.
    fn force(&self, kind: LoadKind, loads: &[f64]) -> f64 {
        // The load on the axial direction: pressures, or the z component of tractions.
        let f: Vec<f64> = match kind {
            LoadKind::Pressure => loads.to_vec(),
            LoadKind::Traction => loads.iter().skip(1).step_by(2).copied().collect(),
        };
        let mut s = 0.0;
        for ((r, z), f) in self.r.windows(2).zip(self.z.windows(2)).zip(f.windows(2)) {
            let (ra, rb, fa, fb) = (r[0], r[1], f[0], f[1]);
            let dr = rb - ra;
            let w = match kind {
                LoadKind::Pressure => dr,
                LoadKind::Traction => {
                    let dz = z[1] - z[0];
                    (dr * dr + dz * dz).sqrt()
                }
            };
            s += w * (2.0 * fa * ra + fa * rb + fb * ra + 2.0 * fb * rb);
        }
        match kind {
            LoadKind::Pressure => -(2.0 * std::f64::consts::PI) * s / 6.0,
            LoadKind::Traction => (2.0 * std::f64::consts::PI) * s / 6.0,
        }
    }

    /// Newmark average acceleration (beta 1/4, gamma 1/2), loads at the end of the step.
    fn advance(&mut self, dt: f64, f: f64) {
        let (m, k, c) = (self.m, self.k, self.c);
        let a0 = 4.0 / (dt * dt);
        let a1 = 2.0 / dt;
        let a2 = 4.0 / dt;
        let k_eff = k + a0 * m + a1 * c;
        let f_eff = f + m * (a0 * self.u + a2 * self.v + self.a) + c * (a1 * self.u + self.v);
        let u = f_eff / k_eff;
        let a = a0 * (u - self.u) - a2 * self.v - self.a;
        let v = self.v + (dt / 2.0) * (self.a + a);
        (self.u, self.v, self.a) = (u, v, a);
    }
}

fn assert_close(what: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{what}: lengths differ");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= 1e-8 * w.abs(),
            "{what}: value {i} is {g:e}, the Rust model gives {w:e}"
        );
    }
}

/// Per node (0, x): the rigid axial body's field.
fn axial(n: usize, x: f64) -> Vec<f64> {
    (0..n).flat_map(|_| [0.0, x]).collect()
}

fn half_circle(n: usize, radius: f64) -> Vec<f64> {
    (0..n)
        .flat_map(|i| {
            let t = std::f64::consts::PI * i as f64 / (n - 1) as f64;
            let r = if i == 0 || i == n - 1 {
                0.0
            } else {
                radius * t.sin()
            };
            [r, radius * t.cos()]
        })
        .collect()
}

/// Pressures: an ambient part (no net force on the closed body) and a part that pushes
/// the body down, varying in time and with the iteration.
fn pressures(z: &[f64], t: f64, scale: f64) -> Vec<f64> {
    z.iter()
        .map(|&zi| 1.0e5 + scale * 2.0e3 * (40.0 * t).sin() * (1.0 + zi))
        .collect()
}

/// Tractions (t_r, t_z) per node.
fn tractions(z: &[f64], t: f64, scale: f64) -> Vec<f64> {
    z.iter()
        .flat_map(|&zi| [3.0e2 * zi, scale * 1.5e3 * (25.0 * t).cos() * (0.5 - zi)])
        .collect()
}

#[test]
fn python_peer_matches_the_rust_model_over_50_windows() {
    if !python_available() {
        return;
    }
    let cfg = unique_ipc_config("py_model");
    let out = std::env::temp_dir().join(format!("{}converged.txt", cfg.prefix));
    let p = DEFAULT;
    let mut child = spawn_peer(&cfg, &p, &["--output", out.to_str().unwrap()]);
    let t = connect(&cfg, &mut child);
    let expect = ClientExpectations {
        nodes: Some(p.nodes),
        geometry: Some(GeometryKind::Axisymmetric),
    };
    let mut client = Client::connect(t, &expect).unwrap();
    let hs = client.handshake().clone();
    for cap in [CAP_ACCELERATIONS, CAP_CHECKPOINT, CAP_TRACTIONS] {
        assert!(
            hs.has_capability(cap),
            "missing {cap}: {:?}",
            hs.capabilities
        );
    }
    let coords = &hs.surface.node_coordinates_m;
    for (got, want) in coords.iter().zip(half_circle(p.nodes, p.radius)) {
        assert!((got - want).abs() <= 1e-15, "{got} != {want}");
    }
    assert_eq!(hs.surface.segments.len(), 2 * (p.nodes - 1));
    assert!(
        client.peer().contains("bubblefsi-structure"),
        "{}",
        client.peer()
    );
    assert!(client.peer().contains("python"), "{}", client.peer());
    let n = p.nodes;
    let z: Vec<f64> = coords.iter().skip(1).step_by(2).copied().collect();
    let mut model = Model::new(coords, &p);

    // A restore before any checkpoint is refused and changes nothing.
    let p0 = pressures(&z, 0.0, 1.0);
    let bad = StepRequest {
        step: 0,
        time: 0.0,
        dt: 1e-3,
        iteration: 0,
        flags: StepFlags::RESTORE_CHECKPOINT,
        load_kind: LoadKind::Pressure,
        loads: &p0,
    };
    match client.step(&bad) {
        Err(ProtocolError::PeerError { message, .. }) => {
            assert!(message.contains("no checkpoint"), "{message}")
        }
        r => panic!("expected an error reply, got {r:?}"),
    }

    // Flag 16 (INITIAL_LOADS, PROTOCOL.md section 4): the loads at t = 0 give the consistent
    // initial acceleration; nothing advances and the reply holds the initial state. A second
    // one is refused.
    let initial_loads = StepFlags(16);
    let init = StepRequest {
        flags: initial_loads,
        ..bad
    };
    let reply = client.step(&init).unwrap();
    model.a =
        (model.force(LoadKind::Pressure, &p0) - model.c * model.v - model.k * model.u) / model.m;
    assert_close(
        "initial displacements",
        &reply.displacements,
        &axial(n, model.u),
    );
    assert_close("initial velocities", &reply.velocities, &axial(n, model.v));
    assert_close(
        "initial accelerations",
        reply.accelerations.as_deref().unwrap(),
        &axial(n, model.a),
    );
    match client.step(&init) {
        Err(ProtocolError::PeerError { message, .. }) => {
            assert!(message.contains("initial-loads sent twice"), "{message}")
        }
        r => panic!("expected an error reply, got {r:?}"),
    }

    let dt = 1e-3;
    let mut exchanges = 0;
    let mut committed = vec![];
    for k in 0..50u64 {
        let time = k as f64 * dt;
        let traction = k % 5 == 3;
        let implicit = k % 3 != 0;
        let iterations = if implicit { 1 + (k % 4) as u32 } else { 1 };
        for it in 0..iterations {
            let mut flags = StepFlags::NONE;
            if k > 0 && it == 0 {
                flags = flags | StepFlags::CONVERGED;
            }
            if implicit {
                flags = flags
                    | if it == 0 {
                        StepFlags::WRITE_CHECKPOINT
                    } else {
                        StepFlags::RESTORE_CHECKPOINT
                    };
            }
            let scale = 1.0 + 0.25 * it as f64;
            let (kind, loads) = if traction {
                (LoadKind::Traction, tractions(&z, time + dt, scale))
            } else {
                (LoadKind::Pressure, pressures(&z, time + dt, scale))
            };
            if flags.contains(StepFlags::RESTORE_CHECKPOINT) {
                (model.u, model.v, model.a) = model.saved.unwrap();
            }
            if flags.contains(StepFlags::WRITE_CHECKPOINT) {
                model.saved = Some((model.u, model.v, model.a));
            }
            let f = model.force(kind, &loads);
            model.advance(dt, f);
            let reply = client
                .step(&StepRequest {
                    step: k,
                    time,
                    dt,
                    iteration: it,
                    flags,
                    load_kind: kind,
                    loads: &loads,
                })
                .unwrap();
            exchanges += 1;
            assert_eq!((reply.step, reply.iteration), (k, it));
            let what = format!("step {k} iteration {it}");
            assert_close(
                &format!("{what} displacements"),
                &reply.displacements,
                &axial(n, model.u),
            );
            assert_close(
                &format!("{what} velocities"),
                &reply.velocities,
                &axial(n, model.v),
            );
            assert_close(
                &format!("{what} accelerations"),
                reply.accelerations.as_deref().expect("accelerations"),
                &axial(n, model.a),
            );
            if it + 1 == iterations {
                committed.push((k, model.u));
            }
        }
        if k == 20 {
            // An iteration that does not follow the previous one is refused; the session
            // goes on from the unchanged state.
            let again = pressures(&z, time + dt, 1.0);
            let stale = StepRequest {
                step: k,
                time,
                dt,
                iteration: 0,
                flags: StepFlags::NONE,
                load_kind: LoadKind::Pressure,
                loads: &again,
            };
            match client.step(&stale) {
                Err(ProtocolError::PeerError { message, .. }) => {
                    assert!(message.contains("does not follow"), "{message}")
                }
                r => panic!("expected an error reply, got {r:?}"),
            }
        }
    }
    assert!(exchanges > 50, "{exchanges}");
    assert!(
        model.u.abs() > 1e-4,
        "the scripted loads should move the body: u = {}",
        model.u
    );
    let transport = client.shutdown().unwrap();
    drop(transport);
    let (code, err) = wait_child(child);
    assert_eq!(code, Some(0), "peer stderr: {err}");
    assert_clean(&cfg);

    // CONVERGED committed every window once, the last one with the shutdown.
    let text = std::fs::read_to_string(&out).unwrap();
    let _ = std::fs::remove_file(&out);
    let lines: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(lines.len(), committed.len(), "{text}");
    for (line, (k, u)) in lines.iter().zip(&committed) {
        let f: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(f[0].parse::<u64>().unwrap(), *k, "{line}");
        let got: f64 = f[2].parse().unwrap();
        assert!((got - u).abs() <= 1e-8 * u.abs(), "{line}: u = {u:e}");
    }
}

fn step_header(
    step: u64,
    iteration: u32,
    flags: u32,
    components: u32,
    len: u64,
) -> StepRequestHeader {
    StepRequestHeader {
        magic: MAGIC,
        protocol_version: PROTOCOL_VERSION,
        step,
        time: step as f64 * 1e-3,
        dt: 1e-3,
        iteration,
        flags,
        load_kind: LoadKind::Pressure.code(),
        components,
        len,
    }
}

/// Sends one raw request and returns the reply header and payload.
fn exchange(
    t: &mut IpcClientTransport,
    h: &StepRequestHeader,
    loads: &[f64],
) -> (StepReplyHeader, Vec<f64>) {
    let mut got = None;
    t.exchange(h, loads, &mut |rh, payload| {
        got = Some((*rh, payload.to_vec()));
        Ok(())
    })
    .unwrap();
    got.unwrap()
}

fn expect_error(t: &mut IpcClientTransport, h: &StepRequestHeader, loads: &[f64], needle: &str) {
    let (rh, payload) = exchange(t, h, loads);
    assert_eq!(rh.magic, MAGIC);
    assert_eq!(rh.status, STATUS_ERROR, "{rh:?}");
    assert_eq!((rh.step, rh.iteration), (h.step, h.iteration));
    assert_eq!(rh.protocol_version, PROTOCOL_VERSION);
    assert_eq!(
        rh.len as usize,
        wire::message_words(rh.message_len as usize)
    );
    assert_eq!(payload.len(), rh.len as usize);
    let message = wire::unpack_message(&payload, rh.message_len as usize);
    assert!(message.contains(needle), "'{message}' lacks '{needle}'");
}

#[test]
fn python_peer_answers_invalid_requests_with_error_replies() {
    if !python_available() {
        return;
    }
    let cfg = unique_ipc_config("py_err");
    let p = Params {
        nodes: 7,
        ..DEFAULT
    };
    let mut child = spawn_peer(&cfg, &p, &["--fail-at-step", "1"]);
    let mut t = connect(&cfg, &mut child);
    let hello = HandshakeHeader {
        magic: MAGIC,
        protocol_version: PROTOCOL_VERSION,
        len: 0,
    };
    let (hh, bytes) = t.handshake(&hello).unwrap();
    assert_eq!((hh.magic, hh.protocol_version), (MAGIC, PROTOCOL_VERSION));
    assert_eq!(hh.len as usize, bytes.len());
    // The hand-written Python encoder is byte-exact with bincode.
    let hs = codec::decode_handshake(&bytes).unwrap();
    assert_eq!(codec::encode_handshake(&hs).unwrap(), bytes);
    hs.surface.validate().unwrap();
    assert_eq!(hs.surface.node_count(), 7);
    assert_eq!(hs.surface.structure_node, (1..=7).collect::<Vec<u64>>());

    let n = 7u64;
    let loads = vec![1.0e5; 7];
    // The header's `len` does not match the payload.
    expect_error(
        &mut t,
        &step_header(0, 0, 0, 1, n),
        &loads[..6],
        "header announces 7 values",
    );
    // A payload that does not match the mesh.
    expect_error(
        &mut t,
        &step_header(0, 0, 0, 1, n - 1),
        &loads[..6],
        "6 load values for 7",
    );
    // Wrong components for pressures.
    expect_error(
        &mut t,
        &step_header(0, 0, 0, 2, n),
        &loads,
        "1 components per node",
    );
    // Another protocol version, bad magic, unknown flags, non-positive dt, unknown load kind.
    let mut h = step_header(0, 0, 0, 1, n);
    h.protocol_version = 2;
    expect_error(&mut t, &h, &loads, "request of protocol version 2");
    let mut h = step_header(0, 0, 0, 1, n);
    h.magic = 0x1234;
    expect_error(&mut t, &h, &loads, "bad magic 0x1234");
    expect_error(
        &mut t,
        &step_header(0, 0, 0x100, 1, n),
        &loads,
        "unknown flag bits 0x100",
    );
    let mut h = step_header(0, 0, 0, 1, n);
    h.dt = 0.0;
    expect_error(&mut t, &h, &loads, "not a positive finite time");
    let mut h = step_header(0, 0, 0, 1, n);
    h.load_kind = 7;
    expect_error(&mut t, &h, &loads, "unknown load kind 7");

    // None of them consumed step 0: a valid request for it is answered.
    let (rh, payload) = exchange(&mut t, &step_header(0, 0, 0, 1, n), &loads);
    assert_eq!(rh.status, STATUS_OK, "{rh:?}");
    assert_eq!(rh.fields, 7);
    assert_eq!(rh.components, 2);
    assert_eq!(rh.message_len, 0);
    assert_eq!(payload.len(), 3 * 2 * 7);
    // Uniform pressure on the closed body: no net force, free vibration from (u0, v0).
    let mut model = Model::new(&hs.surface.node_coordinates_m, &p);
    let f = model.force(LoadKind::Pressure, &loads);
    assert!(f.abs() < 1e-9 * 1e5, "{f}");
    model.advance(1e-3, f);
    assert_close("displacements", &payload[..14], &axial(7, model.u));

    // A failed solve (iteration 0 of step 1 fails in the peer) is an error reply; the pair is
    // used up (as in the Rust `ServerCore`), a new iteration advances from the same state.
    expect_error(
        &mut t,
        &step_header(1, 0, 0, 1, n),
        &loads,
        "advance failed: scripted failure at step 1",
    );
    expect_error(
        &mut t,
        &step_header(1, 0, 0, 1, n),
        &loads,
        "step 1 iteration 0 does not follow step 1 iteration 0",
    );
    let (rh, payload) = exchange(&mut t, &step_header(1, 1, 0, 1, n), &loads);
    assert_eq!(
        (rh.status, rh.step, rh.iteration),
        (STATUS_OK, 1, 1),
        "{rh:?}"
    );
    model.advance(1e-3, f);
    assert_close("displacements", &payload[..14], &axial(7, model.u));
    assert_close("velocities", &payload[14..28], &axial(7, model.v));

    // Shutdown (step u64::MAX, no loads), acknowledged with status 2.
    let mut h = step_header(
        u64::MAX,
        0,
        (StepFlags::SHUTDOWN | StepFlags::CONVERGED).0,
        0,
        0,
    );
    h.dt = 0.0;
    let (rh, payload) = exchange(&mut t, &h, &[]);
    assert_eq!(rh.status, STATUS_SHUTDOWN_ACK, "{rh:?}");
    assert!(payload.is_empty());
    drop(t);
    let (code, err) = wait_child(child);
    assert_eq!(code, Some(0), "peer stderr: {err}");
    assert_clean(&cfg);
}

/// The peer lingers after the refusal and keeps its server until the fluid has taken the
/// acknowledgement: it is the first reply on the step service, in a segment the fluid maps
/// only when it receives from it, and it is lost if the server port goes first; a peer that
/// exited at once made this test fail with `PeerGone` under load (7 of 30 runs beside a
/// release build before the fix, none of 280 after).
#[test]
fn python_peer_refuses_a_fluid_of_another_protocol_version() {
    if !python_available() {
        return;
    }
    let cfg = unique_ipc_config("py_ver");
    let mut child = spawn_peer(&cfg, &DEFAULT, &[]);
    let mut t = connect(&cfg, &mut child);
    let hello = HandshakeHeader {
        magic: MAGIC,
        protocol_version: PROTOCOL_VERSION + 1,
        len: 0,
    };
    // The structure answers anyway, with its own version, so that the fluid can report both.
    let (hh, bytes) = t.handshake(&hello).unwrap();
    assert_eq!(hh.protocol_version, PROTOCOL_VERSION);
    assert_eq!(hh.len as usize, bytes.len());
    assert!(codec::decode_handshake(&bytes).is_ok());
    // It lingers until the fluid's next request, answered with status 2 whatever it is.
    let (rh, _) = exchange(&mut t, &step_header(0, 0, StepFlags::SHUTDOWN.0, 0, 0), &[]);
    assert_eq!(rh.status, STATUS_SHUTDOWN_ACK, "{rh:?}");
    drop(t);
    let (code, err) = wait_child(child);
    assert_eq!(code, Some(1), "peer stderr: {err}");
    assert!(
        err.contains("speaks protocol version 2") && err.contains("version 1"),
        "{err}"
    );
    assert_clean(&cfg);
}

#[test]
fn fluid_refuses_a_python_peer_with_the_wrong_mesh_size() {
    if !python_available() {
        return;
    }
    let mut cfg = unique_ipc_config("py_mesh");
    // A root folder of the run's own as well (`--root`).
    let root = std::env::temp_dir().join(format!("{}root", cfg.prefix));
    cfg.root_path = Some(root.clone());
    let mut child = spawn_peer(
        &cfg,
        &Params {
            nodes: 10,
            ..DEFAULT
        },
        &["--root", root.to_str().unwrap()],
    );
    let t = connect(&cfg, &mut child);
    let expect = ClientExpectations {
        nodes: Some(11),
        geometry: Some(GeometryKind::Axisymmetric),
    };
    let err = Client::connect(t, &expect).err().unwrap();
    match &err {
        ProtocolError::MeshSize { expected, got, .. } => assert_eq!((*expected, *got), (11, 10)),
        e => panic!("expected MeshSize, got {e}"),
    }
    assert!(
        err.to_string().contains("10 nodes, the fluid expects 11"),
        "{err}"
    );
    // The refused structure got a shutdown and stopped normally.
    let (code, err) = wait_child(child);
    assert_eq!(code, Some(0), "peer stderr: {err}");
    assert_clean(&cfg);
    // The last of the two removed the run's root folder layout.
    let start = Instant::now();
    while root.exists() && start.elapsed() < Duration::from_secs(2) {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(!root.exists(), "{} remains", root.display());
}

#[test]
fn python_peer_stops_when_the_fluid_leaves_without_a_shutdown() {
    if !python_available() {
        return;
    }
    let cfg = unique_ipc_config("py_gone");
    let mut child = spawn_peer(&cfg, &DEFAULT, &[]);
    let t = connect(&cfg, &mut child);
    let mut client = Client::connect(t, &ClientExpectations::default()).unwrap();
    let loads = vec![1.0e5; DEFAULT.nodes];
    let req = StepRequest {
        step: 0,
        time: 0.0,
        dt: 1e-3,
        iteration: 0,
        flags: StepFlags::NONE,
        load_kind: LoadKind::Pressure,
        loads: &loads,
    };
    client.step(&req).unwrap();
    let left = Instant::now();
    drop(client);
    let (code, err) = wait_child(child);
    println!(
        "the Python peer stopped {:?} after the fluid left",
        left.elapsed()
    );
    assert_eq!(code, Some(1), "peer stderr: {err}");
    assert!(err.contains("left without a shutdown"), "{err}");
    assert_clean(&cfg);
}

#[test]
fn killed_python_peer_is_detected_and_cleaned_up() {
    if !python_available() {
        return;
    }
    let cfg = unique_ipc_config("py_kill");
    let mut child = spawn_peer(&cfg, &DEFAULT, &[]);
    let pid = child.id();
    let t = connect(&cfg, &mut child);
    let mut client = Client::connect(t, &ClientExpectations::default()).unwrap();
    let loads = vec![1.0e5; DEFAULT.nodes];
    let mut req = StepRequest {
        step: 0,
        time: 0.0,
        dt: 1e-3,
        iteration: 0,
        flags: StepFlags::NONE,
        load_kind: LoadKind::Pressure,
        loads: &loads,
    };
    client.step(&req).unwrap();
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    req.step = 1;
    let err = client.step(&req).unwrap_err();
    match &err {
        ProtocolError::PeerDied { peer, .. } | ProtocolError::PeerGone { peer, .. } => {
            assert!(peer.contains(&format!("pid {pid}")), "{peer}")
        }
        e => panic!("expected PeerDied, got {e}"),
    }
    drop(client);
    assert_clean(&cfg);
}

/// Round-trip time of the Python peer at 100 wetted nodes: 100 pressures out, 400 values back
/// (displacements and velocities, 2 components), and 600 with accelerations.
#[test]
fn python_peer_round_trip_time_at_100_values() {
    if !python_available() {
        return;
    }
    for accelerations in [false, true] {
        let cfg = unique_ipc_config("py_rtt");
        let p = Params {
            nodes: 100,
            ..DEFAULT
        };
        let extra: &[&str] = if accelerations {
            &[]
        } else {
            &["--no-accelerations"]
        };
        let mut child = spawn_peer(&cfg, &p, extra);
        let t = connect(&cfg, &mut child);
        let mut client = Client::connect(t, &ClientExpectations::default()).unwrap();
        let loads = vec![1.0e5; 100];
        let mut times = vec![];
        let mut back = 0;
        for k in 0..2200u64 {
            let req = StepRequest {
                step: k,
                time: k as f64 * 1e-3,
                dt: 1e-3,
                iteration: 0,
                flags: if k > 0 {
                    StepFlags::CONVERGED
                } else {
                    StepFlags::NONE
                },
                load_kind: LoadKind::Pressure,
                loads: &loads,
            };
            let start = Instant::now();
            back = client
                .step_with(&req, |v| {
                    v.displacements.len()
                        + v.velocities.len()
                        + v.accelerations.map_or(0, |a| a.len())
                })
                .unwrap();
            if k >= 200 {
                times.push(start.elapsed());
            }
        }
        times.sort();
        let q = |f: f64| times[((times.len() - 1) as f64 * f) as usize];
        println!(
            "Python peer round trip, 100 values out, {back} back: median {:?}, p10 {:?}, p90 {:?}, p99 {:?} ({} exchanges)",
            q(0.5),
            q(0.1),
            q(0.9),
            q(0.99),
            times.len()
        );
        assert!(q(0.5) < Duration::from_millis(100), "median {:?}", q(0.5));
        client.shutdown().unwrap();
        let (code, err) = wait_child(child);
        assert_eq!(code, Some(0), "peer stderr: {err}");
        assert_clean(&cfg);
    }
}
