//! A shell structure (`kind = "shell"`) served in process through the protocol
//! (`LocalTransport`): the 3D handshake, a clamped circular plate under a suddenly applied
//! uniform pressure against Kirchhoff's static deflection, the energy balance, rejected
//! coupling windows, symmetry planes, a Gmsh surface mesh, the added-mass operator, and bad
//! shell files.

use std::f64::consts::PI;
use std::path::Path;

use approx::assert_relative_eq;
use protocol::{
    Client, ClientExpectations, GeometryKind, LoadKind, LocalTransport, StepFlags, StepReply,
    StepRequest, SymmetryPlane,
};
use struct_fe::config::{self, Served};
use struct_fe::shell::mesh::circular_plate;
use struct_fe::shell::serve::ShellServer;
use struct_fe::shell::{
    ShellLoads, ShellMaterial, ShellModel, ShellOptions, ShellSection, SplitKind, Supports,
};

const E_PA: f64 = 200e9;
const NU: f64 = 0.3;
const RHO: f64 = 7850.0;
const A_M: f64 = 1.0;
const H_M: f64 = 0.01;
const P_PA: f64 = 1.0e4;

/// A clamped steel circular plate, a = 1 m, a/h = 100, MITC4 (core 8 x 8, four 8 x 4 blocks:
/// 192 cells), the liquid above it (+z): a pressure pushes it down.
const CIRCULAR: &str = r#"
kind = "shell"
[shell]
mesh = "circular-plate"
thickness_m = 0.01
wetted_side = "positive"
supports = [{ group = "rim", condition = "clamped" }]
[shell.material]
youngs_modulus_pa = 200e9
poisson_ratio = 0.3
density_kg_m3 = 7850
[shell.circular_plate]
radius_m = 1.0
n_core = 4
n_ring = 4
"#;

fn shell(text: &str) -> Result<ShellServer, String> {
    let file = config::shell::parse(text).map_err(|e| e.0)?;
    config::shell::build(file.shell, Path::new(".")).map_err(|e| e.0)
}

fn connect(server: ShellServer) -> Client<LocalTransport<ShellServer>> {
    Client::connect(
        LocalTransport::new(server).unwrap(),
        &ClientExpectations {
            nodes: None,
            geometry: Some(GeometryKind::ThreeDimensional),
        },
    )
    .unwrap()
}

/// The run: the uniform pressure from t = 0 (initial loads), `steps` windows of `dt`; a window
/// with `reject` first tries 3 p and is repeated (restore) with p. Returns the centre's
/// deflection after every window (the initial one first) and the client.
fn step_pressure(
    client: &mut Client<LocalTransport<ShellServer>>,
    centre: usize,
    dt: f64,
    steps: usize,
    reject: bool,
) -> (Vec<f64>, Vec<StepReply>) {
    let n = client.nodes();
    let p = vec![P_PA; n];
    let wrong = vec![3.0 * P_PA; n];
    let first = client
        .step(&StepRequest {
            step: 0,
            time: 0.0,
            dt,
            iteration: 0,
            flags: StepFlags::INITIAL_LOADS,
            load_kind: LoadKind::Pressure,
            loads: &p,
        })
        .unwrap();
    let mut w = vec![first.displacements[3 * centre + 2]];
    let mut replies = Vec::new();
    for k in 0..steps {
        let mut tries: Vec<&[f64]> = vec![&p];
        if reject {
            tries.insert(0, &wrong);
        }
        let mut last = None;
        for (it, loads) in tries.iter().enumerate() {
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
                        time: k as f64 * dt,
                        dt,
                        iteration: it as u32,
                        flags,
                        load_kind: LoadKind::Pressure,
                        loads,
                    })
                    .unwrap(),
            );
        }
        let r = last.unwrap();
        w.push(r.displacements[3 * centre + 2]);
        replies.push(r);
    }
    (w, replies)
}

/// Kirchhoff's clamped circular plate under a uniform pressure: w(0) = p a^4 / (64 D)
/// (Timoshenko & Woinowsky-Krieger, *Theory of Plates and Shells*, s. 15, eq. 62). Suddenly
/// applied and undamped, each mode oscillates about its static part, `q_s (1 - cos omega t)`,
/// so the response peaks near twice the static deflection and its mean over whole periods of
/// the fundamental is the static deflection. The step is set so that average acceleration's
/// discrete fundamental (phase `2 atan(omega dt / 2)` per step, omega from the model's lowest
/// mode) turns by exactly 2 pi / 40 per step, and the mean is taken over 80 steps: two
/// discrete periods, which the fundamental's oscillation averages out of exactly; what the
/// higher modes leave is measured: mean / FE static = 0.99962 (asserted 0.2 %). Measured:
/// mean 0.99498 of Kirchhoff (asserted 2 %; the Reissner-Mindlin shear term would add only
/// 4.6 (h/a)^2 = 5e-4), peak 2.085 of it (the higher modes add to the fundamental's 2;
/// asserted 5 %). Energy: kinetic + strain = work of the pressures (average acceleration,
/// trapezoidal work, the energies reaching the static work `f . u_s` = 89 J a quarter period
/// in): residual 5e-11 J after 80 steps, 6e-13 of that scale (asserted 1e-11).
#[test]
fn clamped_circular_shell_plate_served_in_process_oscillates_about_kirchhoffs_deflection() {
    let server = shell(CIRCULAR).unwrap();
    let n_equations = server.solver().equations();
    let mesh = circular_plate(A_M, 4, 4, SplitKind::Quads).unwrap();
    let node_count = mesh.nodes.len();
    let cells = mesh.cells.len();
    let mut supports = Supports::new();
    supports.clamp(mesh.group("rim").unwrap());
    let section = ShellSection::new(H_M, ShellMaterial::isotropic(E_PA, NU, RHO));
    let model = ShellModel::new(mesh, vec![section], ShellOptions::default()).unwrap();
    let omega = model.natural_modes(&supports, 1).unwrap()[0].omega_rad_s;
    let mut loads = ShellLoads::new();
    loads.pressure(0..cells, P_PA);
    let centre_node = model.mesh.group("centre").unwrap()[0];
    let u_static = model.solve_static(&supports, &loads).unwrap().displacements;
    let fe_static = u_static[centre_node][2];
    // the work of the pressure through the static deflection (twice the static strain
    // energy): the scale of the energies of the run (about 89 J)
    let f = model.load_vector(&loads).unwrap();
    let work_scale: f64 = u_static.iter().flatten().zip(&f).map(|(u, f)| u * f).sum();
    let mut client = connect(server);
    // the handshake: 3D, every node wetted (3 components each), every cell a wetted quad
    let hs = client.handshake().clone();
    assert_eq!(hs.surface.geometry, GeometryKind::ThreeDimensional);
    assert_eq!(client.dimension(), 3);
    assert_eq!(client.nodes(), node_count);
    assert_eq!(hs.surface.node_coordinates_m.len(), 3 * node_count);
    assert_eq!(hs.surface.quads.len(), 4 * cells);
    assert!(hs.surface.triangles.is_empty() && hs.surface.symmetry_planes.is_empty());
    assert!(hs.has_capability(protocol::CAP_CHECKPOINT));
    assert!(hs.has_capability(protocol::CAP_ACCELERATIONS));
    assert!(hs.has_capability(protocol::CAP_ADDED_MASS));
    let xyz = |j: usize| &hs.surface.node_coordinates_m[3 * j..3 * j + 3];
    let centre = (0..node_count)
        .find(|&j| xyz(j).iter().all(|x| x.abs() < 1e-12))
        .expect("a node at the centre");
    let dt = 2.0 * (PI / 40.0).tan() / omega;
    let (w, replies) = step_pressure(&mut client, centre, dt, 80, false);
    assert_eq!(replies[0].displacements.len(), 3 * node_count);
    assert_eq!(replies[0].velocities.len(), 3 * node_count);
    let d = E_PA * H_M.powi(3) / (12.0 * (1.0 - NU * NU));
    let kirchhoff = -P_PA * A_M.powi(4) / (64.0 * d);
    // trapezoidal mean over the 80 steps (samples 0..=80)
    let mean = (w[1..80].iter().sum::<f64>() + 0.5 * (w[0] + w[80])) / 80.0;
    let peak = w.iter().copied().fold(0.0, f64::min);
    let transport = client.shutdown().unwrap();
    let e = transport.into_solver().into_solver().energy();
    println!(
        "served clamped circular shell plate: {n_equations} equations, omega {omega:.3} rad/s, dt {dt:.3e} s; mean centre deflection {:.5} of Kirchhoff ({:.5} of the FE static), peak {:.4}; energy residual {:.1e} J, work now {:.4e} J, static work {work_scale:.4e} J",
        mean / kirchhoff,
        mean / fe_static,
        peak / kirchhoff,
        e.residual_j(),
        e.external_work_j
    );
    assert_relative_eq!(mean, kirchhoff, max_relative = 0.02);
    assert_relative_eq!(mean, fe_static, max_relative = 2e-3);
    assert_relative_eq!(peak, 2.0 * kirchhoff, max_relative = 0.05);
    assert!(e.external_work_j > 0.0);
    assert!(e.residual_j().abs() < 1e-11 * work_scale, "{e:?}");
}

/// A window tried with a wrong load and repeated after restore-checkpoint gives, bit for bit,
/// the history of the run that never saw the wrong load.
#[test]
fn rejected_shell_windows_are_not_committed() {
    let dt = 1e-3;
    let mut plain = connect(shell(CIRCULAR).unwrap());
    let centre = 0;
    let (_, want) = step_pressure(&mut plain, centre, dt, 12, false);
    let mut retried = connect(shell(CIRCULAR).unwrap());
    let (_, got) = step_pressure(&mut retried, centre, dt, 12, true);
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        for (what, a, b) in [
            ("displacements", &g.displacements, &w.displacements),
            ("velocities", &g.velocities, &w.velocities),
        ] {
            assert!(
                a.iter()
                    .zip(b.iter())
                    .all(|(x, y)| x.to_bits() == y.to_bits()),
                "window {k}: {what} differ after a rejected iteration"
            );
        }
        assert_eq!(g.accelerations, w.accelerations, "window {k}");
    }
    let moved = want[11].displacements.iter().any(|x| x.abs() > 0.0);
    assert!(moved, "the plate moves");
    plain.shutdown().unwrap();
    retried.shutdown().unwrap();
}

/// Symmetry planes: a quarter of a clamped square plate (the half-lengths on [0, a/2]^2, the
/// symmetry planes x = 0 and y = 0 in the handshake and as symmetry supports), its wetted
/// face below (the `negative` side, cells listed clockwise about +z so counter-clockwise seen
/// from below), under a statically applied pressure: the centre deflection against the
/// clamped square plate's 0.00126 p a^4 / D (Timoshenko & Woinowsky-Krieger, Table 35), 2 %.
#[test]
fn quarter_shell_plate_with_symmetry_planes_deflects_as_the_full_clamped_square() {
    let text = r#"
kind = "shell"
[shell]
mesh = "rectangular-plate"
thickness_m = 0.01
wetted_side = "negative"
initial_state = "static-equilibrium"
symmetry_planes = ["x", "y"]
supports = [{ group = "x1", condition = "clamped" }, { group = "y1", condition = "clamped" }]
[shell.material]
youngs_modulus_pa = 200e9
poisson_ratio = 0.3
density_kg_m3 = 7850
[shell.rectangular_plate]
lx_m = 0.5
ly_m = 0.5
nx = 8
ny = 8
"#;
    let mut client = connect(shell(text).unwrap());
    let hs = client.handshake().clone();
    assert_eq!(
        hs.surface.symmetry_planes,
        vec![SymmetryPlane::X, SymmetryPlane::Y]
    );
    assert_eq!(client.nodes(), 81);
    // the first quad, seen from below (-z), is counter-clockwise: its normal is -z
    let q = &hs.surface.quads[0..4];
    let x = |k: usize| &hs.surface.node_coordinates_m[3 * q[k] as usize..3 * q[k] as usize + 3];
    let (a, b) = (
        [x(2)[0] - x(0)[0], x(2)[1] - x(0)[1]],
        [x(3)[0] - x(1)[0], x(3)[1] - x(1)[1]],
    );
    assert!(
        a[0] * b[1] - a[1] * b[0] < 0.0,
        "the quad's normal points down"
    );
    let p = vec![P_PA; client.nodes()];
    let r = client
        .step(&StepRequest {
            step: 0,
            time: 0.0,
            dt: 1e-4,
            iteration: 0,
            flags: StepFlags::INITIAL_LOADS,
            load_kind: LoadKind::Pressure,
            loads: &p,
        })
        .unwrap();
    let centre = (0..client.nodes())
        .find(|&j| hs.surface.node_coordinates_m[3 * j..3 * j + 2] == [0.0, 0.0])
        .unwrap();
    let d = E_PA * H_M.powi(3) / (12.0 * (1.0 - NU * NU));
    // the liquid below pushes the plate up
    let w = r.displacements[3 * centre + 2] / (P_PA * 1.0f64.powi(4) / d);
    println!("quarter clamped square plate (8 x 8 MITC4): w D / (p a^4) = {w:.6} (0.00126)");
    assert_relative_eq!(w, 0.00126, max_relative = 0.02);
    client.shutdown().unwrap();
}

/// Bad shell files: one-line messages naming the key at fault.
#[test]
fn bad_shell_files_name_the_key() {
    let cases = [
        (
            CIRCULAR.replace("thickness_m = 0.01", "thickness_m = 0.0"),
            "thickness_m",
        ),
        (
            CIRCULAR.replace("group = \"rim\"", "group = \"edge\""),
            "shell.supports[0].group = \"edge\"",
        ),
        (
            CIRCULAR.replace("wetted_side = \"positive\"", "wetted_side = \"top\""),
            "shell.wetted_side",
        ),
        (
            CIRCULAR
                .split("[shell.circular_plate]")
                .next()
                .unwrap()
                .to_string(),
            "shell.mesh = \"circular-plate\" needs",
        ),
        (
            CIRCULAR.replace("n_ring = 4", "n_ring = 4\nn_rings = 2"),
            "n_rings",
        ),
        (
            format!("{CIRCULAR}[shell.sphere]\nradius_m = 1.0\nn_polar = 4\nn_azimuth = 8\n"),
            "[shell.sphere] is not used",
        ),
    ];
    for (text, want) in &cases {
        let e = shell(text).err().expect("refused");
        assert!(e.contains(want) && !e.contains('\n'), "{e}");
    }
    // through load_served, a shell file is served as a shell
    let dir = std::env::temp_dir().join(format!("struct-fe-shell-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("shell.toml");
    std::fs::write(&path, CIRCULAR).unwrap();
    assert!(matches!(config::load_served(&path), Ok(Served::Shell(_))));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The quarter plate of the symmetry test written as a Gmsh 2.2 file (node tags from 101, the
/// quadrangles in the physical surface "wet", the clamped edges' nodes as physical points
/// "clamped") and served with `mesh = "gmsh"`: the same deflections as the generated mesh (to
/// round-off: the averaged normals of a flat mesh are the generator's +z) and the Gmsh node
/// tags as structure node ids.
#[test]
fn a_gmsh_shell_mesh_serves_as_the_generated_one() {
    use struct_fe::shell::mesh::rectangular_plate;
    let mesh = rectangular_plate(0.5, 0.5, 8, 8, SplitKind::Quads).unwrap();
    let mut clamped: Vec<usize> = mesh.group("x1").unwrap().to_vec();
    clamped.extend(mesh.group("y1").unwrap());
    clamped.sort_unstable();
    clamped.dedup();
    let mut msh = String::from(
        "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n2\n0 1 \"clamped\"\n2 2 \"wet\"\n$EndPhysicalNames\n",
    );
    msh += &format!("$Nodes\n{}\n", mesh.nodes.len());
    for (k, x) in mesh.nodes.iter().enumerate() {
        msh += &format!("{} {:e} {:e} {:e}\n", k + 101, x[0], x[1], x[2]);
    }
    msh += &format!(
        "$EndNodes\n$Elements\n{}\n",
        clamped.len() + mesh.cells.len()
    );
    let mut tag = 1;
    for &n in &clamped {
        msh += &format!("{tag} 15 2 1 1 {}\n", n + 101);
        tag += 1;
    }
    for c in &mesh.cells {
        let ids: Vec<String> = c.nodes().iter().map(|n| (n + 101).to_string()).collect();
        msh += &format!("{tag} 3 2 2 1 {}\n", ids.join(" "));
        tag += 1;
    }
    msh += "$EndElements\n";
    let dir = std::env::temp_dir().join(format!("struct-fe-shell-gmsh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("quarter.msh"), msh).unwrap();
    let common = r#"
thickness_m = 0.01
wetted_side = "negative"
initial_state = "static-equilibrium"
symmetry_planes = ["x", "y"]
[shell.material]
youngs_modulus_pa = 200e9
poisson_ratio = 0.3
density_kg_m3 = 7850
"#;
    let from_gmsh = format!(
        "kind = \"shell\"\n[shell]\nmesh = \"gmsh\"\ngmsh_file = \"quarter.msh\"\nwetted_group = \"wet\"\nsupports = [{{ group = \"clamped\", condition = \"clamped\" }}]\n{common}"
    );
    let generated = format!(
        "kind = \"shell\"\n[shell]\nmesh = \"rectangular-plate\"\nsupports = [{{ group = \"x1\", condition = \"clamped\" }}, {{ group = \"y1\", condition = \"clamped\" }}]\n{common}[shell.rectangular_plate]\nlx_m = 0.5\nly_m = 0.5\nnx = 8\nny = 8\n"
    );
    let path = dir.join("gmsh.toml");
    std::fs::write(&path, from_gmsh).unwrap();
    let Ok(Served::Shell(g)) = config::load_served(&path) else {
        panic!("a shell")
    };
    let mut replies = Vec::new();
    for server in [g, shell(&generated).unwrap()] {
        let mut client = connect(server);
        let hs = client.handshake().clone();
        let p = vec![P_PA; client.nodes()];
        let r = client
            .step(&StepRequest {
                step: 0,
                time: 0.0,
                dt: 1e-4,
                iteration: 0,
                flags: StepFlags::INITIAL_LOADS,
                load_kind: LoadKind::Pressure,
                loads: &p,
            })
            .unwrap();
        client.shutdown().unwrap();
        replies.push((hs, r));
    }
    let _ = std::fs::remove_dir_all(&dir);
    let ((hg, rg), (hm, rm)) = (&replies[0], &replies[1]);
    assert_eq!(hg.surface.node_coordinates_m, hm.surface.node_coordinates_m);
    assert_eq!(hg.surface.quads, hm.surface.quads);
    assert_eq!(hg.surface.structure_node[0], 101);
    assert_eq!(hm.surface.structure_node[0], 1);
    let scale = rm.displacements.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    for (a, b) in rg.displacements.iter().zip(&rm.displacements) {
        assert!((a - b).abs() < 1e-12 * scale, "{a} vs {b}");
    }
}

/// The added-mass operator on a shell (`added-mass`, `n x 3n`): a dense, non-symmetric
/// operator of a heavy liquid above the clamped circular plate (about 300 kg/m^2 of added
/// mass on the deflection, four times the plate's 78.5, coupled between nodes), with the
/// initial loads and 10 windows of generalised-alpha: every reply is the step without
/// operator under the pressures `loads - S a`, `a` the replied accelerations (a second
/// server stepped with those pressures replies the same: measured 1.0e-11 of the largest
/// value, asserted 1e-9), the fixed point of the partitioned iterations reached in one solve;
/// the liquid's inertia pressures `S a` reach 2.2 times the load, so the operator matters.
#[test]
fn the_added_mass_operator_on_a_shell_is_the_fixed_point_of_the_pressure_iterations() {
    let text = CIRCULAR.replace(
        "wetted_side = \"positive\"",
        "wetted_side = \"positive\"\nscheme = { generalized_alpha_rho_inf = 0.8 }",
    );
    let mut with = connect(shell(&text).unwrap());
    let mut without = connect(shell(&text).unwrap());
    assert!(with.accepts_added_mass());
    let n = with.nodes();
    let x = with.handshake().surface.node_coordinates_m.clone();
    let mut s = vec![0.0; 3 * n * n];
    for j in 0..n {
        for k in 0..n {
            let d = ((x[3 * j] - x[3 * k]).powi(2) + (x[3 * j + 1] - x[3 * k + 1]).powi(2)).sqrt();
            let coupling = 30.0 * (-d / 0.3).exp() * (1.0 + 0.1 * x[3 * j]);
            s[j * 3 * n + 3 * k + 2] = -(if j == k { 300.0 } else { 0.0 }) - coupling;
            s[j * 3 * n + 3 * k] = 5.0 * coupling;
        }
    }
    let p = vec![P_PA; n];
    let with_operator = |loads: &[f64]| -> Vec<f64> { [loads, &s].concat() };
    let fixed_point = |a: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|j| P_PA - (0..3 * n).map(|c| s[j * 3 * n + c] * a[c]).sum::<f64>())
            .collect()
    };
    let dt = 1e-3;
    let send = |c: &mut Client<LocalTransport<ShellServer>>, k: usize, flags, loads: &[f64]| {
        c.step(&StepRequest {
            step: k as u64,
            time: k as f64 * dt,
            dt,
            iteration: 0,
            flags,
            load_kind: LoadKind::Pressure,
            loads,
        })
        .unwrap()
    };
    let worst_seen = std::cell::Cell::new(0.0f64);
    let compare = |k: usize, a: &StepReply, b: &StepReply| {
        for (what, u, v) in [
            ("displacements", &a.displacements, &b.displacements),
            ("velocities", &a.velocities, &b.velocities),
            (
                "accelerations",
                a.accelerations.as_ref().unwrap(),
                b.accelerations.as_ref().unwrap(),
            ),
        ] {
            let scale = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let worst = u
                .iter()
                .zip(v)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            worst_seen.set(worst_seen.get().max(worst / scale));
            assert!(
                worst <= 1e-9 * scale,
                "window {k}: {what} differ by {worst:e} of {scale:e}"
            );
        }
    };
    let a = send(
        &mut with,
        0,
        StepFlags::INITIAL_LOADS | StepFlags::ADDED_MASS,
        &with_operator(&p),
    );
    let b = send(
        &mut without,
        0,
        StepFlags::INITIAL_LOADS,
        &fixed_point(a.accelerations.as_ref().unwrap()),
    );
    compare(0, &a, &b);
    let mut liquid = 0.0f64;
    for k in 0..10 {
        let a = send(&mut with, k, StepFlags::ADDED_MASS, &with_operator(&p));
        let q = fixed_point(a.accelerations.as_ref().unwrap());
        let b = send(&mut without, k, StepFlags::NONE, &q);
        compare(k + 1, &a, &b);
        liquid = liquid.max(q.iter().fold(0.0f64, |m, x| m.max((x - P_PA).abs())));
    }
    println!(
        "shell with added mass: replies = the fixed point within {:.1e}; the liquid's inertia pressure reaches {:.2} of the load",
        worst_seen.get(),
        liquid / P_PA
    );
    // the operator matters: the inertia pressures are a good part of the load
    assert!(liquid > 0.1 * P_PA, "{liquid}");
    with.shutdown().unwrap();
    without.shutdown().unwrap();
}
