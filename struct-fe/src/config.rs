//! Structure files (TOML, SI): what `struct-fe serve` reads. A file describes either a rigid
//! body (`kind = "rigid"`, tables `[rigid]` and `[surface]`) or an axisymmetric finite-element
//! model (`kind = "fe"`, table `[fe]`). Every key is documented in `docs/STRUCTURE.md`.
//!
//! Errors are one line and name the key (`rigid.mass_kg = -1: ...`); syntax errors and unknown
//! keys carry the line and column.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::dynamics::{InitialState, TimeScheme, TransientSolver};
use crate::element::{Formulation, MassMatrix};
use crate::material::Material;
use crate::mesh::{PlateMesh, SphereMesh};
use crate::model::{EdgePressure, Model, ModelSpec, Support};
use crate::rigid::{is_symmetric_positive_definite, Dof, RigidBody, RigidBodySpec, RigidSurface};
use crate::server::{FeServer, RigidServer};

/// A structure file that cannot be used: the message names the key (or line) at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ConfigError(pub String);

fn err<T>(msg: impl Into<String>) -> Result<T, ConfigError> {
    Err(ConfigError(msg.into()))
}

/// `"a"`, `"a" or "b"`, `"a", "b" or "c"`: the values a key takes, for a message.
fn quoted_alternatives(values: &[&str]) -> String {
    let quoted: Vec<String> = values.iter().map(|v| format!("\"{v}\"")).collect();
    match quoted.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    }
}

/// A key whose value is one of a few strings, as an enum: the spellings of the file (read and
/// written identically), [`as_str`](StructureFileKind::as_str), and a refusal of any other value
/// that names the key and lists the values it takes.
macro_rules! string_key {
    (
        $(#[$meta:meta])*
        $name:ident, $key:literal {
            $($(#[$vmeta:meta])* $variant:ident = $text:literal,)+
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
        #[serde(try_from = "String", into = "&'static str")]
        pub enum $name {
            $($(#[$vmeta])* $variant,)+
        }

        impl $name {
            /// Every value, in the order messages list them.
            pub const ALL: &'static [$name] = &[$($name::$variant,)+];

            /// The value as the file spells it.
            pub fn as_str(self) -> &'static str {
                match self {
                    $($name::$variant => $text,)+
                }
            }
        }

        impl From<$name> for &'static str {
            fn from(value: $name) -> Self {
                value.as_str()
            }
        }

        impl std::str::FromStr for $name {
            type Err = ConfigError;

            fn from_str(text: &str) -> Result<Self, ConfigError> {
                Self::ALL
                    .iter()
                    .copied()
                    .find(|v| v.as_str() == text)
                    .ok_or_else(|| {
                        let values: Vec<&str> = Self::ALL.iter().map(|v| v.as_str()).collect();
                        ConfigError(format!(
                            "{} = \"{text}\": expected {}",
                            $key,
                            quoted_alternatives(&values)
                        ))
                    })
            }
        }

        impl TryFrom<String> for $name {
            type Error = ConfigError;

            fn try_from(text: String) -> Result<Self, ConfigError> {
                text.parse()
            }
        }
    };
}

string_key! {
    /// `kind`: what the file describes.
    StructureFileKind, "kind" {
        /// A rigid body (tables `[rigid]` and `[surface]`).
        Rigid = "rigid",
        /// An axisymmetric finite-element model (table `[fe]`).
        Fe = "fe",
    }
}

pub mod shell;

string_key! {
    /// `surface.geometry`: how a rigid body's wetted surface is given.
    SurfaceGeometry, "surface.geometry" {
        /// A meridian, nodes (r, z) from the top axis point to the bottom one.
        Axisymmetric = "axisymmetric",
        /// 3D nodes (x, y, z) with triangles and quadrilaterals.
        ThreeDimensional = "3d",
    }
}

string_key! {
    /// `fe.mesh`: where the finite-element mesh comes from.
    FeMesh, "fe.mesh" {
        /// Generated from `[fe.plate]` ([`PlateMesh`]).
        Plate = "plate",
        /// Generated from `[fe.sphere]` ([`SphereMesh`]).
        Sphere = "sphere",
        /// Read from `fe.gmsh_file`.
        Gmsh = "gmsh",
    }
}

string_key! {
    /// `fe.formulation`: the element formulation ([`Formulation`]).
    FeFormulation, "fe.formulation" {
        /// Incompatible modes (the default; no shear locking in thin plates).
        IncompatibleModes = "incompatible-modes",
        /// Mean dilatation (nearly incompressible materials).
        BBar = "b-bar",
        /// The plain bilinear element.
        Plain = "plain",
    }
}

string_key! {
    /// `fe.mass_matrix` ([`MassMatrix`]).
    FeMassMatrix, "fe.mass_matrix" {
        /// Consistent mass (the default).
        Consistent = "consistent",
        /// Lumped (diagonal) mass.
        Lumped = "lumped",
    }
}

string_key! {
    /// `fe.initial_state`: how the transient run starts ([`InitialState`]).
    FeInitialState, "fe.initial_state" {
        /// At rest, u = v = 0 (the default).
        Rest = "rest",
        /// Static equilibrium under the initial loads.
        StaticEquilibrium = "static-equilibrium",
    }
}

/// The whole file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StructureFile {
    /// What the file describes.
    pub kind: StructureFileKind,
    /// `[rigid]`: a rigid body's mass properties and constraints.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rigid: Option<RigidTable>,
    /// `[surface]`: a rigid body's wetted surface.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub surface: Option<SurfaceTable>,
    /// `[fe]`: a finite-element model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fe: Option<FeTable>,
}

/// `[rigid]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidTable {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass in the reference configuration, m.
    pub centre_of_mass_m: [f64; 3],
    /// Inertia tensor about the centre of mass, body axes, kg m^2.
    pub inertia_kg_m2: [[f64; 3]; 3],
    /// Gravitational acceleration, m/s^2.
    pub gravity_m_s2: [f64; 3],
    /// x, y, z, rx, ry, rz: "free", "fixed" or a prescribed-velocity table.
    pub dofs: Vec<toml::Value>,
    /// Initial velocity of the centre of mass, m/s (default 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_velocity_m_s: Option<[f64; 3]>,
    /// Initial angular velocity, rad/s (default 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_angular_velocity_rad_s: Option<[f64; 3]>,
}

/// `[surface]` (rigid bodies).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceTable {
    /// How the surface is given.
    pub geometry: SurfaceGeometry,
    /// Nodes, m: [r, z] (axisymmetric) or [x, y, z] (3d).
    pub nodes_m: Vec<Vec<f64>>,
    /// 3d: triangles as node indices from 0, counter-clockwise seen from the liquid.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub triangles: Vec<[usize; 3]>,
    /// 3d: quadrilaterals, likewise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub quads: Vec<[usize; 4]>,
}

/// `[fe]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeTable {
    /// Where the mesh comes from.
    pub mesh: FeMesh,
    /// `[fe.plate]`, with `mesh = "plate"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plate: Option<PlateTable>,
    /// `[fe.sphere]`, with `mesh = "sphere"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sphere: Option<SphereTable>,
    /// Gmsh file (relative paths from the structure file's folder).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gmsh_file: Option<PathBuf>,
    /// The material.
    pub material: MaterialTable,
    /// Material of a plate's rigid rim (default: `material`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rim_material: Option<MaterialTable>,
    /// Element formulation (default: incompatible modes).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub formulation: Option<FeFormulation>,
    /// Mass matrix (default: consistent).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass_matrix: Option<FeMassMatrix>,
    /// "average-acceleration" (default), `{ hht_alpha = .. }` or
    /// `{ generalized_alpha_rho_inf = .. }`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scheme: Option<toml::Value>,
    /// How the run starts (default: at rest).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_state: Option<FeInitialState>,
    /// Edge group in contact with the liquid (default: the generated mesh's wetted face).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wetted_group: Option<String>,
    /// Fixed displacement components.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub supports: Vec<SupportTable>,
    /// Element groups that move as one rigid body (default: a plate's rim).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rigid_regions: Option<Vec<String>>,
    /// Constant pressure on `internal_pressure_group`, Pa.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub internal_pressure_pa: Option<f64>,
    /// Edge group of the constant pressure (default: the generated mesh's dry face).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub internal_pressure_group: Option<String>,
    /// Gravitational acceleration `[x, y, z]`, m/s^2, along the axis (default none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gravity_m_s2: Option<[f64; 3]>,
}

/// `[fe.plate]`: the parameters of [`PlateMesh`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlateTable {
    /// Radius of the flexible part, m.
    pub flexible_radius_m: f64,
    /// Thickness, m.
    pub thickness_m: f64,
    /// Elements along the radius of the flexible part.
    pub radial_elements: usize,
    /// Elements through the thickness.
    pub thickness_elements: usize,
    /// Outer radius of a rigid rim, m (none: no rim).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rigid_outer_radius_m: Option<f64>,
    /// Elements along the radius of the rim.
    #[serde(default)]
    pub rigid_radial_elements: usize,
    /// Height of the bottom face, m.
    #[serde(default)]
    pub z_bottom_m: f64,
}

/// `[fe.sphere]`: the parameters of [`SphereMesh`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereTable {
    /// Inner radius, m.
    pub inner_radius_m: f64,
    /// Outer radius, m.
    pub outer_radius_m: f64,
    /// Elements along the meridian, pole to pole.
    pub circumferential_elements: usize,
    /// Elements through the thickness.
    pub thickness_elements: usize,
    /// Height of the centre on the axis, m.
    #[serde(default)]
    pub centre_z_m: f64,
}

/// `[fe.material]`: isotropic, linear elastic, Rayleigh damping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialTable {
    /// Young's modulus, Pa.
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Density, kg/m^3.
    pub density_kg_m3: f64,
    /// Mass-proportional Rayleigh coefficient alpha, 1/s.
    #[serde(default)]
    pub rayleigh_alpha_per_s: f64,
    /// Stiffness-proportional Rayleigh coefficient beta, s.
    #[serde(default)]
    pub rayleigh_beta_s: f64,
}

/// One entry of `fe.supports`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportTable {
    /// Node group of the mesh.
    pub group: String,
    /// Fix the radial displacement u_r.
    #[serde(default)]
    pub fix_r: bool,
    /// Fix the axial displacement u_z.
    #[serde(default)]
    pub fix_z: bool,
}

/// A structure ready to serve (built once per process: the variants' sizes do not matter).
#[allow(clippy::large_enum_variant)]
pub enum Structure {
    /// A rigid body.
    Rigid(RigidServer),
    /// A finite-element model.
    Fe(FeServer),
}

impl Structure {
    /// One-line description for logs.
    pub fn describe(&self) -> String {
        use protocol::StructureSolver as _;
        match self {
            Structure::Rigid(s) => format!(
                "rigid body of {} kg, {} wetted nodes",
                s.body().spec.mass_kg,
                s.wetted_surface().node_count()
            ),
            Structure::Fe(s) => format!(
                "finite-element model: {} elements, {} equations, {} wetted nodes",
                s.solver().model().mesh.elements.len(),
                s.solver().model().equations(),
                s.wetted_surface().node_count()
            ),
        }
    }
}

/// Parses the TOML text (syntax errors and unknown keys with line and column).
pub fn parse(text: &str) -> Result<StructureFile, ConfigError> {
    parse_as(text)
}

/// Parses TOML text into `T` (syntax errors and unknown keys with line and column).
fn parse_as<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, ConfigError> {
    toml::from_str::<T>(text).map_err(|e| {
        let at = e
            .span()
            .map(|s| {
                let before = &text[..s.start.min(text.len())];
                let line = before.matches('\n').count() + 1;
                let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
                format!("line {line}, column {column}: ")
            })
            .unwrap_or_default();
        ConfigError(format!("{at}{}", e.message().trim().replace('\n', " ")))
    })
}

/// Reads, parses and builds the structure of a file (the file name prefixes every message).
pub fn load(path: &Path) -> Result<Structure, ConfigError> {
    let name = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| ConfigError(format!("{name}: {e}")))?;
    let file = parse(&text).map_err(|e| ConfigError(format!("{name}: {}", e.0)))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    build(file, dir).map_err(|e| ConfigError(format!("{name}: {}", e.0)))
}

/// What `struct-fe serve` serves: a structure of [`load`] (`kind = "rigid"` or `"fe"`), or a
/// shell model (`kind = "shell"`, [`shell`]). Kept apart from [`Structure`] so that the
/// in-process users of [`Structure`] and [`StructureFile`] are unchanged.
#[allow(clippy::large_enum_variant)]
pub enum Served {
    /// A rigid body or an axisymmetric finite-element model.
    Structure(Structure),
    /// A shell model.
    Shell(crate::shell::serve::ShellServer),
}

impl Served {
    /// One-line description for logs.
    pub fn describe(&self) -> String {
        use protocol::StructureSolver as _;
        match self {
            Served::Structure(s) => s.describe(),
            Served::Shell(s) => format!(
                "shell model: {} equations, {} wetted nodes",
                s.solver().equations(),
                s.wetted_surface().node_count()
            ),
        }
    }
}

/// Reads a structure file of any kind: `kind = "shell"` files by [`shell::parse`] and
/// [`shell::build`], the others by [`load`].
pub fn load_served(path: &Path) -> Result<Served, ConfigError> {
    let name = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| ConfigError(format!("{name}: {e}")))?;
    let is_shell = toml::from_str::<toml::Table>(&text)
        .ok()
        .and_then(|t| t.get("kind").and_then(|k| k.as_str().map(|k| k == "shell")))
        .unwrap_or(false);
    if !is_shell {
        return load(path).map(Served::Structure);
    }
    let file = shell::parse(&text).map_err(|e| ConfigError(format!("{name}: {}", e.0)))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    shell::build(file.shell, dir)
        .map(Served::Shell)
        .map_err(|e| ConfigError(format!("{name}: {}", e.0)))
}

/// Builds the structure (`dir`: where relative file names start).
pub fn build(file: StructureFile, dir: &Path) -> Result<Structure, ConfigError> {
    match file.kind {
        StructureFileKind::Rigid => {
            if file.fe.is_some() {
                return err("[fe] is for kind = \"fe\"; a rigid body has [rigid] and [surface]");
            }
            let Some(rigid) = file.rigid else {
                return err("kind = \"rigid\" needs a [rigid] table");
            };
            let Some(surface) = file.surface else {
                return err("kind = \"rigid\" needs a [surface] table");
            };
            Ok(Structure::Rigid(RigidServer::new(build_rigid(
                rigid, surface,
            )?)))
        }
        StructureFileKind::Fe => {
            if file.rigid.is_some() || file.surface.is_some() {
                return err(
                    "[rigid] and [surface] are for kind = \"rigid\"; a finite-element model has [fe]",
                );
            }
            let Some(fe) = file.fe else {
                return err("kind = \"fe\" needs an [fe] table");
            };
            Ok(Structure::Fe(FeServer::new(build_fe(fe, dir)?)))
        }
    }
}

fn finite(key: &str, v: &[f64]) -> Result<(), ConfigError> {
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return err(format!("{key}: {x} is not a finite number"));
    }
    Ok(())
}

fn number(key: &str, v: &toml::Value) -> Result<f64, ConfigError> {
    match v {
        toml::Value::Float(x) if x.is_finite() => Ok(*x),
        toml::Value::Integer(i) => Ok(*i as f64),
        other => err(format!("{key}: expected a finite number, got {other}")),
    }
}

fn numbers(key: &str, v: &toml::Value) -> Result<Vec<f64>, ConfigError> {
    match v {
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .map(|(i, x)| number(&format!("{key}[{i}]"), x))
            .collect(),
        other => err(format!("{key}: expected an array of numbers, got {other}")),
    }
}

const DOF_NAMES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

fn parse_dof(i: usize, v: &toml::Value) -> Result<Dof, ConfigError> {
    let key = format!("rigid.dofs[{i}] ({})", DOF_NAMES[i]);
    match v {
        toml::Value::String(s) if s == "free" => Ok(Dof::Free),
        toml::Value::String(s) if s == "fixed" => Ok(Dof::Fixed),
        toml::Value::Table(t) => {
            if let Some(k) = t
                .keys()
                .find(|k| *k != "prescribed_times_s" && *k != "prescribed_velocities")
            {
                return err(format!(
                    "{key}: unknown key `{k}` (expected prescribed_times_s, prescribed_velocities)"
                ));
            }
            let get = |k: &str| {
                t.get(k)
                    .ok_or_else(|| ConfigError(format!("{key}: missing `{k}`")))
                    .and_then(|v| numbers(&format!("{key}.{k}"), v))
            };
            let times = get("prescribed_times_s")?;
            let vels = get("prescribed_velocities")?;
            if times.is_empty() || times.len() != vels.len() {
                return err(format!(
                    "{key}: prescribed_times_s and prescribed_velocities need the same number (>= 1) of samples, got {} and {}",
                    times.len(),
                    vels.len()
                ));
            }
            if let Some(w) = times.windows(2).position(|w| w[1] <= w[0]) {
                return err(format!(
                    "{key}.prescribed_times_s must increase strictly (sample {} is {} s, sample {} is {} s)",
                    w,
                    times[w],
                    w + 1,
                    times[w + 1]
                ));
            }
            Ok(Dof::Prescribed(times.into_iter().zip(vels).collect()))
        }
        other => err(format!(
            "{key}: expected \"free\", \"fixed\" or {{ prescribed_times_s = [...], prescribed_velocities = [...] }}, got {other}"
        )),
    }
}

fn build_surface(s: SurfaceTable) -> Result<RigidSurface, ConfigError> {
    let n = s.nodes_m.len();
    match s.geometry {
        SurfaceGeometry::Axisymmetric => {
            if !s.triangles.is_empty() || !s.quads.is_empty() {
                return err("surface.triangles / surface.quads are for geometry = \"3d\"; an axisymmetric meridian is its node sequence");
            }
            if n < 2 {
                return err(format!(
                    "surface.nodes_m: an axisymmetric meridian needs at least 2 nodes (got {n})"
                ));
            }
            let mut nodes = Vec::with_capacity(n);
            for (i, p) in s.nodes_m.iter().enumerate() {
                let key = format!("surface.nodes_m[{i}]");
                let [r, z] = p[..] else {
                    return err(format!(
                        "{key}: an axisymmetric node is [r, z] (got {} values)",
                        p.len()
                    ));
                };
                finite(&key, &[r, z])?;
                if r < 0.0 {
                    return err(format!("{key}: r = {r} m < 0"));
                }
                nodes.push([r, z]);
            }
            if let Some(i) = nodes.windows(2).position(|w| w[0] == w[1]) {
                return err(format!(
                    "surface.nodes_m[{}] and [{}] coincide: a segment of zero length",
                    i,
                    i + 1
                ));
            }
            let surface = RigidSurface::Axisymmetric { nodes };
            let RigidSurface::Axisymmetric { nodes } = &surface else {
                unreachable!()
            };
            if nodes[0][0] == 0.0 && nodes[n - 1][0] == 0.0 && surface.volume() <= 0.0 {
                return err("surface.nodes_m: the closed meridian encloses a negative volume: order the nodes from the top axis point to the bottom one (liquid outside)");
            }
            Ok(surface)
        }
        SurfaceGeometry::ThreeDimensional => {
            let mut nodes = Vec::with_capacity(n);
            for (i, p) in s.nodes_m.iter().enumerate() {
                let key = format!("surface.nodes_m[{i}]");
                let [x, y, z] = p[..] else {
                    return err(format!(
                        "{key}: a 3d node is [x, y, z] (got {} values)",
                        p.len()
                    ));
                };
                finite(&key, &[x, y, z])?;
                nodes.push([x, y, z]);
            }
            if s.triangles.is_empty() && s.quads.is_empty() {
                return err("surface: a 3d surface needs triangles and/or quads");
            }
            let mut edges = std::collections::HashMap::new();
            for (name, list) in [
                (
                    "triangles",
                    s.triangles.iter().map(|t| t.to_vec()).collect::<Vec<_>>(),
                ),
                ("quads", s.quads.iter().map(|q| q.to_vec()).collect()),
            ] {
                for (k, el) in list.iter().enumerate() {
                    if let Some(&j) = el.iter().find(|&&j| j >= n) {
                        return err(format!(
                            "surface.{name}[{k}]: node {j} does not exist ({n} nodes, numbered from 0)"
                        ));
                    }
                    for a in 0..el.len() {
                        let (p, q) = (el[a], el[(a + 1) % el.len()]);
                        if p == q {
                            return err(format!("surface.{name}[{k}]: node {p} repeated"));
                        }
                        *edges.entry((p, q)).or_insert(0usize) += 1;
                    }
                }
            }
            let surface = RigidSurface::Mesh {
                nodes,
                triangles: s.triangles,
                quads: s.quads,
            };
            // A closed, consistently oriented surface has every edge once in each direction.
            let closed = edges
                .iter()
                .all(|(&(p, q), &c)| c == 1 && edges.get(&(q, p)) == Some(&1));
            if closed && surface.volume() <= 0.0 {
                return err("surface: the closed surface encloses a negative volume: order every facet counter-clockwise seen from the liquid");
            }
            Ok(surface)
        }
    }
}

fn build_rigid(r: RigidTable, s: SurfaceTable) -> Result<RigidBody, ConfigError> {
    if !(r.mass_kg.is_finite() && r.mass_kg > 0.0) {
        return err(format!(
            "rigid.mass_kg = {}: must be a positive finite mass",
            r.mass_kg
        ));
    }
    finite("rigid.centre_of_mass_m", &r.centre_of_mass_m)?;
    finite("rigid.gravity_m_s2", &r.gravity_m_s2)?;
    finite("rigid.inertia_kg_m2", r.inertia_kg_m2.as_flattened())?;
    if !is_symmetric_positive_definite(&r.inertia_kg_m2) {
        return err(format!(
            "rigid.inertia_kg_m2 = {:?}: must be symmetric positive definite",
            r.inertia_kg_m2
        ));
    }
    if r.dofs.len() != 6 {
        return err(format!(
            "rigid.dofs: 6 entries (x, y, z, rx, ry, rz) expected, got {}",
            r.dofs.len()
        ));
    }
    let dofs: Vec<Dof> = r
        .dofs
        .iter()
        .enumerate()
        .map(|(i, v)| parse_dof(i, v))
        .collect::<Result<_, _>>()?;
    let v0 = r.initial_velocity_m_s.unwrap_or([0.0; 3]);
    let w0 = r.initial_angular_velocity_rad_s.unwrap_or([0.0; 3]);
    finite("rigid.initial_velocity_m_s", &v0)?;
    finite("rigid.initial_angular_velocity_rad_s", &w0)?;
    let surface = build_surface(s)?;
    if matches!(surface, RigidSurface::Axisymmetric { .. }) {
        if let Some(i) = [0usize, 1, 3, 4, 5]
            .into_iter()
            .find(|&i| dofs[i] != Dof::Fixed)
        {
            return err(format!(
                "rigid.dofs[{i}] ({}) must be \"fixed\" for an axisymmetric surface: only z can move",
                DOF_NAMES[i]
            ));
        }
        if r.centre_of_mass_m[0] != 0.0 || r.centre_of_mass_m[1] != 0.0 {
            return err(format!(
                "rigid.centre_of_mass_m = {:?}: an axisymmetric body has its centre of mass on the axis (x = y = 0)",
                r.centre_of_mass_m
            ));
        }
        if r.gravity_m_s2[0] != 0.0 || r.gravity_m_s2[1] != 0.0 {
            return err(format!(
                "rigid.gravity_m_s2 = {:?}: gravity must be along the axis (z) for an axisymmetric body",
                r.gravity_m_s2
            ));
        }
        if v0[0] != 0.0 || v0[1] != 0.0 || w0 != [0.0; 3] {
            return err("rigid.initial_velocity_m_s / initial_angular_velocity_rad_s: an axisymmetric body can only move along z");
        }
    }
    let dofs: [Dof; 6] = dofs.try_into().expect("six DOFs checked");
    let spec = RigidBodySpec {
        mass_kg: r.mass_kg,
        centre_of_mass_m: r.centre_of_mass_m,
        inertia_kg_m2: r.inertia_kg_m2,
        gravity_m_s2: r.gravity_m_s2,
        dofs,
        surface,
    };
    let body = RigidBody::new(spec).map_err(|e| ConfigError(format!("rigid: {e}")))?;
    Ok(body.with_velocity(v0, w0))
}

fn material(key: &str, m: &MaterialTable) -> Result<Material, ConfigError> {
    let mat = Material::isotropic(key, m.youngs_modulus_pa, m.poisson_ratio, m.density_kg_m3)
        .with_rayleigh(m.rayleigh_alpha_per_s, m.rayleigh_beta_s);
    // The material's own checks name the table ("material \"fe.material\": ...").
    mat.validate().map_err(|e| ConfigError(e.to_string()))?;
    Ok(mat)
}

fn scheme(v: Option<&toml::Value>) -> Result<TimeScheme, ConfigError> {
    scheme_at("fe.scheme", v)
}

/// The `scheme` key of a table (`key` names it in messages).
fn scheme_at(key: &str, v: Option<&toml::Value>) -> Result<TimeScheme, ConfigError> {
    let s = match v {
        None => return Ok(TimeScheme::AverageAcceleration),
        Some(toml::Value::String(s)) if s == "average-acceleration" => {
            TimeScheme::AverageAcceleration
        }
        Some(toml::Value::Table(t)) if t.len() == 1 && t.contains_key("hht_alpha") => {
            TimeScheme::Hht {
                alpha: number(&format!("{key}.hht_alpha"), &t["hht_alpha"])?,
            }
        }
        Some(toml::Value::Table(t))
            if t.len() == 1 && t.contains_key("generalized_alpha_rho_inf") =>
        {
            TimeScheme::GeneralizedAlpha {
                rho_inf: number(
                    &format!("{key}.generalized_alpha_rho_inf"),
                    &t["generalized_alpha_rho_inf"],
                )?,
            }
        }
        Some(other) => {
            return err(format!(
                "{key} = {other}: expected \"average-acceleration\", {{ hht_alpha = .. }} or {{ generalized_alpha_rho_inf = .. }}"
            ))
        }
    };
    s.parameters()
        .map_err(|e| ConfigError(format!("{key}: {e}")))?;
    Ok(s)
}

fn build_fe(fe: FeTable, dir: &Path) -> Result<TransientSolver, ConfigError> {
    let fail = |e: crate::StructError| ConfigError(e.to_string());
    let only = |key: &str, present: bool, mesh: FeMesh| -> Result<(), ConfigError> {
        if present {
            return err(format!(
                "fe.{key} is not used with fe.mesh = \"{}\"",
                mesh.as_str()
            ));
        }
        Ok(())
    };
    let mut materials = vec![material("fe.material", &fe.material)?];
    let (mesh, default_wetted, default_internal, has_rim) = match fe.mesh {
        FeMesh::Plate => {
            only("sphere", fe.sphere.is_some(), FeMesh::Plate)?;
            only("gmsh_file", fe.gmsh_file.is_some(), FeMesh::Plate)?;
            let Some(p) = fe.plate else {
                return err("fe.mesh = \"plate\" needs an [fe.plate] table");
            };
            let gen = PlateMesh {
                flexible_radius_m: p.flexible_radius_m,
                thickness_m: p.thickness_m,
                radial_elements: p.radial_elements,
                thickness_elements: p.thickness_elements,
                rigid_outer_radius_m: p.rigid_outer_radius_m,
                rigid_radial_elements: p.rigid_radial_elements,
                z_bottom_m: p.z_bottom_m,
            };
            let mesh = gen
                .generate()
                .map_err(|e| ConfigError(format!("fe.plate: {e}")))?;
            let rim = p.rigid_outer_radius_m.is_some();
            (mesh, Some("top"), Some("bottom"), rim)
        }
        FeMesh::Sphere => {
            only("plate", fe.plate.is_some(), FeMesh::Sphere)?;
            only("gmsh_file", fe.gmsh_file.is_some(), FeMesh::Sphere)?;
            let Some(s) = fe.sphere else {
                return err("fe.mesh = \"sphere\" needs an [fe.sphere] table");
            };
            let gen = SphereMesh {
                inner_radius_m: s.inner_radius_m,
                outer_radius_m: s.outer_radius_m,
                circumferential_elements: s.circumferential_elements,
                thickness_elements: s.thickness_elements,
                centre_z_m: s.centre_z_m,
            };
            let mesh = gen
                .generate()
                .map_err(|e| ConfigError(format!("fe.sphere: {e}")))?;
            (mesh, Some("outer"), Some("inner"), false)
        }
        FeMesh::Gmsh => {
            only("plate", fe.plate.is_some(), FeMesh::Gmsh)?;
            only("sphere", fe.sphere.is_some(), FeMesh::Gmsh)?;
            let Some(f) = &fe.gmsh_file else {
                return err("fe.mesh = \"gmsh\" needs fe.gmsh_file");
            };
            let path = dir.join(f);
            let mesh = crate::io::gmsh::read(&path)
                .map_err(|e| ConfigError(format!("fe.gmsh_file: {e}")))?;
            (mesh, None, None, false)
        }
    };
    if has_rim {
        let rim = fe.rim_material.as_ref().unwrap_or(&fe.material);
        materials.push(material("fe.rim_material", rim)?);
    } else if fe.rim_material.is_some() {
        return err("fe.rim_material is only used by a plate with fe.plate.rigid_outer_radius_m");
    }
    let mut spec = ModelSpec::new(mesh, materials);
    spec.formulation = match fe.formulation {
        None | Some(FeFormulation::IncompatibleModes) => Formulation::IncompatibleModes,
        Some(FeFormulation::BBar) => Formulation::MeanDilatation,
        Some(FeFormulation::Plain) => Formulation::Plain,
    };
    spec.mass_matrix = match fe.mass_matrix {
        None | Some(FeMassMatrix::Consistent) => MassMatrix::Consistent,
        Some(FeMassMatrix::Lumped) => MassMatrix::Lumped,
    };
    let scheme = scheme(fe.scheme.as_ref())?;
    let initial = match fe.initial_state {
        None | Some(FeInitialState::Rest) => InitialState::Rest,
        Some(FeInitialState::StaticEquilibrium) => InitialState::StaticEquilibrium,
    };
    let wetted = match (&fe.wetted_group, default_wetted) {
        (Some(g), _) => g.clone(),
        (None, Some(g)) => g.to_string(),
        (None, None) => return err("fe.wetted_group is required with fe.mesh = \"gmsh\""),
    };
    let has_group = |g: &str| spec.mesh.group_nodes(g).is_ok();
    if spec.mesh.group_edges(&wetted).is_err() {
        return err(format!(
            "fe.wetted_group = \"{wetted}\": the mesh has no edge group of that name (groups: {})",
            spec.mesh.group_names()
        ));
    }
    for (i, s) in fe.supports.iter().enumerate() {
        if !(s.fix_r || s.fix_z) {
            return err(format!(
                "fe.supports[{i}] (group \"{}\"): set fix_r and/or fix_z to true",
                s.group
            ));
        }
        if !has_group(&s.group) {
            return err(format!(
                "fe.supports[{i}].group = \"{}\": no such group (groups: {})",
                s.group,
                spec.mesh.group_names()
            ));
        }
    }
    spec.supports = fe
        .supports
        .iter()
        .map(|s| Support {
            group: s.group.clone(),
            fix_r: s.fix_r,
            fix_z: s.fix_z,
        })
        .collect();
    spec.rigid_regions = match fe.rigid_regions {
        Some(r) => r,
        None if has_rim => vec!["rigid".into()],
        None => vec![],
    };
    for (i, g) in spec.rigid_regions.iter().enumerate() {
        if !has_group(g) {
            return err(format!(
                "fe.rigid_regions[{i}] = \"{g}\": no such group (groups: {})",
                spec.mesh.group_names()
            ));
        }
    }
    spec.wetted_group = Some(wetted);
    if let Some(g) = fe.gravity_m_s2 {
        finite("fe.gravity_m_s2", &g)?;
        if g[0] != 0.0 || g[1] != 0.0 {
            return err(format!(
                "fe.gravity_m_s2 = {g:?}: gravity must be along the axis (z) for an axisymmetric model"
            ));
        }
        spec.gravity_z_m_s2 = g[2];
    }
    match (fe.internal_pressure_pa, &fe.internal_pressure_group) {
        (None, Some(_)) => {
            return err("fe.internal_pressure_group is given without fe.internal_pressure_pa")
        }
        (None, None) => {}
        (Some(p), group) => {
            if !p.is_finite() {
                return err(format!(
                    "fe.internal_pressure_pa = {p}: must be a finite pressure"
                ));
            }
            let group = match (group, default_internal) {
                (Some(g), _) => g.clone(),
                (None, Some(g)) => g.to_string(),
                (None, None) => {
                    return err("fe.internal_pressure_group is required with fe.mesh = \"gmsh\"")
                }
            };
            if spec.mesh.group_edges(&group).is_err() {
                return err(format!(
                    "fe.internal_pressure_group = \"{group}\": the mesh has no edge group of that name (groups: {})",
                    spec.mesh.group_names()
                ));
            }
            spec.constant_pressures = vec![EdgePressure {
                group,
                pressure_pa: p,
            }];
        }
    }
    let model = Model::new(spec).map_err(fail)?;
    let n_wet = model.wetted.nodes_rz_m.len();
    TransientSolver::new(model, scheme, &vec![0.0; n_wet], initial).map_err(|e| {
        ConfigError(format!(
            "setting up the transient run (initial wetted pressures 0 Pa until the fluid's initial loads): {e}"
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPHERE: &str = r#"
kind = "fe"
[fe]
mesh = "sphere"
gravity_m_s2 = [0.0, 0.0, -9.81]
[fe.material]
youngs_modulus_pa = 6.08e9
poisson_ratio = 0.3
density_kg_m3 = 1000.0
[fe.sphere]
inner_radius_m = 0.9
outer_radius_m = 1.0
circumferential_elements = 8
thickness_elements = 1
"#;

    #[test]
    fn fe_gravity_is_read_along_the_axis_and_refused_across_it() {
        let Structure::Fe(s) = build(parse(SPHERE).unwrap(), Path::new(".")).unwrap() else {
            panic!("an FE model")
        };
        let m = s.solver().model();
        let phi = m.rigid_mode(&m.free_parts[0]);
        let weight = crate::sparse::dot(&phi, &m.constant_force);
        assert!((weight + 9.81 * m.free_parts[0].mass_kg).abs() < 1e-9 * weight.abs());
        let bad = SPHERE.replace("[0.0, 0.0, -9.81]", "[1.0, 0.0, -9.81]");
        let e = build(parse(&bad).unwrap(), Path::new("."))
            .err()
            .unwrap()
            .to_string();
        assert!(e.starts_with("fe.gravity_m_s2"), "{e}");
    }
}
