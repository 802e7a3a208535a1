//! Structures behind the coupling protocol: the in-process transport (`--structure
//! in-process`), the `struct-fe serve` process (`--structure process`, the default) or the
//! user's own program (`--structure-cmd`), all through `protocol::Client`
//! (`fluid_bem::link`), so that the three run the same messages. Writes each structure's
//! file (`docs/STRUCTURE.md`) from the case's structure spec.

use super::processes::{spawn_structures, StructureProcess};
use fluid_bem::case::{
    FePlate, FeScheme, FeSphere, Scales, ShellMass, StructureKind, StructureSpec, WettedFaces,
};
use fluid_bem::coupling::{InterfaceState, StructureLink};
use fluid_bem::input::StructureEndpoint;
use std::path::{Path, PathBuf};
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

/// The endpoint of a structure spec with no transport yet (`label` names it in messages).
pub fn endpoint(spec: &StructureSpec, label: String) -> StructureEndpoint {
    StructureEndpoint {
        body: spec.body,
        label,
        nodes_m: spec.nodes_m.clone(),
        body_nodes: spec.body_nodes.clone(),
        body_node_count: spec.body_node_count,
        centre_z_m: spec.centre_z_m,
        ipc: None,
    }
}

/// A structure link together with the process that serves it: dropping it ends the session,
/// then waits for the process (2 s after an acknowledged shutdown, none after a failed one),
/// kills it if it is still there and removes what it left of the run's iceoryx2 domain.
struct SupervisedLink {
    link: Box<dyn StructureLink>,
    process: Option<StructureProcess>,
}

impl StructureLink for SupervisedLink {
    fn initialize(
        &mut self,
        pressures: &[f64],
        added_mass: Option<&[f64]>,
    ) -> Result<InterfaceState, String> {
        self.link.initialize(pressures, added_mass)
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
        self.link
            .advance(step, t, dt, iteration, pressures, added_mass)
    }
    fn accepts_added_mass(&self) -> bool {
        self.link.accepts_added_mass()
    }
    fn accept(&mut self, step: u64) -> Result<(), String> {
        self.link.accept(step)
    }
    fn name(&self) -> String {
        self.link.name()
    }
    fn round_trip_seconds(&self) -> f64 {
        self.link.round_trip_seconds()
    }
    fn solve_seconds(&self) -> Option<f64> {
        self.link.solve_seconds()
    }
    fn finish(&mut self) -> Result<(), String> {
        let result = self.link.finish();
        if let Some(p) = self.process.take() {
            let grace = if result.is_ok() {
                Duration::from_secs(2)
            } else {
                Duration::ZERO
            };
            p.stop(grace);
        }
        result
    }
}

impl Drop for SupervisedLink {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

/// Opens one link per structure, for a fluid in this process: in-process structures, or
/// structure processes (started here) reached over iceoryx2.
pub fn open_links(
    specs: &[StructureSpec],
    scales: Scales,
    mode: &StructureMode,
    run_dir: &Path,
    step_timeout_s: f64,
) -> Result<Vec<Box<dyn StructureLink>>, String> {
    let mut links: Vec<Box<dyn StructureLink>> = Vec::new();
    if *mode == StructureMode::InProcess {
        for spec in specs {
            let ep = endpoint(spec, format!("'{}'", spec.name));
            links.push(match in_process_structure(spec)? {
                Structure::Rigid(s) => fluid_bem::link::local_link(s, "rigid body", &ep, scales)?,
                Structure::Fe(s) => fluid_bem::link::local_link(s, "finite elements", &ep, scales)?,
            });
        }
        return Ok(links);
    }
    let processes = spawn_structures(specs, mode, run_dir, step_timeout_s, &unique_prefix())?;
    // connect in order; a process that exits before serving is reported at once
    let mut pending = processes.into_iter();
    while let Some(mut process) = pending.next() {
        let ep = process.endpoint.clone();
        let result = {
            let mut abort = || process.exited_before_serving();
            fluid_bem::link::connect_ipc(&ep, scales, &mut abort)
        };
        match result {
            Ok(link) => links.push(Box::new(SupervisedLink {
                link,
                process: Some(process),
            })),
            Err(e) => {
                // the links opened so far shut their structures down on drop; this one and
                // the rest are killed
                process.stop(Duration::ZERO);
                for p in pending {
                    p.stop(Duration::ZERO);
                }
                return Err(e);
            }
        }
    }
    Ok(links)
}
