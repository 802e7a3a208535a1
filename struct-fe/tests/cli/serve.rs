//! The protocol adapters and `struct-fe serve`: the plate (finite elements) and a rigid axial
//! sphere driven through the protocol, in process (LocalTransport) and over iceoryx2 with the
//! `struct-fe serve` binary as a separate process, give the same histories as the solvers
//! called directly (bitwise); bad structure files exit with status 2 and a one-line message
//! naming the key.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use protocol::ipc::leftovers;
use protocol::testing::unique_ipc_config;
use protocol::{
    Client, ClientExpectations, ClientTransport, GeometryKind, IpcClientTransport, IpcConfig,
    LoadKind, LocalTransport, StepFlags, StepReply, StepRequest,
};
use struct_fe::config::{self, Structure};
use struct_fe::rigid::{Dof, RigidBody, RigidBodySpec, RigidSurface};
use struct_fe::{
    CoupledStructure, EdgePressure, InitialState, Material, Model, ModelSpec, PlateMesh, Support,
    TimeScheme, TransientSolver,
};

fn temp_file(tag: &str, text: &str) -> PathBuf {
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let k = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir =
        std::env::temp_dir().join(format!("struct-fe-serve-{}-{tag}-{k}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("structure.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn spawn_serve(config: &std::path::Path, cfg: &IpcConfig) -> Child {
    Command::new(env!("CARGO_BIN_EXE_struct-fe"))
        .arg("serve")
        .arg(config)
        .args(["--prefix", &cfg.prefix, "--service", &cfg.service_base])
        .args(["--slice-ms", "20", "--step-timeout-s", "60"])
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn struct-fe serve")
}

fn wait_child(mut child: Child) -> (Option<i32>, String) {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                use std::io::Read;
                e.read_to_string(&mut err).unwrap();
            }
            return (status.code(), err);
        }
        if start.elapsed() > Duration::from_secs(20) {
            child.kill().unwrap();
            panic!("struct-fe serve did not exit within 20 s");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn assert_clean(cfg: &IpcConfig) {
    let start = Instant::now();
    loop {
        let left = leftovers(cfg);
        if left.is_empty() {
            return;
        }
        if start.elapsed() > Duration::from_secs(2) {
            panic!("the run left {} files: {left:#?}", left.len());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn assert_bitwise(what: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{what}: lengths differ");
    for i in 0..got.len() {
        assert!(
            got[i].to_bits() == want[i].to_bits(),
            "{what}: value {i} differs: {:e} != {:e}",
            got[i],
            want[i]
        );
    }
}

/// One window of the scripted run: step length and the loads of each coupling iteration
/// (the last one is the accepted one).
struct Window {
    dt: f64,
    iterations: Vec<Vec<f64>>,
}

/// Initial loads, then implicit windows (checkpoint on the first iteration, restore on the
/// others); returns the initial reply and the accepted reply of every window.
fn run_script<T: ClientTransport>(
    client: &mut Client<T>,
    initial: &[f64],
    windows: &[Window],
) -> (StepReply, Vec<StepReply>) {
    let first = client
        .step(&StepRequest {
            step: 0,
            time: 0.0,
            dt: windows[0].dt,
            iteration: 0,
            flags: StepFlags::INITIAL_LOADS,
            load_kind: LoadKind::Pressure,
            loads: initial,
        })
        .unwrap();
    let mut t = 0.0;
    let mut accepted = Vec::new();
    for (k, w) in windows.iter().enumerate() {
        let mut last = None;
        for (it, p) in w.iterations.iter().enumerate() {
            let flags = if it == 0 {
                StepFlags::WRITE_CHECKPOINT
                    | if k > 0 {
                        StepFlags::CONVERGED
                    } else {
                        StepFlags::NONE
                    }
            } else {
                StepFlags::RESTORE_CHECKPOINT
            };
            last = Some(
                client
                    .step(&StepRequest {
                        step: k as u64,
                        time: t,
                        dt: w.dt,
                        iteration: it as u32,
                        flags,
                        load_kind: LoadKind::Pressure,
                        loads: p,
                    })
                    .unwrap(),
            );
        }
        accepted.push(last.unwrap());
        t += w.dt;
    }
    (first, accepted)
}

fn flat(v: &[[f64; 2]]) -> Vec<f64> {
    v.iter().flatten().copied().collect()
}

// ------------------------------------------------------------------------------------------
// (a) the plate

const PLATE: &str = r#"
kind = "fe"
[fe]
mesh = "plate"
scheme = { generalized_alpha_rho_inf = 0.9 }
supports = [{ group = "edge", fix_r = true, fix_z = true }]
internal_pressure_pa = 1.0e5
[fe.material]
youngs_modulus_pa = 200e9
poisson_ratio = 0.3
density_kg_m3 = 7850
rayleigh_beta_s = 1e-6
[fe.plate]
flexible_radius_m = 0.5
thickness_m = 0.00625
radial_elements = 20
thickness_elements = 2
"#;

fn plate_model() -> Model {
    let mesh = PlateMesh::simple(0.5, 0.00625, 20, 2).generate().unwrap();
    let mat = Material::isotropic("steel", 200e9, 0.3, 7850.0).with_rayleigh(0.0, 1e-6);
    let mut spec = ModelSpec::new(mesh, vec![mat]);
    spec.supports = vec![Support::clamp("edge")];
    spec.wetted_group = Some("top".into());
    spec.constant_pressures = vec![EdgePressure {
        group: "bottom".into(),
        pressure_pa: 1e5,
    }];
    Model::new(spec).unwrap()
}

fn plate_direct() -> TransientSolver {
    let model = plate_model();
    let n = model.wetted.nodes_rz_m.len();
    TransientSolver::new(
        model,
        TimeScheme::GeneralizedAlpha { rho_inf: 0.9 },
        &vec![0.0; n],
        InitialState::Rest,
    )
    .unwrap()
}

/// A pressure pulse on the wetted face: ambient plus a bump that grows and moves outwards.
fn plate_pressures(nodes: &[[f64; 2]], t: f64, iteration: usize) -> Vec<f64> {
    nodes
        .iter()
        .map(|x| {
            let r = x[0];
            1e5 + 4e4 * (t / 2e-4).min(1.0) * (-(r - 2e2 * t).powi(2) / 0.02).exp()
                + 1e3 * iteration as f64
        })
        .collect()
}

fn plate_windows(nodes: &[[f64; 2]]) -> (Vec<f64>, Vec<Window>) {
    let mut windows = Vec::new();
    let mut t = 0.0;
    for k in 0..30 {
        let dt = if k < 10 { 2e-5 } else { 3e-5 };
        t += dt;
        windows.push(Window {
            dt,
            iterations: (0..1 + k % 3)
                .rev()
                .map(|it| plate_pressures(nodes, t, it))
                .collect(),
        });
    }
    (plate_pressures(nodes, 0.0, 0), windows)
}

/// Displacements, velocities, accelerations of the wetted nodes after one window.
type Motion = (Vec<f64>, Vec<f64>, Vec<f64>);

/// The direct calls the protocol script stands for: the initial accelerations and the
/// accepted motion of every window.
fn plate_reference(initial: &[f64], windows: &[Window]) -> (Vec<f64>, Vec<Motion>) {
    let mut s = plate_direct();
    s.set_initial_loads(0.0, initial).unwrap();
    let st = s.wetted_state();
    let first = flat(&st.acceleration_m_s2);
    let mut out = Vec::new();
    for w in windows {
        s.checkpoint();
        let mut last = None;
        for (it, p) in w.iterations.iter().enumerate() {
            if it > 0 {
                s.restore().unwrap();
            }
            last = Some(s.advance(w.dt, p).unwrap());
        }
        let st = last.unwrap();
        out.push((
            flat(&st.displacement_m),
            flat(&st.velocity_m_s),
            flat(&st.acceleration_m_s2),
        ));
    }
    (first, out)
}

fn check_plate(first: &StepReply, replies: &[StepReply], what: &str) {
    let nodes = plate_direct().wetted_meridian().nodes_rz_m;
    let (initial, windows) = plate_windows(&nodes);
    let (ref_first, reference) = plate_reference(&initial, &windows);
    assert_bitwise(
        &format!("{what}: initial acceleration"),
        first.accelerations.as_ref().unwrap(),
        &ref_first,
    );
    assert!(first.displacements.iter().all(|&u| u == 0.0));
    assert_eq!(replies.len(), reference.len());
    for (k, (r, (u, v, a))) in replies.iter().zip(&reference).enumerate() {
        assert_bitwise(
            &format!("{what}: step {k} displacements"),
            &r.displacements,
            u,
        );
        assert_bitwise(&format!("{what}: step {k} velocities"), &r.velocities, v);
        assert_bitwise(
            &format!("{what}: step {k} accelerations"),
            r.accelerations.as_ref().unwrap(),
            a,
        );
    }
    let peak = reference
        .iter()
        .flat_map(|(u, _, _)| u.iter().skip(1).step_by(2))
        .fold(0.0f64, |m, x| m.max(x.abs()));
    println!(
        "{what}: {} windows bitwise equal to the direct calls; peak |u_z| {peak:.3e} m",
        replies.len()
    );
    assert!(peak > 1e-7, "the load moved the plate ({peak:e} m)");
}

fn build_plate() -> Structure {
    config::build(config::parse(PLATE).unwrap(), std::path::Path::new(".")).unwrap()
}

#[test]
fn plate_through_local_transport_matches_direct_calls() {
    let Structure::Fe(server) = build_plate() else {
        panic!("an FE structure")
    };
    let nodes = plate_direct().wetted_meridian().nodes_rz_m;
    let (initial, windows) = plate_windows(&nodes);
    let mut client = Client::connect(
        LocalTransport::new(server).unwrap(),
        &ClientExpectations {
            nodes: Some(nodes.len()),
            geometry: Some(GeometryKind::Axisymmetric),
        },
    )
    .unwrap();
    let hs = client.handshake().clone();
    assert!(hs.has_capability(protocol::CAP_ACCELERATIONS));
    assert!(hs.has_capability(protocol::CAP_CHECKPOINT));
    assert!(!hs.has_capability(protocol::CAP_TRACTIONS));
    assert_eq!(
        hs.surface.node_coordinates_m,
        nodes.iter().flatten().copied().collect::<Vec<_>>()
    );
    let (first, replies) = run_script(&mut client, &initial, &windows);
    check_plate(&first, &replies, "plate, in process");
    // A step that does not start at the structure's time is refused, naming both times.
    let e = client
        .step(&StepRequest {
            step: 99,
            time: 1.0,
            dt: 1e-5,
            iteration: 0,
            flags: StepFlags::NONE,
            load_kind: LoadKind::Pressure,
            loads: &initial,
        })
        .unwrap_err()
        .to_string();
    assert!(e.contains("starts at t = 1"), "{e}");
    client.shutdown().unwrap();
}

#[test]
fn plate_through_struct_fe_serve_matches_direct_calls() {
    let path = temp_file("plate", PLATE);
    let cfg = unique_ipc_config("sfe_plate");
    let child = spawn_serve(&path, &cfg);
    let nodes = plate_direct().wetted_meridian().nodes_rz_m;
    let (initial, windows) = plate_windows(&nodes);
    let t = IpcClientTransport::connect(&cfg).unwrap();
    let mut client = Client::connect(
        t,
        &ClientExpectations {
            nodes: Some(nodes.len()),
            geometry: Some(GeometryKind::Axisymmetric),
        },
    )
    .unwrap();
    let (first, replies) = run_script(&mut client, &initial, &windows);
    client.shutdown().unwrap();
    let (code, err) = wait_child(child);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("clean shutdown"), "{err}");
    assert_clean(&cfg);
    check_plate(&first, &replies, "plate, struct-fe serve");
}

// ------------------------------------------------------------------------------------------
// (b) a rigid sphere moving along its axis

const SPHERE_NODES: usize = 17;

fn sphere_meridian() -> Vec<[f64; 2]> {
    (0..SPHERE_NODES)
        .map(|i| {
            let th = std::f64::consts::PI * i as f64 / (SPHERE_NODES - 1) as f64;
            let r = if i == 0 || i == SPHERE_NODES - 1 {
                0.0
            } else {
                0.75 * th.sin()
            };
            [r, 0.75 * th.cos()]
        })
        .collect()
}

fn sphere_toml() -> String {
    let nodes: Vec<String> = sphere_meridian()
        .iter()
        .map(|p| format!("[{:?}, {:?}]", p[0], p[1]))
        .collect();
    format!(
        r#"kind = "rigid"
[rigid]
mass_kg = 1800.0
centre_of_mass_m = [0.0, 0.0, 0.0]
inertia_kg_m2 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
gravity_m_s2 = [0.0, 0.0, -9.81]
dofs = ["fixed", "fixed", "free", "fixed", "fixed", "fixed"]
initial_velocity_m_s = [0.0, 0.0, 0.25]
[surface]
geometry = "axisymmetric"
nodes_m = [{}]
"#,
        nodes.join(", ")
    )
}

fn sphere_direct() -> RigidBody {
    RigidBody::new(RigidBodySpec {
        mass_kg: 1800.0,
        centre_of_mass_m: [0.0; 3],
        inertia_kg_m2: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        gravity_m_s2: [0.0, 0.0, -9.81],
        dofs: [
            Dof::Fixed,
            Dof::Fixed,
            Dof::Free,
            Dof::Fixed,
            Dof::Fixed,
            Dof::Fixed,
        ],
        surface: RigidSurface::Axisymmetric {
            nodes: sphere_meridian(),
        },
    })
    .unwrap()
    .with_velocity([0.0, 0.0, 0.25], [0.0; 3])
}

/// Hydrostatic pressure plus a pulse on the lower half (a net upward push).
fn sphere_pressures(t: f64, iteration: usize) -> Vec<f64> {
    sphere_meridian()
        .iter()
        .map(|x| {
            1.5e5 - 1000.0 * 9.81 * x[1]
                + 3e4 * (t / 1e-3).sin().powi(2) * (0.75 - x[1])
                + 50.0 * iteration as f64
        })
        .collect()
}

fn sphere_windows() -> (Vec<f64>, Vec<Window>) {
    let mut windows = Vec::new();
    let mut t = 0.0;
    for k in 0..40 {
        let dt = 1e-4 * (1.0 + 0.1 * (k % 4) as f64);
        t += dt;
        windows.push(Window {
            dt,
            iterations: (0..1 + k % 2)
                .rev()
                .map(|it| sphere_pressures(t, it))
                .collect(),
        });
    }
    (sphere_pressures(0.0, 0), windows)
}

fn close(what: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{what}");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= 1e-12 * w.abs().max(1e-300) || g.to_bits() == w.to_bits(),
            "{what}: value {i}: {g:e} != {w:e}"
        );
    }
}

fn check_sphere(first: &StepReply, replies: &[StepReply], what: &str) {
    let (initial, windows) = sphere_windows();
    let mut b = sphere_direct();
    b.set_initial_load(&initial).unwrap();
    let a0 = b.accelerations().0[2];
    let n = SPHERE_NODES;
    let rep = |x: f64| (0..n).flat_map(|_| [0.0, x]).collect::<Vec<f64>>();
    close(
        &format!("{what}: initial"),
        first.accelerations.as_ref().unwrap(),
        &rep(a0),
    );
    close(
        &format!("{what}: initial velocity"),
        &first.velocities,
        &rep(0.25),
    );
    for (k, w) in windows.iter().enumerate() {
        b.checkpoint();
        for (it, p) in w.iterations.iter().enumerate() {
            if it > 0 {
                b.restore();
            }
            b.advance(w.dt, p).unwrap();
        }
        let r = &replies[k];
        let s = &b.state;
        close(
            &format!("{what}: step {k} displacements"),
            &r.displacements,
            &rep(s.displacement_m[2]),
        );
        close(
            &format!("{what}: step {k} velocities"),
            &r.velocities,
            &rep(s.velocity_m_s[2]),
        );
        close(
            &format!("{what}: step {k} accelerations"),
            r.accelerations.as_ref().unwrap(),
            &rep(b.accelerations().0[2]),
        );
    }
    println!(
        "{what}: {} windows equal to the direct calls; final z = {:.6e} m, v = {:.6e} m/s",
        replies.len(),
        b.state.displacement_m[2],
        b.state.velocity_m_s[2]
    );
}

#[test]
fn rigid_sphere_through_local_transport_matches_direct_calls() {
    let s = config::build(
        config::parse(&sphere_toml()).unwrap(),
        std::path::Path::new("."),
    )
    .unwrap();
    let Structure::Rigid(server) = s else {
        panic!("a rigid structure")
    };
    let mut client = Client::connect(
        LocalTransport::new(server).unwrap(),
        &ClientExpectations {
            nodes: Some(SPHERE_NODES),
            geometry: Some(GeometryKind::Axisymmetric),
        },
    )
    .unwrap();
    assert_eq!(
        client.handshake().surface.segments.len(),
        2 * (SPHERE_NODES - 1)
    );
    let (initial, windows) = sphere_windows();
    let (first, replies) = run_script(&mut client, &initial, &windows);
    check_sphere(&first, &replies, "rigid sphere, in process");
    // The trapezoidal rule's end accelerations are exact: v1 = v0 + dt (a0 + a1) / 2.
    let mut prev = &first;
    for (r, w) in replies.iter().zip(&windows) {
        let (v0, v1) = (prev.velocities[1], r.velocities[1]);
        let (a0, a1) = (
            prev.accelerations.as_ref().unwrap()[1],
            r.accelerations.as_ref().unwrap()[1],
        );
        assert!((v1 - v0 - 0.5 * w.dt * (a0 + a1)).abs() < 1e-14);
        prev = r;
    }
    let transport = client.shutdown().unwrap();
    assert!(transport.into_solver().body().state.time_s > 0.0);
}

#[test]
fn rigid_sphere_through_struct_fe_serve_matches_direct_calls() {
    let path = temp_file("sphere", &sphere_toml());
    let cfg = unique_ipc_config("sfe_sphere");
    let child = spawn_serve(&path, &cfg);
    let t = IpcClientTransport::connect(&cfg).unwrap();
    let mut client = Client::connect(
        t,
        &ClientExpectations {
            nodes: Some(SPHERE_NODES),
            geometry: Some(GeometryKind::Axisymmetric),
        },
    )
    .unwrap();
    let (initial, windows) = sphere_windows();
    let (first, replies) = run_script(&mut client, &initial, &windows);
    client.shutdown().unwrap();
    let (code, err) = wait_child(child);
    assert_eq!(code, Some(0), "{err}");
    assert_clean(&cfg);
    check_sphere(&first, &replies, "rigid sphere, struct-fe serve");
}

// ------------------------------------------------------------------------------------------
// (c) bad structure files

fn serve_bad(text: &str) -> (Option<i32>, String) {
    let path = temp_file("bad", text);
    let cfg = unique_ipc_config("sfe_bad");
    let out = Command::new(env!("CARGO_BIN_EXE_struct-fe"))
        .arg("serve")
        .arg(&path)
        .args(["--prefix", &cfg.prefix, "--service", &cfg.service_base])
        .output()
        .unwrap();
    assert!(
        leftovers(&cfg).is_empty(),
        "a bad file must not open the domain"
    );
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn expect_bad(text: &str, needles: &[&str]) {
    let (code, err) = serve_bad(text);
    println!("{}", err.trim_end());
    assert_eq!(code, Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    for n in needles {
        assert!(err.contains(n), "'{n}' not in: {err}");
    }
}

#[test]
fn bad_structure_files_exit_2_naming_the_key() {
    let good = sphere_toml();
    // the good file parses and builds
    config::build(config::parse(&good).unwrap(), std::path::Path::new(".")).unwrap();
    expect_bad(
        &good.replace("mass_kg = 1800.0", "mass_kg = 1800.0\nmas_kg = 3.0"),
        &["unknown field `mas_kg`", "line 4"],
    );
    expect_bad(
        &good.replace("mass_kg = 1800.0", "mass_kg = -1800.0"),
        &["rigid.mass_kg = -1800"],
    );
    expect_bad(
        &good.replace(
            "inertia_kg_m2 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
            "inertia_kg_m2 = [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
        ),
        &["rigid.inertia_kg_m2", "symmetric positive definite"],
    );
    expect_bad(
        &good.replace(
            r#"dofs = ["fixed", "fixed", "free""#,
            r#"dofs = ["free", "fixed", "free""#,
        ),
        &["rigid.dofs[0] (x)", "axisymmetric"],
    );
    expect_bad(
        &good.replace(r#"kind = "rigid""#, r#"kind = "elastic""#),
        &["kind = \"elastic\""],
    );
    expect_bad(
        &good.replace(
            r#""fixed", "fixed", "fixed"]"#,
            r#""fixed", "fixed", { prescribed_times_s = [0.0, 0.0], prescribed_velocities = [1.0, 2.0] }]"#,
        ),
        &["rigid.dofs[5] (rz).prescribed_times_s must increase"],
    );
    expect_bad(
        &PLATE.replace(
            "poisson_ratio = 0.3",
            "poisson_ratio = 0.3\nformulation = 1",
        ),
        &["unknown field `formulation`"],
    );
    expect_bad(
        &PLATE.replace(
            "mesh = \"plate\"",
            "mesh = \"plate\"\nformulation = \"qm6\"",
        ),
        &["fe.formulation = \"qm6\""],
    );
    expect_bad(
        &PLATE.replace("group = \"edge\"", "group = \"rim\""),
        &["fe.supports[0].group = \"rim\"", "groups:"],
    );
    expect_bad(
        &PLATE.replace("youngs_modulus_pa = 200e9", "youngs_modulus_pa = -200e9"),
        &["fe.material", "youngs_modulus_pa"],
    );
    expect_bad(
        &PLATE.replace(
            "scheme = { generalized_alpha_rho_inf = 0.9 }",
            "scheme = { hht_alpha = 0.5 }",
        ),
        &["fe.scheme", "HHT alpha"],
    );
    // a missing file and bad arguments
    let out = Command::new(env!("CARGO_BIN_EXE_struct-fe"))
        .args([
            "serve",
            "/nonexistent/s.toml",
            "--prefix",
            "p",
            "--service",
            "s",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = Command::new(env!("CARGO_BIN_EXE_struct-fe"))
        .args(["serve", "x.toml", "--service", "s"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// Every TOML example of docs/STRUCTURE.md builds, and serves its initial loads.
#[test]
fn the_examples_of_docs_structure_md_build() {
    let doc = include_str!("../../../docs/STRUCTURE.md");
    let blocks: Vec<&str> = doc
        .split("```toml\n")
        .skip(1)
        .map(|b| b.split("```").next().unwrap())
        .collect();
    assert_eq!(blocks.len(), 4);
    for b in blocks {
        if b.starts_with("kind = \"shell\"") {
            let f = config::shell::parse(b).unwrap();
            let s = config::shell::build(f.shell, std::path::Path::new("."))
                .unwrap_or_else(|e| panic!("{e}\n{b}"));
            initial_loads_reply(s);
            continue;
        }
        let s = config::build(config::parse(b).unwrap(), std::path::Path::new("."))
            .unwrap_or_else(|e| panic!("{e}\n{b}"));
        println!("docs example: {}", s.describe());
        match s {
            Structure::Rigid(r) => initial_loads_reply(r),
            Structure::Fe(f) => initial_loads_reply(f),
        }
    }

    fn initial_loads_reply<S: protocol::StructureSolver>(s: S) {
        let n = s.wetted_surface().node_count();
        let mut client = Client::connect(
            LocalTransport::new(s).unwrap(),
            &ClientExpectations::default(),
        )
        .unwrap();
        let r = client
            .step(&StepRequest {
                step: 0,
                time: 0.0,
                dt: 1e-5,
                iteration: 0,
                flags: StepFlags::INITIAL_LOADS,
                load_kind: LoadKind::Pressure,
                loads: &vec![5.9e5; n],
            })
            .unwrap();
        assert!(r.accelerations.unwrap().iter().all(|a| a.is_finite()));
        client.shutdown().unwrap();
    }
}

/// A 3D rigid cube spinning and translating through LocalTransport: the replied node
/// displacements, velocities and accelerations are those of the rigid motion (differences of
/// the replies agree with their midpoint values to O(dt^2)).
#[test]
fn rigid_cube_in_3d_replies_the_rigid_motion_of_its_nodes() {
    let mut nodes = String::new();
    for k in 0..8 {
        let c = |b: usize| if k >> b & 1 == 1 { 0.5 } else { -0.5 };
        nodes += &format!("[{:?}, {:?}, {:?}], ", c(0), c(1), c(2));
    }
    // node k = x + 2 y + 4 z; faces counter-clockwise seen from outside
    let text = format!(
        r#"kind = "rigid"
[rigid]
mass_kg = 10.0
centre_of_mass_m = [0.0, 0.0, 0.0]
inertia_kg_m2 = [[2.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 4.0]]
gravity_m_s2 = [0.0, 0.0, -9.81]
dofs = ["free", "free", "free", "free", "free", "free"]
initial_velocity_m_s = [0.1, 0.0, 0.0]
initial_angular_velocity_rad_s = [0.3, 0.0, 2.0]
[surface]
geometry = "3d"
nodes_m = [{nodes}]
quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
"#
    );
    let Structure::Rigid(server) =
        config::build(config::parse(&text).unwrap(), std::path::Path::new(".")).unwrap()
    else {
        panic!("rigid")
    };
    let mut client = Client::connect(
        LocalTransport::new(server).unwrap(),
        &ClientExpectations {
            nodes: Some(8),
            geometry: Some(GeometryKind::ThreeDimensional),
        },
    )
    .unwrap();
    let p = vec![1e5; 8];
    let dt = 1e-4;
    let req = |step: u64, flags| StepRequest {
        step,
        time: step as f64 * dt,
        dt,
        iteration: 0,
        flags,
        load_kind: LoadKind::Pressure,
        loads: &p,
    };
    let mut prev = client.step(&req(0, StepFlags::INITIAL_LOADS)).unwrap();
    // uniform pressure: no net force or moment, gravity only
    assert!((prev.accelerations.as_ref().unwrap()[2] + 9.81).abs() < 3.0);
    let mut worst: f64 = 0.0;
    for k in 0..50u64 {
        let r = client.step(&req(k, StepFlags::NONE)).unwrap();
        let a0 = prev.accelerations.as_ref().unwrap();
        let a1 = r.accelerations.as_ref().unwrap();
        for i in 0..24 {
            let dx = (r.displacements[i] - prev.displacements[i]) / dt;
            let vm = 0.5 * (r.velocities[i] + prev.velocities[i]);
            let dv = (r.velocities[i] - prev.velocities[i]) / dt;
            let am = 0.5 * (a0[i] + a1[i]);
            worst = worst.max((dx - vm).abs()).max((dv - am).abs() / 10.0);
        }
        prev = r;
    }
    println!("3D rigid cube: worst mismatch of replied kinematics vs differences {worst:.2e}");
    assert!(worst < 1e-6, "{worst:e}");
    client.shutdown().unwrap();
}

/// `set_initial_loads` rebuilds the state exactly as a construction with those pressures
/// (consistent acceleration; static equilibrium solved again), and only before the first step.
#[test]
fn set_initial_loads_equals_construction_with_those_loads() {
    for initial in [InitialState::Rest, InitialState::StaticEquilibrium] {
        let build = |p: &[f64]| {
            TransientSolver::new(
                plate_model(),
                TimeScheme::AverageAcceleration,
                p,
                initial.clone(),
            )
            .unwrap()
        };
        let n = plate_direct().wetted_meridian().nodes_rz_m.len();
        let p: Vec<f64> = (0..n).map(|i| 1e5 + 37.0 * i as f64).collect();
        let mut late = build(&vec![0.0; n]);
        late.set_initial_loads(0.0, &p).unwrap();
        let direct = build(&p);
        assert_eq!(late.kinematics(), direct.kinematics(), "{initial:?}");
        assert_eq!(late.energy(), direct.energy());
        late.advance(1e-5, &p).unwrap();
        assert!(late.set_initial_loads(1e-5, &p).is_err());
    }
}
