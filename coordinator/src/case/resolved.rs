//! A validated case: the nondimensional scene, its scales, the coupling options and each
//! structure's specification in SI.

use super::{CaseFile, FeFormulation};
use fluid_bem::coupling::CouplingOptions;
use fluid_bem::scales::{ChargeResolution, Scales};
use fluid_bem::scene::Scene;
use serde::{Deserialize, Serialize};

/// A validated case.
#[derive(Debug)]
pub struct Resolved {
    /// The case file as given (its defaults filled in by serde).
    pub case: CaseFile,
    /// The fluid's scene, nondimensional (lengths in R_max, pressures in P_o, times in T).
    pub scene: Scene,
    /// R_max, P_o and T: the scene's units.
    pub scales: Scales,
    /// With `[bubble.charge]`: what the similitude gave.
    pub charge: Option<ChargeResolution>,
    /// Body names (same order as the scene's bodies).
    pub body_names: Vec<String>,
    /// Bodies moved by a structure, in body order.
    pub structures: Vec<StructureSpec>,
    /// The fluid's coupling options (its structure tolerance in R_max).
    pub coupling: CouplingOptions,
    /// `[coupling] step_timeout_s`: how long one step of a structure process may take before
    /// an alive structure counts as hung, s.
    pub step_timeout_s: f64,
    /// `[coupling] stop_grace_s`: how long a structure process that has not stopped by itself
    /// is given after SIGTERM before SIGKILL, s.
    pub stop_grace_s: f64,
}

impl Resolved {
    /// How the coordinator supervises this case's structure processes.
    pub fn supervision(&self) -> crate::io::processes::Supervision {
        crate::io::processes::Supervision {
            step_timeout_s: self.step_timeout_s,
            stop_grace_s: self.stop_grace_s,
        }
    }
}

/// A structure-driven body, SI.
#[derive(Clone, Debug, PartialEq)]
pub struct StructureSpec {
    /// The body's index in the scene.
    pub body: usize,
    /// The body's name.
    pub name: String,
    /// The structure's model.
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

/// The model of a structure-driven body.
#[derive(Clone, Debug, PartialEq)]
pub enum StructureKind {
    /// A rigid body translating along the axis (`[body.structure] kind = "rigid"`).
    Rigid {
        /// Its mass, kg.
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
    /// The radius of the flexible centre, where the plate is clamped, m.
    pub flexible_radius_m: f64,
    /// Elements along the radius (the body's uniform face segments out to that radius).
    pub radial_elements: usize,
    /// The plate's thickness, m (the disk's, or less with one face wetted).
    pub thickness_m: f64,
    /// The height of the plate's bottom face, m.
    pub z_bottom_m: f64,
    /// E, Pa.
    pub youngs_modulus_pa: f64,
    /// nu.
    pub poisson_ratio: f64,
    /// kg/m^3.
    pub density_kg_m3: f64,
    /// The faces in the liquid.
    pub wetted_faces: WettedFaces,
    /// Pressure on a dry face, Pa (unused when both faces are wetted).
    pub dry_face_pressure_pa: f64,
    /// Elements through the thickness.
    pub thickness_elements: usize,
    /// "incompatible-modes", "b-bar" or "plain".
    pub formulation: FeFormulation,
    /// The time integrator.
    pub scheme: FeScheme,
    /// Rayleigh damping's mass term alpha, 1/s.
    pub rayleigh_alpha_per_s: f64,
    /// Rayleigh damping's stiffness term beta, s.
    pub rayleigh_beta_s: f64,
}

/// The faces of a plate in the liquid (`[body.structure] wetted_faces`).
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum WettedFaces {
    /// Both faces (the default).
    #[default]
    Both,
    /// The bottom face; the top one is dry.
    Bottom,
    /// The top face; the bottom one is dry.
    Top,
}

/// `[body.structure] kind = "fe"` on a sphere, SI, defaults filled in.
#[derive(Clone, Debug, PartialEq)]
pub struct FeSphere {
    /// The outer radius (the body's), m.
    pub radius_m: f64,
    /// The wall's thickness, m.
    pub thickness_m: f64,
    /// E, Pa.
    pub youngs_modulus_pa: f64,
    /// nu.
    pub poisson_ratio: f64,
    /// Its density, or its total mass.
    pub shell: ShellMass,
    /// The constant pressure inside, Pa.
    pub internal_pressure_pa: f64,
    /// Elements along the meridian (the body's segments).
    pub circumferential_elements: usize,
    /// Elements through the thickness.
    pub thickness_elements: usize,
    /// "incompatible-modes", "b-bar" or "plain".
    pub formulation: FeFormulation,
    /// The time integrator.
    pub scheme: FeScheme,
    /// Rayleigh damping's mass term alpha, 1/s.
    pub rayleigh_alpha_per_s: f64,
    /// Rayleigh damping's stiffness term beta, s.
    pub rayleigh_beta_s: f64,
}

/// How the shell's mass is given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShellMass {
    /// The material's density, kg/m^3.
    DensityKgM3(f64),
    /// Total mass, kg; the density follows from the volume of the structure's mesh.
    TotalKg(f64),
}

/// The structure's time integrator (struct-fe's `[fe] scheme`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FeScheme {
    /// Newmark's average acceleration: no numerical dissipation.
    AverageAcceleration,
    /// Hilber-Hughes-Taylor.
    Hht {
        /// In [-1/3, 0].
        alpha: f64,
    },
    /// Generalised-alpha.
    GeneralizedAlpha {
        /// The spectral radius at infinite frequency, in [0, 1].
        rho_inf: f64,
    },
}
