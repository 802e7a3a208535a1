//! `kind = "shell"` structure files: a three-dimensional shell model (MITC4 / MITC3, 6 DOFs
//! per node) on a generated mesh, its material and thickness, supports, symmetry planes, the
//! wetted face and the time scheme, built into a [`ShellServer`]. Every key is documented in
//! `docs/STRUCTURE.md` ("Shell structure files").

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{
    err, finite, quoted_alternatives, scheme_at, ConfigError, FeInitialState, FeMassMatrix,
    MaterialTable,
};
use crate::shell::mesh::{
    circular_plate, cylinder, rectangular_plate, spherical_shell, CylinderSpec, SphereSpec,
};
use crate::shell::serve::ShellServer;
use crate::shell::transient::{ShellInitialState, ShellTransient, WettedFace, WettedSide};
use crate::shell::{
    MassKind, ShellMaterial, ShellMesh, ShellModel, ShellOptions, ShellSection, SplitKind, Supports,
};

string_key! {
    /// `shell.mesh`: the generated mesh.
    ShellMeshKind, "shell.mesh" {
        /// `[shell.rectangular_plate]`.
        RectangularPlate = "rectangular-plate",
        /// `[shell.circular_plate]`.
        CircularPlate = "circular-plate",
        /// `[shell.sphere]`.
        Sphere = "sphere",
        /// `[shell.cylinder]` (open ends).
        Cylinder = "cylinder",
        /// Read from `shell.gmsh_file` (triangles and quadrangles in space).
        Gmsh = "gmsh",
    }
}

string_key! {
    /// `shell.cells`: quadrilaterals or triangles.
    ShellCells, "shell.cells" {
        /// MITC4 quadrilaterals (the default).
        Quads = "quads",
        /// MITC3 triangles (each quadrilateral split along a diagonal).
        Triangles = "triangles",
    }
}

string_key! {
    /// `shell.wetted_side`: the side of the wetted cells the liquid is on.
    ShellSide, "shell.wetted_side" {
        /// The side the cell normals (the generators' directors) point to: +z for the plates,
        /// outward for the sphere and the cylinder.
        Positive = "positive",
        /// The other side.
        Negative = "negative",
    }
}

string_key! {
    /// `shell.supports[i].condition`.
    ShellCondition, "shell.supports[].condition" {
        /// All six DOFs fixed.
        Clamped = "clamped",
        /// The three translations fixed, the rotations free.
        Pinned = "pinned",
        /// Symmetry about the plane x = const through the group.
        SymmetryX = "symmetry-x",
        /// Symmetry about y = const.
        SymmetryY = "symmetry-y",
        /// Symmetry about z = const.
        SymmetryZ = "symmetry-z",
    }
}

string_key! {
    /// `shell.symmetry_planes[i]`: the planes through the origin the fluid mirrors across.
    ShellPlane, "shell.symmetry_planes[]" {
        /// x = 0.
        X = "x",
        /// y = 0.
        Y = "y",
        /// z = 0.
        Z = "z",
    }
}

/// A `kind = "shell"` structure file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShellFile {
    /// `"shell"`.
    pub kind: String,
    /// The model.
    pub shell: ShellTable,
}

/// Parses a `kind = "shell"` file (syntax errors and unknown keys with line and column).
pub fn parse(text: &str) -> Result<ShellFile, ConfigError> {
    let f: ShellFile = super::parse_as(text)?;
    if f.kind != "shell" {
        return err(format!(
            "kind = \"{}\": a [shell] file has kind = \"shell\"",
            f.kind
        ));
    }
    Ok(f)
}

/// `[shell]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShellTable {
    /// The generated mesh.
    pub mesh: ShellMeshKind,
    /// Quadrilaterals (default) or triangles.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cells: Option<ShellCells>,
    /// Thickness, m.
    pub thickness_m: f64,
    /// The material (isotropic, Rayleigh damping).
    pub material: MaterialTable,
    /// Mass matrix (default consistent).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass_matrix: Option<FeMassMatrix>,
    /// Time scheme, as `fe.scheme`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scheme: Option<toml::Value>,
    /// How the run starts (default at rest).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_state: Option<FeInitialState>,
    /// Node group whose cells (every node in the group) are wetted (default: every cell).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wetted_group: Option<String>,
    /// The side the liquid touches.
    pub wetted_side: ShellSide,
    /// Supports.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub supports: Vec<ShellSupportTable>,
    /// Symmetry planes through the origin: sent at the handshake, and the symmetry condition
    /// set on the nodes lying on them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub symmetry_planes: Vec<ShellPlane>,
    /// `[shell.rectangular_plate]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rectangular_plate: Option<RectangularPlateTable>,
    /// `[shell.circular_plate]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub circular_plate: Option<CircularPlateTable>,
    /// `[shell.sphere]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sphere: Option<ShellSphereTable>,
    /// `[shell.cylinder]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cylinder: Option<ShellCylinderTable>,
    /// Gmsh surface mesh (relative paths from the structure file's folder).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gmsh_file: Option<std::path::PathBuf>,
}

/// One entry of `shell.supports`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShellSupportTable {
    /// Node group of the mesh.
    pub group: String,
    /// What is fixed.
    pub condition: ShellCondition,
}

/// `[shell.rectangular_plate]`: `[0, lx] x [0, ly]` in z = 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RectangularPlateTable {
    /// Length along x, m.
    pub lx_m: f64,
    /// Length along y, m.
    pub ly_m: f64,
    /// Divisions along x.
    pub nx: usize,
    /// Divisions along y.
    pub ny: usize,
}

/// `[shell.circular_plate]`: centred at the origin in z = 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CircularPlateTable {
    /// Radius, m.
    pub radius_m: f64,
    /// Half the divisions of the central square's side.
    pub n_core: usize,
    /// Divisions between the square and the circle.
    pub n_ring: usize,
}

/// `[shell.sphere]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShellSphereTable {
    /// Mid-surface radius, m.
    pub radius_m: f64,
    /// Centre, m (default the origin).
    #[serde(default)]
    pub centre_m: [f64; 3],
    /// First polar angle from +z, degrees (default 0: closed pole).
    #[serde(default)]
    pub polar_start_deg: f64,
    /// Last polar angle, degrees (default 180).
    #[serde(default = "deg180")]
    pub polar_end_deg: f64,
    /// First azimuth from +x, degrees (default 0).
    #[serde(default)]
    pub azimuth_start_deg: f64,
    /// Last azimuth, degrees (default 360: closed around).
    #[serde(default = "deg360")]
    pub azimuth_end_deg: f64,
    /// Divisions along the meridian.
    pub n_polar: usize,
    /// Divisions around.
    pub n_azimuth: usize,
}

/// `[shell.cylinder]`: open ends, axis in any direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShellCylinderTable {
    /// Mid-surface radius, m.
    pub radius_m: f64,
    /// Length, m.
    pub length_m: f64,
    /// Point of the axis at the start, m (default the origin).
    #[serde(default)]
    pub origin_m: [f64; 3],
    /// Axis direction (default +z).
    #[serde(default = "plus_z")]
    pub axis: [f64; 3],
    /// Direction of angle 0 (default: a direction normal to the axis).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<[f64; 3]>,
    /// First angle, degrees (default 0).
    #[serde(default)]
    pub angle_start_deg: f64,
    /// Last angle, degrees (default 360: closed).
    #[serde(default = "deg360")]
    pub angle_end_deg: f64,
    /// Divisions along the axis.
    pub n_axial: usize,
    /// Divisions around.
    pub n_around: usize,
}

fn deg180() -> f64 {
    180.0
}
fn deg360() -> f64 {
    360.0
}
fn plus_z() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

/// A table present with a mesh that does not use it, or missing for the one that does.
fn table<T>(key: &str, t: Option<T>, mesh: ShellMeshKind) -> Result<T, ConfigError> {
    t.ok_or_else(|| {
        ConfigError(format!(
            "shell.mesh = \"{}\" needs a [shell.{key}] table",
            mesh.as_str()
        ))
    })
}

/// The mesh, its cell groups (Gmsh dimension-2 physical groups) and node ids (Gmsh tags).
type Built = (ShellMesh, BTreeMap<String, Vec<usize>>, Option<Vec<u64>>);

fn generate(s: &mut ShellTable, split: SplitKind, dir: &Path) -> Result<Built, ConfigError> {
    let present = [
        (
            "rectangular_plate",
            s.rectangular_plate.is_some(),
            ShellMeshKind::RectangularPlate,
        ),
        (
            "circular_plate",
            s.circular_plate.is_some(),
            ShellMeshKind::CircularPlate,
        ),
        ("sphere", s.sphere.is_some(), ShellMeshKind::Sphere),
        ("cylinder", s.cylinder.is_some(), ShellMeshKind::Cylinder),
    ];
    if s.gmsh_file.is_some() && s.mesh != ShellMeshKind::Gmsh {
        return err(format!(
            "shell.gmsh_file is not used with shell.mesh = \"{}\"",
            s.mesh.as_str()
        ));
    }
    if s.mesh == ShellMeshKind::Gmsh {
        if s.cells.is_some() {
            return err(
                "shell.cells is not used with shell.mesh = \"gmsh\" (the file's cells are used)",
            );
        }
        let Some(f) = &s.gmsh_file else {
            return err("shell.mesh = \"gmsh\" needs shell.gmsh_file");
        };
        let g = crate::io::gmsh::read_shell(&dir.join(f))
            .map_err(|e| ConfigError(format!("shell.gmsh_file: {e}")))?;
        let ids = g.node_tags.iter().map(|&t| t as u64).collect();
        return Ok((g.mesh, g.cell_groups, Some(ids)));
    }
    for (key, here, kind) in present {
        if here && kind != s.mesh {
            return err(format!(
                "[shell.{key}] is not used with shell.mesh = \"{}\"",
                s.mesh.as_str()
            ));
        }
    }
    let gen = |key: &str, r: crate::shell::ShellResult<ShellMesh>| {
        r.map(|m| (m, BTreeMap::new(), None))
            .map_err(|e| ConfigError(format!("shell.{key}: {e}")))
    };
    match s.mesh {
        ShellMeshKind::RectangularPlate => {
            let p = table("rectangular_plate", s.rectangular_plate.take(), s.mesh)?;
            gen(
                "rectangular_plate",
                rectangular_plate(p.lx_m, p.ly_m, p.nx, p.ny, split),
            )
        }
        ShellMeshKind::CircularPlate => {
            let p = table("circular_plate", s.circular_plate.take(), s.mesh)?;
            gen(
                "circular_plate",
                circular_plate(p.radius_m, p.n_core, p.n_ring, split),
            )
        }
        ShellMeshKind::Sphere => {
            let p = table("sphere", s.sphere.take(), s.mesh)?;
            finite("shell.sphere.centre_m", &p.centre_m)?;
            let spec = SphereSpec {
                radius_m: p.radius_m,
                centre_m: p.centre_m,
                polar_start_rad: p.polar_start_deg * PI / 180.0,
                polar_end_rad: p.polar_end_deg * PI / 180.0,
                azimuth_start_rad: p.azimuth_start_deg * PI / 180.0,
                azimuth_end_rad: p.azimuth_end_deg * PI / 180.0,
                n_polar: p.n_polar,
                n_azimuth: p.n_azimuth,
            };
            gen("sphere", spherical_shell(&spec, split))
        }
        ShellMeshKind::Cylinder => {
            let p = table("cylinder", s.cylinder.take(), s.mesh)?;
            finite("shell.cylinder.origin_m", &p.origin_m)?;
            finite("shell.cylinder.axis", &p.axis)?;
            let a = p.axis;
            // a direction normal to the axis: the global axis least along it, crossed
            let reference = p.reference.unwrap_or_else(|| {
                let k = (0..3)
                    .min_by(|&i, &j| a[i].abs().total_cmp(&a[j].abs()))
                    .unwrap_or(0);
                let mut e = [0.0; 3];
                e[k] = 1.0;
                [
                    a[1] * e[2] - a[2] * e[1],
                    a[2] * e[0] - a[0] * e[2],
                    a[0] * e[1] - a[1] * e[0],
                ]
            });
            let spec = CylinderSpec {
                radius_m: p.radius_m,
                length_m: p.length_m,
                angle_start_rad: p.angle_start_deg * PI / 180.0,
                angle_end_rad: p.angle_end_deg * PI / 180.0,
                n_axial: p.n_axial,
                n_around: p.n_around,
                origin_m: p.origin_m,
                axis: a,
                reference,
            };
            gen("cylinder", cylinder(&spec, split))
        }
        ShellMeshKind::Gmsh => unreachable!("read above"),
    }
}

/// Builds the shell server of a `[shell]` table.
pub fn build(mut s: ShellTable, dir: &Path) -> Result<ShellServer, ConfigError> {
    let split = match s.cells {
        None | Some(ShellCells::Quads) => SplitKind::Quads,
        Some(ShellCells::Triangles) => SplitKind::Triangles,
    };
    let (mesh, cell_groups, node_ids) = generate(&mut s, split, dir)?;
    let m = &s.material;
    let section = ShellSection::new(
        s.thickness_m,
        ShellMaterial::isotropic(m.youngs_modulus_pa, m.poisson_ratio, m.density_kg_m3),
    )
    .with_rayleigh(m.rayleigh_alpha_per_s, m.rayleigh_beta_s);
    section
        .validate()
        .map_err(|e| ConfigError(format!("shell.material / shell.thickness_m: {e}")))?;
    let mut supports = Supports::new();
    for (i, sup) in s.supports.iter().enumerate() {
        let nodes = mesh.group(&sup.group).map_err(|e| {
            ConfigError(format!(
                "shell.supports[{i}].group = \"{}\": {e}",
                sup.group
            ))
        })?;
        match sup.condition {
            ShellCondition::Clamped => supports.clamp(nodes),
            ShellCondition::Pinned => supports.fix(nodes, &crate::shell::Dof::TRANSLATIONS),
            ShellCondition::SymmetryX => supports.symmetry(nodes, 0),
            ShellCondition::SymmetryY => supports.symmetry(nodes, 1),
            ShellCondition::SymmetryZ => supports.symmetry(nodes, 2),
        };
    }
    let size = mesh
        .nodes
        .iter()
        .flatten()
        .fold(0.0f64, |a, x| a.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    let mut planes = Vec::new();
    for p in &s.symmetry_planes {
        let (axis, plane) = match p {
            ShellPlane::X => (0, protocol::SymmetryPlane::X),
            ShellPlane::Y => (1, protocol::SymmetryPlane::Y),
            ShellPlane::Z => (2, protocol::SymmetryPlane::Z),
        };
        let on = mesh.nodes_where(|x| x[axis].abs() <= 1e-9 * size);
        if on.is_empty() {
            return err(format!(
                "shell.symmetry_planes: no node of the mesh lies on the plane {} = 0",
                p.as_str()
            ));
        }
        supports.symmetry(&on, axis);
        planes.push(plane);
    }
    let cells: Vec<usize> = match &s.wetted_group {
        None => (0..mesh.cells.len()).collect(),
        Some(g) if cell_groups.contains_key(g) => cell_groups[g].clone(),
        Some(g) => {
            let nodes = mesh
                .group(g)
                .map_err(|e| ConfigError(format!("shell.wetted_group = \"{g}\": {e}")))?;
            let c: Vec<usize> = (0..mesh.cells.len())
                .filter(|&e| mesh.cells[e].nodes().iter().all(|k| nodes.contains(k)))
                .collect();
            if c.is_empty() {
                return err(format!(
                    "shell.wetted_group = \"{g}\": no cell has all its nodes in the group"
                ));
            }
            c
        }
    };
    let face = WettedFace {
        cells,
        side: match s.wetted_side {
            ShellSide::Positive => WettedSide::Positive,
            ShellSide::Negative => WettedSide::Negative,
        },
    };
    let options = ShellOptions {
        mass: match s.mass_matrix {
            None | Some(FeMassMatrix::Consistent) => MassKind::Consistent,
            Some(FeMassMatrix::Lumped) => MassKind::Lumped,
        },
        ..ShellOptions::default()
    };
    let scheme = scheme_at("shell.scheme", s.scheme.as_ref())?;
    let initial = match s.initial_state {
        None | Some(FeInitialState::Rest) => ShellInitialState::Rest,
        Some(FeInitialState::StaticEquilibrium) => ShellInitialState::StaticEquilibrium,
    };
    let model = ShellModel::new(mesh, vec![section], options)
        .map_err(|e| ConfigError(format!("shell model: {e}")))?;
    let solver = ShellTransient::new(&model, &supports, &face, scheme, initial, &[]).map_err(|e| {
        ConfigError(format!(
            "setting up the shell transient run (initial wetted pressures 0 Pa until the fluid's initial loads): {e}"
        ))
    })?;
    let server = ShellServer::new(solver, planes);
    Ok(match node_ids {
        Some(ids) => server.with_node_ids(&ids),
        None => server,
    })
}
