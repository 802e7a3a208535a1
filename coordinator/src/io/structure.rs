//! Structures behind the coupling protocol: the in-process transport (`--structure
//! in-process`), the `struct-fe serve` process (`--structure process`, the default) or the
//! user's own program (`--structure-cmd`), all through `protocol::Client`
//! (`fluid_bem::link`), so that the three run the same messages. Writes each structure's
//! file (`docs/STRUCTURE.md`) from the case's structure spec.

use super::processes::{spawn_structures, ProcessError, StructureProcess, Supervision};
use crate::case::{
    FePlate, FeScheme, FeSphere, Scales, ShellMass, StructureKind, StructureSpec, WettedFaces,
};
use fluid_bem::coupling::{InterfaceState, LinkError, StructureLink};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;
use struct_fe::config::{
    ConfigError, FeFormulation, FeMesh, FeTable, MaterialTable, PlateTable, RigidTable,
    SphereTable, Structure, StructureFile, StructureFileKind, SupportTable, SurfaceGeometry,
    SurfaceTable,
};
use struct_fe::rigid::RigidBody;
use struct_fe::{SphereMesh, StructError};

/// Why a body's structure file could not be written or its structure built.
#[derive(Debug, thiserror::Error)]
pub enum StructureError {
    /// The body is a finite-element structure where a rigid body was asked for.
    #[error("body '{body}' is not a rigid body")]
    NotRigid {
        /// The body's name.
        body: String,
    },
    /// The hollow sphere's mesh could not be generated (to find its volume).
    #[error("structure of body '{body}': {source}")]
    Mesh {
        /// The body's name.
        body: String,
        /// struct-fe's error.
        source: StructError,
    },
    /// struct-fe's schema could not be written as TOML.
    #[error("structure file of body '{body}': {source}")]
    Serialize {
        /// The body's name.
        body: String,
        /// The TOML writer's error.
        source: toml::ser::Error,
    },
    /// struct-fe refused the structure file.
    #[error("structure file of body '{body}': {source}")]
    File {
        /// The body's name.
        body: String,
        /// struct-fe's error, naming the key.
        source: ConfigError,
    },
    /// struct-fe could not build the structure the file describes.
    #[error("structure of body '{body}': {source}")]
    Build {
        /// The body's name.
        body: String,
        /// struct-fe's error.
        source: ConfigError,
    },
}

/// Why the links to a case's structures could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum OpenLinksError {
    /// An in-process structure could not be built.
    #[error(transparent)]
    Structure(#[from] StructureError),
    /// A structure process could not be started.
    #[error(transparent)]
    Process(#[from] ProcessError),
    /// The protocol's session with a structure could not be opened.
    #[error(transparent)]
    Connect(#[from] fluid_bem::link::ConnectError),
}

/// Where structures run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StructureMode {
    /// In this process, behind the protocol's in-process transport (`--structure in-process`).
    InProcess,
    /// A `struct-fe serve` process each, over iceoryx2 (the default).
    Process,
    /// The user's program and arguments; `--prefix P --service S` are appended, and
    /// `{structure_file}` in the arguments is replaced by the path of the structure file the
    /// coordinator writes (`docs/STRUCTURE.md`).
    Command(String),
}

/// The rigid body a structure spec describes (SI), built from its structure file.
pub fn rigid_body(spec: &StructureSpec) -> Result<RigidBody, StructureError> {
    match in_process_structure(spec)? {
        Structure::Rigid(server) => Ok(server.into_body()),
        Structure::Fe(_) => Err(StructureError::NotRigid {
            body: spec.name.clone(),
        }),
    }
}

/// The structure a spec describes, built in this process from the very text of its structure
/// file (`structure_file`), so that `--structure in-process` and `--structure process` run
/// the same structure, bit for bit.
pub fn in_process_structure(spec: &StructureSpec) -> Result<Structure, StructureError> {
    let text = structure_file(spec)?;
    let file = struct_fe::config::parse(&text).map_err(|source| StructureError::File {
        body: spec.name.clone(),
        source,
    })?;
    struct_fe::config::build(file, Path::new(".")).map_err(|source| StructureError::Build {
        body: spec.name.clone(),
        source,
    })
}

/// The `struct-fe serve` file for a structure spec (`docs/STRUCTURE.md`): struct-fe's own
/// schema (`struct_fe::config::StructureFile`) written with serde, under a comment saying
/// what it is.
pub fn structure_file(spec: &StructureSpec) -> Result<String, StructureError> {
    let (what, file) = match &spec.kind {
        StructureKind::Rigid { mass_kg } => (
            "a rigid body translating along the axis".to_string(),
            rigid_file(spec, *mass_kg),
        ),
        StructureKind::FeSphere(fe) => fe_sphere_file(spec, fe)?,
        StructureKind::FePlate(fe) => (
            format!(
                "the elastic centre of a disk, clamped at r = {} m",
                fe.flexible_radius_m
            ),
            fe_plate_file(fe),
        ),
    };
    let text = toml::to_string(&file).map_err(|source| StructureError::Serialize {
        body: spec.name.clone(),
        source,
    })?;
    Ok(format!(
        "# Written by bubblefsi for body \"{}\" ({what}).\n{text}",
        spec.name
    ))
}

/// struct-fe's `[fe.material]` table.
fn material_table(e: f64, nu: f64, density: f64, ra: f64, rb: f64) -> MaterialTable {
    MaterialTable {
        youngs_modulus_pa: e,
        poisson_ratio: nu,
        density_kg_m3: density,
        rayleigh_alpha_per_s: ra,
        rayleigh_beta_s: rb,
    }
}

/// struct-fe's `[fe] scheme` value.
fn scheme_value(scheme: FeScheme) -> toml::Value {
    let table = |key: &str, v: f64| {
        let mut t = toml::value::Table::new();
        t.insert(key.to_string(), toml::Value::Float(v));
        toml::Value::Table(t)
    };
    match scheme {
        FeScheme::AverageAcceleration => toml::Value::String("average-acceleration".into()),
        FeScheme::Hht { alpha } => table("hht_alpha", alpha),
        FeScheme::GeneralizedAlpha { rho_inf } => table("generalized_alpha_rho_inf", rho_inf),
    }
}

/// An `[fe]` table with nothing but its mesh kind, material, formulation and scheme set.
fn fe_table(
    mesh: FeMesh,
    material: MaterialTable,
    formulation: crate::case::FeFormulation,
    scheme: FeScheme,
) -> FeTable {
    FeTable {
        mesh,
        plate: None,
        sphere: None,
        gmsh_file: None,
        material,
        rim_material: None,
        formulation: Some(match formulation {
            crate::case::FeFormulation::IncompatibleModes => FeFormulation::IncompatibleModes,
            crate::case::FeFormulation::BBar => FeFormulation::BBar,
            crate::case::FeFormulation::Plain => FeFormulation::Plain,
        }),
        mass_matrix: None,
        scheme: Some(scheme_value(scheme)),
        initial_state: None,
        wetted_group: None,
        supports: Vec::new(),
        rigid_regions: None,
        internal_pressure_pa: None,
        internal_pressure_group: None,
        gravity_m_s2: None,
    }
}

/// The elastic plate of a `kind = "fe"` disk: struct-fe's plate mesh over the flexible centre
/// (the body's own face radii there, uniform), clamped at its edge (every node at the
/// flexible radius, through the thickness), wetted on the body's wetted faces; a dry face
/// carries its pressure. No gravity: the plate's weight is carried by its supports (linear
/// elasticity: a static sag that the bubble's loads add to, not change).
fn fe_plate_file(fe: &FePlate) -> StructureFile {
    let (wetted, dry) = match fe.wetted_faces {
        WettedFaces::Both => ("faces", None),
        WettedFaces::Bottom => ("bottom", Some("top")),
        WettedFaces::Top => ("top", Some("bottom")),
    };
    let material = material_table(
        fe.youngs_modulus_pa,
        fe.poisson_ratio,
        fe.density_kg_m3,
        fe.rayleigh_alpha_per_s,
        fe.rayleigh_beta_s,
    );
    let mut table = fe_table(FeMesh::Plate, material, fe.formulation, fe.scheme);
    table.wetted_group = Some(wetted.to_string());
    if let Some(g) = dry {
        table.internal_pressure_pa = Some(fe.dry_face_pressure_pa);
        table.internal_pressure_group = Some(g.to_string());
    }
    table.supports = vec![SupportTable {
        group: "edge".into(),
        fix_r: true,
        fix_z: true,
    }];
    table.plate = Some(PlateTable {
        flexible_radius_m: fe.flexible_radius_m,
        thickness_m: fe.thickness_m,
        radial_elements: fe.radial_elements,
        thickness_elements: fe.thickness_elements,
        rigid_outer_radius_m: None,
        rigid_radial_elements: 0,
        z_bottom_m: fe.z_bottom_m,
    });
    StructureFile {
        kind: StructureFileKind::Fe,
        rigid: None,
        surface: None,
        fe: Some(table),
    }
}

fn rigid_file(spec: &StructureSpec, mass_kg: f64) -> StructureFile {
    let a = spec.nodes_m.iter().map(|n| n[0]).fold(0.0, f64::max);
    let i = 0.4 * mass_kg * a * a;
    let dof = |d: &str| toml::Value::String(d.to_string());
    StructureFile {
        kind: StructureFileKind::Rigid,
        rigid: Some(RigidTable {
            mass_kg,
            centre_of_mass_m: [0.0, 0.0, spec.centre_z_m],
            inertia_kg_m2: [[i, 0.0, 0.0], [0.0, i, 0.0], [0.0, 0.0, i]],
            gravity_m_s2: [0.0, 0.0, -spec.gravity_m_s2],
            dofs: ["fixed", "fixed", "free", "fixed", "fixed", "fixed"]
                .into_iter()
                .map(dof)
                .collect(),
            initial_velocity_m_s: None,
            initial_angular_velocity_rad_s: None,
        }),
        surface: Some(SurfaceTable {
            geometry: SurfaceGeometry::Axisymmetric,
            nodes_m: spec.nodes_m.iter().map(|n| n.to_vec()).collect(),
            triangles: Vec::new(),
            quads: Vec::new(),
        }),
        fe: None,
    }
}

/// The hollow sphere of a `kind = "fe"` body: free (no supports), its outer surface the body's
/// meridian (same polar angles, top pole to bottom pole), the interior pressurised, gravity
/// on the shell's mass. A total mass becomes the density of the mesh's own volume, so that the
/// model weighs exactly that mass. Returns what it is (for the file's comment) and the file.
fn fe_sphere_file(
    spec: &StructureSpec,
    fe: &FeSphere,
) -> Result<(String, StructureFile), StructureError> {
    let mesh = SphereMesh {
        inner_radius_m: fe.radius_m - fe.thickness_m,
        outer_radius_m: fe.radius_m,
        circumferential_elements: fe.circumferential_elements,
        thickness_elements: fe.thickness_elements,
        centre_z_m: spec.centre_z_m,
    };
    let mut what = "a free hollow elastic sphere whose outer surface is the body".to_string();
    let density = match fe.shell {
        ShellMass::DensityKgM3(d) => d,
        ShellMass::TotalKg(m) => {
            let grid = mesh.generate().map_err(|source| StructureError::Mesh {
                body: spec.name.clone(),
                source,
            })?;
            let volume: f64 = (0..grid.elements.len())
                .map(|e| struct_fe::element::volume(&grid.element_coordinates(e)))
                .sum();
            what += &format!(
                "; its density is the total mass {m} kg over the mesh volume {volume} m^3"
            );
            m / volume
        }
    };
    let material = material_table(
        fe.youngs_modulus_pa,
        fe.poisson_ratio,
        density,
        fe.rayleigh_alpha_per_s,
        fe.rayleigh_beta_s,
    );
    let mut table = fe_table(FeMesh::Sphere, material, fe.formulation, fe.scheme);
    table.internal_pressure_pa = Some(fe.internal_pressure_pa);
    table.gravity_m_s2 = Some([0.0, 0.0, -spec.gravity_m_s2]);
    table.sphere = Some(SphereTable {
        inner_radius_m: mesh.inner_radius_m,
        outer_radius_m: mesh.outer_radius_m,
        circumferential_elements: mesh.circumferential_elements,
        thickness_elements: mesh.thickness_elements,
        centre_z_m: mesh.centre_z_m,
    });
    Ok((
        what,
        StructureFile {
            kind: StructureFileKind::Fe,
            rigid: None,
            surface: None,
            fe: Some(table),
        },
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
    ) -> Result<InterfaceState, LinkError> {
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
    ) -> Result<InterfaceState, LinkError> {
        self.link
            .advance(step, t, dt, iteration, pressures, added_mass)
    }
    fn accepts_added_mass(&self) -> bool {
        self.link.accepts_added_mass()
    }
    fn accept(&mut self, step: u64) -> Result<(), LinkError> {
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
    fn finish(&mut self) -> Result<(), LinkError> {
        let result = self.link.finish();
        if let Some(p) = self.process.take() {
            let grace = if result.is_ok() {
                Duration::from_secs(2)
            } else {
                Duration::ZERO
            };
            let _ = p.stop(grace);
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
    supervision: Supervision,
) -> Result<Vec<Box<dyn StructureLink>>, OpenLinksError> {
    let mut links: Vec<Box<dyn StructureLink>> = Vec::new();
    if *mode == StructureMode::InProcess {
        for spec in specs {
            let ep = crate::case::structure_endpoint(spec, format!("'{}'", spec.name));
            let link = match in_process_structure(spec)? {
                Structure::Rigid(s) => fluid_bem::link::local_link(s, "rigid body", &ep, scales),
                Structure::Fe(s) => fluid_bem::link::local_link(s, "finite elements", &ep, scales),
            };
            links.push(link.map_err(OpenLinksError::Connect)?);
        }
        return Ok(links);
    }
    let processes = spawn_structures(specs, mode, run_dir, supervision, &unique_prefix())?;
    // connect in order; a process that exits before serving is reported at once
    let mut pending = processes.into_iter();
    while let Some(mut process) = pending.next() {
        let ep = process.endpoint.clone();
        let result = {
            let mut abort = || process.exited_before_serving();
            fluid_bem::link::connect_ipc(
                &ep,
                scales,
                &mut abort,
                Some(&crate::io::run::INTERRUPTED),
            )
        };
        match result {
            Ok(link) => links.push(Box::new(SupervisedLink {
                link,
                process: Some(process),
            })),
            Err(e) => {
                // the links opened so far shut their structures down on drop; this one and
                // the rest are killed
                let _ = process.stop(Duration::ZERO);
                for p in pending {
                    let _ = p.stop(Duration::ZERO);
                }
                return Err(OpenLinksError::Connect(e));
            }
        }
    }
    Ok(links)
}
