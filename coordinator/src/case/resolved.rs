//! A validated case: the nondimensional scene, its scales, the coupling options and each
//! structure's specification in SI.

use super::CaseFile;
use fluid_bem::coupling::CouplingOptions;
use fluid_bem::scales::{ChargeResolution, Scales};
use fluid_bem::scene::Scene;
use serde::{Deserialize, Serialize};

/// A validated case.
#[derive(Debug)]
pub struct Resolved {
    pub case: CaseFile,
    pub scene: Scene,
    pub scales: Scales,
    pub charge: Option<ChargeResolution>,
    /// Body names (same order as the scene's bodies).
    pub body_names: Vec<String>,
    /// Bodies moved by a structure, in body order.
    pub structures: Vec<StructureSpec>,
    pub coupling: CouplingOptions,
    /// `[coupling] step_timeout_s`: how long one step of a structure process may take before
    /// an alive structure counts as hung, s.
    pub step_timeout_s: f64,
}

/// A structure-driven body, SI.
#[derive(Clone, Debug, PartialEq)]
pub struct StructureSpec {
    pub body: usize,
    pub name: String,
    pub kind: StructureKind,
    /// Wetted nodes (r, z), m, in the body's order (top axis point to bottom one).
    pub nodes_m: Vec<[f64; 2]>,
    /// The body node of each wetted node (all of the body's nodes, in order, for a sphere or a
    /// rigid body; the flexible centre's wetted faces for a plate, the rest of the disk fixed).
    pub body_nodes: Vec<usize>,
    /// The number of the body's nodes.
    pub body_node_count: usize,
    /// The body's reference centre on the axis, m.
    pub centre_z_m: f64,
    /// Gravity on the structure's mass, m/s^2: the liquid's, or with `neutrally_buoyant` that
    /// scaled by the displaced liquid's mass over the structure's, so that its weight equals
    /// its buoyancy.
    pub gravity_m_s2: f64,
    /// `[body.structure] neutrally_buoyant`.
    pub neutrally_buoyant: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub enum StructureKind {
    Rigid {
        mass_kg: f64,
    },
    /// A hollow elastic sphere on the axis whose outer surface is the body's sphere (outer
    /// radius `radius_m`, centre `StructureSpec::centre_z_m`), free (no supports), meshed with
    /// the body's `segments` elements along the meridian so that its outer nodes are the body's
    /// nodes.
    FeSphere(FeSphere),
    /// An elastic circular plate on the axis (struct-fe's plate mesh), the flexible centre of
    /// a disk body, clamped at its edge (`flexible_radius_m`); its wetted faces are the body's
    /// face nodes out to that radius (`radial_elements` uniform segments), the disk beyond is
    /// rigid and fixed.
    FePlate(FePlate),
}

/// `[body.structure] kind = "fe"` on a disk, SI, defaults filled in.
#[derive(Clone, Debug, PartialEq)]
pub struct FePlate {
    pub flexible_radius_m: f64,
    pub radial_elements: usize,
    /// The disk's thickness and the height of its bottom face.
    pub thickness_m: f64,
    pub z_bottom_m: f64,
    pub youngs_modulus_pa: f64,
    pub poisson_ratio: f64,
    pub density_kg_m3: f64,
    pub wetted_faces: WettedFaces,
    /// Pressure on a dry face (unused when both faces are wetted).
    pub dry_face_pressure_pa: f64,
    pub thickness_elements: usize,
    pub formulation: String,
    pub scheme: FeScheme,
    pub rayleigh_alpha_per_s: f64,
    pub rayleigh_beta_s: f64,
}

/// The faces of a plate in the liquid (`[body.structure] wetted_faces`).
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum WettedFaces {
    #[default]
    Both,
    Bottom,
    Top,
}

/// `[body.structure] kind = "fe"` on a sphere, SI, defaults filled in.
#[derive(Clone, Debug, PartialEq)]
pub struct FeSphere {
    pub radius_m: f64,
    pub thickness_m: f64,
    pub youngs_modulus_pa: f64,
    pub poisson_ratio: f64,
    pub shell: ShellMass,
    pub internal_pressure_pa: f64,
    pub circumferential_elements: usize,
    pub thickness_elements: usize,
    /// "incompatible-modes", "b-bar" or "plain".
    pub formulation: String,
    pub scheme: FeScheme,
    pub rayleigh_alpha_per_s: f64,
    pub rayleigh_beta_s: f64,
}

/// How the shell's mass is given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShellMass {
    DensityKgM3(f64),
    /// Total mass; the density follows from the volume of the structure's mesh.
    TotalKg(f64),
}

/// The structure's time integrator (struct-fe's `[fe] scheme`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FeScheme {
    AverageAcceleration,
    Hht { alpha: f64 },
    GeneralizedAlpha { rho_inf: f64 },
}
