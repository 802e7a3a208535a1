//! Structures behind the coupling protocol: the in-process transport (`--structure
//! in-process`), the `struct-fe serve` process (`--structure process`, the default) or the
//! user's own program (`--structure-cmd`), all through `protocol::Client`, so that the three
//! run the same messages. Converts between the fluid's nondimensional variables and SI.

use fluid_bem::case::{
    FePlate, FeScheme, FeSphere, Scales, ShellMass, StructureKind, StructureSpec, WettedFaces,
};
use fluid_bem::coupling::{InterfaceState, StructureLink, SubsetLink};
use protocol::{
    Client, ClientExpectations, ClientTransport, GeometryKind, IpcClientTransport, IpcConfig,
    LoadKind, LocalTransport, StepFlags, StepReply, StepRequest,
};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;
use struct_fe::config::Structure;
use struct_fe::rigid::RigidBody;
use struct_fe::SphereMesh;

/// Where structures run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StructureMode {
    InProcess,
    Process,
    /// The user's program and arguments; `--prefix P --service S` are appended, and
    /// `{structure_file}` in the arguments is replaced by the path of the structure file the
    /// coordinator writes (`docs/STRUCTURE.md`).
    Command(String),
}

/// The rigid body a structure spec describes (SI), built from its structure file.
pub fn rigid_body(spec: &StructureSpec) -> Result<RigidBody, String> {
    match in_process_structure(spec)? {
        Structure::Rigid(server) => Ok(server.into_body()),
        Structure::Fe(_) => Err(format!("body '{}' is not a rigid body", spec.name)),
    }
}

/// The structure a spec describes, built in this process from the very text of its structure
/// file (`structure_file`), so that `--structure in-process` and `--structure process` run
/// the same structure, bit for bit.
pub fn in_process_structure(spec: &StructureSpec) -> Result<Structure, String> {
    let text = structure_file(spec)?;
    let file = struct_fe::config::parse(&text)
        .map_err(|e| format!("structure file of body '{}': {e}", spec.name))?;
    struct_fe::config::build(file, Path::new("."))
        .map_err(|e| format!("structure of body '{}': {e}", spec.name))
}

/// A number as TOML reads it back exactly (shortest round-trip form; never `-0`).
fn num(x: f64) -> String {
    if x == 0.0 {
        "0.0".into()
    } else {
        format!("{x:e}")
    }
}

/// The `struct-fe serve` file for a structure spec (`docs/STRUCTURE.md`).
pub fn structure_file(spec: &StructureSpec) -> Result<String, String> {
    match &spec.kind {
        StructureKind::Rigid { mass_kg } => Ok(rigid_file(spec, *mass_kg)),
        StructureKind::FeSphere(fe) => fe_sphere_file(spec, fe),
        StructureKind::FePlate(fe) => Ok(fe_plate_file(spec, fe)),
    }
}

/// struct-fe's `[fe.material]` table (`comment` follows the density on its line).
fn material_table(e: f64, nu: f64, density: f64, comment: &str, ra: f64, rb: f64) -> String {
    format!(
        "[fe.material]\nyoungs_modulus_pa = {}\npoisson_ratio = {}\ndensity_kg_m3 = {}{comment}\nrayleigh_alpha_per_s = {}\nrayleigh_beta_s = {}\n",
        num(e),
        num(nu),
        num(density),
        num(ra),
        num(rb)
    )
}

/// struct-fe's `[fe] scheme` value.
fn scheme_value(scheme: FeScheme) -> String {
    match scheme {
        FeScheme::AverageAcceleration => "\"average-acceleration\"".to_string(),
        FeScheme::Hht { alpha } => format!("{{ hht_alpha = {} }}", num(alpha)),
        FeScheme::GeneralizedAlpha { rho_inf } => {
            format!("{{ generalized_alpha_rho_inf = {} }}", num(rho_inf))
        }
    }
}

/// The elastic plate of a `kind = "fe"` disk: struct-fe's plate mesh over the flexible centre
/// (the body's own face radii there, uniform), clamped at its edge (every node at the
/// flexible radius, through the thickness), wetted on the body's wetted faces; a dry face
/// carries its pressure. No gravity: the plate's weight is carried by its supports (linear
/// elasticity: a static sag that the bubble's loads add to, not change).
fn fe_plate_file(spec: &StructureSpec, fe: &FePlate) -> String {
    let (wetted, dry) = match fe.wetted_faces {
        WettedFaces::Both => ("faces", None),
        WettedFaces::Bottom => ("bottom", Some("top")),
        WettedFaces::Top => ("top", Some("bottom")),
    };
    let dry = dry
        .map(|g| {
            format!(
                "internal_pressure_pa = {}\ninternal_pressure_group = \"{g}\"\n",
                num(fe.dry_face_pressure_pa)
            )
        })
        .unwrap_or_default();
    format!(
        "# Written by bubblefsi for body \"{name}\" (the elastic centre of a disk, clamped at r = {rf} m).
kind = \"fe\"
[fe]
mesh = \"plate\"
formulation = \"{formulation}\"
scheme = {scheme}
wetted_group = \"{wetted}\"
{dry}supports = [{{ group = \"edge\", fix_r = true, fix_z = true }}]
{material}[fe.plate]
flexible_radius_m = {rf}
thickness_m = {h}
radial_elements = {nr}
thickness_elements = {nt}
z_bottom_m = {zb}
",
        name = spec.name,
        formulation = fe.formulation,
        scheme = scheme_value(fe.scheme),
        material = material_table(
            fe.youngs_modulus_pa,
            fe.poisson_ratio,
            fe.density_kg_m3,
            "",
            fe.rayleigh_alpha_per_s,
            fe.rayleigh_beta_s
        ),
        rf = num(fe.flexible_radius_m),
        h = num(fe.thickness_m),
        nr = fe.radial_elements,
        nt = fe.thickness_elements,
        zb = num(fe.z_bottom_m),
    )
}

fn rigid_file(spec: &StructureSpec, mass_kg: f64) -> String {
    let a = spec.nodes_m.iter().map(|n| n[0]).fold(0.0, f64::max);
    let i = 0.4 * mass_kg * a * a;
    let nodes: Vec<String> = spec
        .nodes_m
        .iter()
        .map(|n| format!("[{:e}, {:e}]", n[0], n[1]))
        .collect();
    format!(
        "# Written by bubblefsi for body \"{}\" (a rigid body translating along the axis).\nkind = \"rigid\"\n[rigid]\nmass_kg = {mass_kg:e}\ncentre_of_mass_m = [0.0, 0.0, {:e}]\ninertia_kg_m2 = [[{i:e}, 0.0, 0.0], [0.0, {i:e}, 0.0], [0.0, 0.0, {i:e}]]\ngravity_m_s2 = [0.0, 0.0, {:e}]\ndofs = [\"fixed\", \"fixed\", \"free\", \"fixed\", \"fixed\", \"fixed\"]\n[surface]\ngeometry = \"axisymmetric\"\nnodes_m = [{}]\n",
        spec.name,
        spec.centre_z_m,
        -spec.gravity_m_s2,
        nodes.join(", ")
    )
}

/// The hollow sphere of a `kind = "fe"` body: free (no supports), its outer surface the body's
/// meridian (same polar angles, top pole to bottom pole), the interior pressurised, gravity
/// on the shell's mass. A total mass becomes the density of the mesh's own volume, so that the
/// model weighs exactly that mass.
fn fe_sphere_file(spec: &StructureSpec, fe: &FeSphere) -> Result<String, String> {
    let mesh = SphereMesh {
        inner_radius_m: fe.radius_m - fe.thickness_m,
        outer_radius_m: fe.radius_m,
        circumferential_elements: fe.circumferential_elements,
        thickness_elements: fe.thickness_elements,
        centre_z_m: spec.centre_z_m,
    };
    let (density, origin) = match fe.shell {
        ShellMass::DensityKgM3(d) => (d, String::new()),
        ShellMass::TotalKg(m) => {
            let grid = mesh
                .generate()
                .map_err(|e| format!("structure of body '{}': {e}", spec.name))?;
            let volume: f64 = (0..grid.elements.len())
                .map(|e| struct_fe::element::volume(&grid.element_coordinates(e)))
                .sum();
            (
                m / volume,
                format!(
                    "   # total mass {} kg over the mesh volume {} m^3",
                    num(m),
                    num(volume)
                ),
            )
        }
    };
    let scheme = scheme_value(fe.scheme);
    Ok(format!(
        "# Written by bubblefsi for body \"{name}\" (a free hollow elastic sphere whose outer surface is the body).
kind = \"fe\"
[fe]
mesh = \"sphere\"
formulation = \"{formulation}\"
scheme = {scheme}
internal_pressure_pa = {pi}
gravity_m_s2 = [0.0, 0.0, {g}]
{material}[fe.sphere]
inner_radius_m = {ri}
outer_radius_m = {ro}
circumferential_elements = {nc}
thickness_elements = {nt}
centre_z_m = {zc}
",
        name = spec.name,
        formulation = fe.formulation,
        pi = num(fe.internal_pressure_pa),
        g = num(-spec.gravity_m_s2),
        material = material_table(
            fe.youngs_modulus_pa,
            fe.poisson_ratio,
            density,
            &origin,
            fe.rayleigh_alpha_per_s,
            fe.rayleigh_beta_s
        ),
        ri = num(mesh.inner_radius_m),
        ro = num(mesh.outer_radius_m),
        nc = mesh.circumferential_elements,
        nt = mesh.thickness_elements,
        zc = num(mesh.centre_z_m),
    ))
}

/// The link once its wetted nodes are checked against the body's (a refused link ends its
/// session and its process when dropped).
/// A structure solver in the fluid's process, behind the in-process transport.
fn in_process_link<S: protocol::StructureSolver + 'static>(
    solver: S,
    name: &str,
    what: &str,
    spec: &StructureSpec,
    scales: Scales,
) -> Result<Box<dyn StructureLink>, String> {
    let transport = LocalTransport::new(solver).map_err(|e| e.to_string())?;
    let link = ProtocolLink::connect(
        transport,
        format!("{name} (in-process {what})"),
        spec.nodes_m.len(),
        scales,
        None,
    )?;
    checked(link, spec)
}

fn checked<T: ClientTransport + 'static>(
    link: ProtocolLink<T>,
    spec: &StructureSpec,
) -> Result<Box<dyn StructureLink>, String> {
    let client = link
        .client
        .as_ref()
        .ok_or("the structure session has ended")?;
    check_wetted_nodes(&client.handshake().surface, spec, &link.name)?;
    let whole = spec.body_nodes.len() == spec.body_node_count
        && spec.body_nodes.iter().enumerate().all(|(k, &j)| k == j);
    if whole {
        Ok(Box::new(link))
    } else {
        // a plate in a disk: the structure moves part of the body
        Ok(Box::new(SubsetLink::new(
            Box::new(link),
            spec.body_nodes.clone(),
            spec.body_node_count,
        )?))
    }
}

/// Refuses a structure whose wetted nodes are not the body's nodes (same order, within 1e-9
/// of the body's size): the fluid moves its own nodes by the structure's replies, node by node.
fn check_wetted_nodes(
    surface: &protocol::WettedSurface,
    spec: &StructureSpec,
    link: &str,
) -> Result<(), String> {
    let size = spec
        .nodes_m
        .iter()
        .map(|n| n[0].abs().max((n[1] - spec.centre_z_m).abs()))
        .fold(0.0, f64::max);
    let tol = 1e-9 * size;
    let c = &surface.node_coordinates_m;
    if surface.geometry != GeometryKind::Axisymmetric || c.len() != 2 * spec.nodes_m.len() {
        return Err(format!(
            "structure {link}: serves {} wetted nodes of a {:?} surface; body '{}' has {} axisymmetric nodes",
            surface.node_count(),
            surface.geometry,
            spec.name,
            spec.nodes_m.len()
        ));
    }
    for (i, n) in spec.nodes_m.iter().enumerate() {
        let (r, z) = (c[2 * i], c[2 * i + 1]);
        if (r - n[0]).hypot(z - n[1]) > tol {
            let id = surface.structure_node.get(i).copied().unwrap_or(i as u64);
            return Err(format!(
                "structure {link}: wetted node {i} (structure node {id}) is at (r, z) = ({r:e}, {z:e}) m, but node {i} of body '{}' is at ({:e}, {:e}) m: the structure must serve the body's own nodes, in the body's order (top axis point to bottom), within {tol:.1e} m",
                spec.name, n[0], n[1]
            ));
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
    /// The last window was accepted: say so with the next request.
    converged_pending: bool,
    /// The structure process and its iceoryx2 domain (cleaned after the process is gone).
    child: Option<(Child, IpcConfig)>,
    round_trip_s: f64,
    /// The structure's own solve time as it reports it (None once a reply lacks it).
    solve_s: Option<f64>,
}

impl<T: ClientTransport> ProtocolLink<T> {
    fn connect(
        transport: T,
        name: String,
        nodes: usize,
        scales: Scales,
        child: Option<(Child, IpcConfig)>,
    ) -> Result<Self, String> {
        let client = match Client::connect(
            transport,
            &ClientExpectations {
                nodes: Some(nodes),
                geometry: Some(GeometryKind::Axisymmetric),
            },
        ) {
            Ok(c) => c,
            Err(e) => {
                if let Some((child, cfg)) = child {
                    stop_structure(child, &cfg, Duration::from_secs(2));
                }
                return Err(format!("structure {name}: {e}"));
            }
        };
        Ok(ProtocolLink {
            client: Some(client),
            name,
            scales,
            reply: StepReply::default(),
            loads: vec![0.0; nodes],
            converged_pending: false,
            child,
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
    ) -> Result<InterfaceState, String> {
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
        let client = self
            .client
            .as_mut()
            .ok_or("the structure session has ended")?;
        let start = std::time::Instant::now();
        let result = client
            .step_into(&req, &mut self.reply)
            .map_err(|e| e.to_string());
        self.round_trip_s += start.elapsed().as_secs_f64();
        result?;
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

    /// Ends the session (the structure accepts the last result) and waits for its process;
    /// a structure that did not acknowledge the shutdown (hung, or dead) is killed at once,
    /// and what it left of the run's iceoryx2 domain is removed.
    pub fn finish(&mut self) -> Result<(), String> {
        let result = match self.client.take() {
            Some(c) => c
                .shutdown()
                .map(|_| ())
                .map_err(|e| format!("structure {}: {e}", self.name)),
            None => Ok(()),
        };
        if let Some((child, cfg)) = self.child.take() {
            let grace = if result.is_ok() {
                Duration::from_secs(2)
            } else {
                Duration::ZERO
            };
            stop_structure(child, &cfg, grace);
        }
        result
    }
}

impl<T: ClientTransport> StructureLink for ProtocolLink<T> {
    fn initialize(
        &mut self,
        pressures: &[f64],
        added_mass: Option<&[f64]>,
    ) -> Result<InterfaceState, String> {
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
    ) -> Result<InterfaceState, String> {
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

    fn accept(&mut self, _step: u64) -> Result<(), String> {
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
}

impl<T: ClientTransport> Drop for ProtocolLink<T> {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

/// Waits up to `grace` for a structure process to exit, kills it after that, and removes what
/// it left of the run's iceoryx2 domain (a killed process cannot clean up after itself).
fn stop_structure(mut child: Child, cfg: &IpcConfig, grace: Duration) {
    let started = std::time::Instant::now();
    let exited = loop {
        if let Ok(Some(_)) = child.try_wait() {
            break true;
        }
        if started.elapsed() >= grace {
            break false;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    if !exited {
        let _ = child.kill();
        let _ = child.wait();
    }
    if let Err(e) = protocol::ipc::clean_domain(cfg) {
        tracing::warn!("could not clean the structure's iceoryx2 domain: {e}");
    }
}

static RUN_COUNTER: AtomicU64 = AtomicU64::new(0);

/// A per-run iceoryx2 prefix (process id, time, counter): runs and tests never share one.
pub fn unique_prefix() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    format!(
        "bfsi{}x{nanos:x}x{}",
        std::process::id(),
        RUN_COUNTER.fetch_add(1, Ordering::Relaxed)
    )
}

/// The `struct-fe` binary next to the running executable (or on the PATH).
pub fn struct_fe_program() -> PathBuf {
    let here = std::env::current_exe()
        .ok()
        .and_then(|p| p.parent().map(Path::to_path_buf));
    match here.map(|d| d.join("struct-fe")).filter(|p| p.exists()) {
        Some(p) => p,
        None => PathBuf::from("struct-fe"),
    }
}

/// Opens one link per structure.
pub fn open_links(
    specs: &[StructureSpec],
    scales: Scales,
    mode: &StructureMode,
    run_dir: &Path,
    step_timeout_s: f64,
) -> Result<Vec<Box<dyn StructureLink>>, String> {
    let mut links: Vec<Box<dyn StructureLink>> = Vec::new();
    for spec in specs {
        let name = format!("'{}'", spec.name);
        match mode {
            StructureMode::InProcess => {
                let link = match in_process_structure(spec)? {
                    Structure::Rigid(s) => in_process_link(s, &name, "rigid body", spec, scales)?,
                    Structure::Fe(s) => in_process_link(s, &name, "finite elements", spec, scales)?,
                };
                links.push(link);
            }
            StructureMode::Process | StructureMode::Command(_) => {
                std::fs::create_dir_all(run_dir)
                    .map_err(|e| format!("{}: {e}", run_dir.display()))?;
                let file = run_dir.join(format!("structure-{}.toml", spec.name));
                std::fs::write(&file, structure_file(spec)?)
                    .map_err(|e| format!("{}: {e}", file.display()))?;
                let prefix = unique_prefix();
                let service = format!("bubblefsi/{}", spec.name);
                let file_arg = file.display().to_string();
                let (program, args): (String, Vec<String>) = match mode {
                    StructureMode::Command(cmd) => {
                        let mut parts = cmd
                            .split_whitespace()
                            .map(|a| a.replace("{structure_file}", &file_arg));
                        let program = parts.next().ok_or("--structure-cmd is empty")?;
                        (program, parts.collect())
                    }
                    _ => (
                        struct_fe_program().display().to_string(),
                        vec!["serve".into(), file_arg.clone()],
                    ),
                };
                let child = Command::new(&program)
                    .args(&args)
                    .args(["--prefix", &prefix, "--service", &service])
                    .stdin(Stdio::null())
                    // its own process group: a Ctrl-C at the terminal reaches the coordinator,
                    // which shuts the structure down cleanly
                    .process_group(0)
                    .spawn()
                    .map_err(|e| format!("cannot start the structure process {program}: {e}"))?;
                let pid = child.id();
                let mut child = child;
                let mut cfg = IpcConfig::new(prefix, service);
                cfg.step_timeout = Duration::from_secs_f64(step_timeout_s);
                // connect in short attempts, so that a program that exits at once (bad
                // arguments, a missing interpreter) is reported at once, not at the timeout
                let total = cfg.connect_timeout;
                cfg.connect_timeout = Duration::from_millis(500);
                let started = std::time::Instant::now();
                let transport = loop {
                    match IpcClientTransport::connect(&cfg) {
                        Ok(t) => break t,
                        Err(e) => {
                            if let Ok(Some(status)) = child.try_wait() {
                                stop_structure(child, &cfg, Duration::ZERO);
                                return Err(format!(
                                    "structure process {program} (pid {pid}) for body {name} exited ({status}) before serving; see its message above"
                                ));
                            }
                            if started.elapsed() >= total {
                                stop_structure(child, &cfg, Duration::ZERO);
                                return Err(format!(
                                    "structure process {program} (pid {pid}) for body {name}: {e}"
                                ));
                            }
                        }
                    }
                };
                links.push(checked(
                    ProtocolLink::connect(
                        transport,
                        format!("{name} (process {program}, pid {pid})"),
                        spec.nodes_m.len(),
                        scales,
                        Some((child, cfg)),
                    )?,
                    spec,
                )?);
            }
        }
    }
    Ok(links)
}
