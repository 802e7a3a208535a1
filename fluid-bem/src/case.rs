//! The case file: a TOML document in SI units (`deny_unknown_fields` everywhere), validated and
//! resolved into a nondimensional [`Scene`] with its [`Scales`]. Pure: the text comes in as a
//! string; reading the file is `crate::io`'s job. Every key is documented in `cases/README.md`.

use crate::bem::{QuadratureOptions, Wall};
use crate::coupling::{Acceleration, CouplingOptions, InterfaceState, Scheme, WindowMotion};
use crate::mesh::point_segment_distance;
use crate::rayleigh_plesset::max_radius_from_energy;
use crate::scene::{
    plate_face_radii, Body, BodyGeometry, BodyMotion, BubbleSpec, Fixed, Numerics,
    PrescribedTranslation, Probe, ProbeLocation, Scene,
};
use crate::similitude;
use serde::{Deserialize, Serialize};

/// `geometry`: how the liquid's boundary is discretised.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum GeometryKind {
    /// Axisymmetric boundary elements (meridians about the z axis).
    Axisymmetric,
}

/// `[wall] kind`.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum WallKind {
    /// The plane z = 0 with the liquid above it (image method, no panels).
    RigidPlane,
}

/// `[[body]] shape`.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum BodyShape {
    Sphere,
    Disk,
    /// A meridian given point by point (`points_m`).
    Meridian,
}

impl BodyShape {
    /// The key's value, as the case file writes it.
    pub fn as_str(self) -> &'static str {
        match self {
            BodyShape::Sphere => "sphere",
            BodyShape::Disk => "disk",
            BodyShape::Meridian => "meridian",
        }
    }
}

/// `[[body]] motion`.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum MotionKind {
    #[default]
    Fixed,
    /// A translation along the axis at given velocities (`[body.prescribed]`).
    Prescribed,
    /// Moved by a structure (`[body.structure]`).
    Structure,
}

/// `[body.structure] kind`.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum StructureModel {
    /// A rigid body translating along the axis.
    Rigid,
    /// Finite elements: a hollow elastic sphere, or a plate in a disk.
    Fe,
}

/// `[body.structure] formulation` of the axisymmetric 4-node elements.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum FeFormulation {
    #[default]
    IncompatibleModes,
    BBar,
    Plain,
}

impl FeFormulation {
    /// The key's value, as struct-fe's structure file takes it.
    pub fn as_str(self) -> &'static str {
        match self {
            FeFormulation::IncompatibleModes => "incompatible-modes",
            FeFormulation::BBar => "b-bar",
            FeFormulation::Plain => "plain",
        }
    }
}

/// `[coupling] scheme`.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum CouplingSchemeKind {
    /// Iterated to convergence in every window.
    #[default]
    Implicit,
    /// One exchange per window.
    Explicit,
}

/// `[coupling] acceleration` of the implicit scheme.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum AccelerationKind {
    #[default]
    IqnIls,
    Aitken,
    Constant,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    pub geometry: GeometryKind,
    pub liquid: Liquid,
    pub bubble: BubbleInput,
    pub time: TimeInput,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall: Option<WallInput>,
    #[serde(default, rename = "body", skip_serializing_if = "Vec::is_empty")]
    pub bodies: Vec<BodyInput>,
    #[serde(default, rename = "probe", skip_serializing_if = "Vec::is_empty")]
    pub probes: Vec<ProbeInput>,
    #[serde(default)]
    pub numerics: NumericsInput,
    #[serde(default)]
    pub coupling: CouplingInput,
    #[serde(default)]
    pub output: OutputInput,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Liquid {
    pub density_kg_m3: f64,
    pub ambient_pressure_pa: f64,
    pub vapour_pressure_pa: f64,
    pub gravity_m_s2: f64,
    pub surface_tension_n_m: f64,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BubbleInput {
    pub center_m: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_radius_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_gas_pressure_pa: Option<f64>,
    pub polytropic_index: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub charge: Option<ChargeInput>,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ChargeInput {
    pub explosive: String,
    pub mass_kg: f64,
    pub depth_m: f64,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TimeInput {
    pub end_s: f64,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WallInput {
    pub kind: WallKind,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BodyInput {
    pub name: String,
    pub shape: BodyShape,
    /// Centre on the axis ([x, y, z] with x = y = 0, or [r, z] with r = 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_m: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness_m: Option<f64>,
    /// For shape = "meridian": [r, z] points from the top axis point to the bottom one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points_m: Option<Vec<[f64; 2]>>,
    /// For shape = "meridian": indices of corner points.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub corners: Option<Vec<usize>>,
    /// Sphere: segments of the meridian; disk: segments of each face.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segments: Option<usize>,
    /// Disk: node spacing at the axis (geometric growth towards the rim when finer than
    /// uniform spacing).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis_spacing_m: Option<f64>,
    /// Disk: segments across the rim.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub edge_segments: Option<usize>,
    /// Fixed by default.
    #[serde(default)]
    pub motion: MotionKind,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prescribed: Option<PrescribedInput>,
    /// For motion = "structure": the structure that moves this body.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub structure: Option<StructureInput>,
}

/// A structure moving a body's wetted surface (served by `struct-fe`, another program, or
/// run inside the fluid process).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StructureInput {
    /// "rigid": a rigid body translating along the axis (the only free DOF in axisymmetry);
    /// "fe": a hollow elastic sphere (finite elements) whose outer surface is the body.
    pub kind: StructureModel,
    /// Rigid: the body's mass. FE: the shell's total mass (or `density_kg_m3`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// FE sphere: wall thickness (the outer radius is the body's radius). FE disk wetted on one
    /// face: the plate's thickness, if thinner than the disk (default: the disk's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub youngs_modulus_pa: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    /// FE: shell density (or `mass_kg`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density_kg_m3: Option<f64>,
    /// FE: pressure inside the sphere (default: the liquid's ambient pressure at its centre).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub internal_pressure_pa: Option<f64>,
    /// FE: elements through the thickness (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness_elements: Option<usize>,
    /// FE: incompatible modes by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub formulation: Option<FeFormulation>,
    /// FE: "average-acceleration" (default), `{ hht_alpha = A }` or
    /// `{ generalized_alpha_rho_inf = R }`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scheme: Option<toml::Value>,
    /// FE: Rayleigh damping `C = alpha M + beta K` (default 0, 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rayleigh_alpha_per_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rayleigh_beta_s: Option<f64>,
    /// FE disk: radius of the flexible (elastic) centre, clamped at its edge; the disk beyond
    /// it is rigid and fixed (default: the disk's radius, the whole disk flexible).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flexible_radius_m: Option<f64>,
    /// FE disk: face segments (and radial elements) across the flexible centre, uniform; the
    /// rest of the body's `segments` grow geometrically from that spacing out to the rim.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flexible_segments: Option<usize>,
    /// FE disk: the plate's mass per unit area (or `density_kg_m3`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_per_area_kg_m2: Option<f64>,
    /// FE disk: the faces in the liquid, "both" (default), "bottom" or "top"; a dry face
    /// carries `internal_pressure_pa` (default: the ambient pressure at the plate's depth).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wetted_faces: Option<WettedFaces>,
    /// Rigid body or FE sphere: its weight is taken equal to the buoyancy of the liquid it
    /// displaces (a ballasted or supported body, in equilibrium before the bubble acts), its
    /// mass and inertia unchanged (default false: it sinks or rises under its weight and the
    /// liquid's pressure).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub neutrally_buoyant: Option<bool>,
}

/// Coupling of the fluid with the structures.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CouplingInput {
    pub scheme: CouplingSchemeKind,
    /// Implicit: IQN-ILS by default.
    pub acceleration: AccelerationKind,
    /// Relaxation factor of the first iteration (and of every one with "constant").
    pub relaxation: f64,
    /// IQN-ILS: windows whose columns are reused.
    pub reuse: usize,
    pub relative_tolerance: f64,
    pub absolute_tolerance: f64,
    pub max_iterations: u32,
    /// Times a window that does not converge is tried again with half the step.
    pub non_convergence_retries: u32,
    /// How long one exchange with a structure process may take before the structure counts as
    /// hung and the run stops, s.
    pub step_timeout_s: f64,
    /// Hand the structures the liquid's added-mass operator on their wetted surfaces, to take
    /// into their own implicit solve (for structures that declare the capability).
    pub added_mass: bool,
    /// Local error allowed in the structure's wetted-node displacements per window, m.
    pub structure_tolerance_m: Option<f64>,
}

impl Default for CouplingInput {
    fn default() -> Self {
        CouplingInput {
            scheme: CouplingSchemeKind::Implicit,
            acceleration: AccelerationKind::IqnIls,
            relaxation: 0.1,
            reuse: 0,
            relative_tolerance: 1e-6,
            absolute_tolerance: 1e-10,
            max_iterations: 50,
            non_convergence_retries: 2,
            step_timeout_s: 600.0,
            added_mass: false,
            structure_tolerance_m: None,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PrescribedInput {
    pub times_s: Vec<f64>,
    /// Axial velocity at those times (piecewise linear in between).
    pub velocities_m_s: Vec<f64>,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ProbeInput {
    pub name: String,
    /// A point ([x, y, z] or [r, z]); with `body` the nearest node of that body's surface.
    pub at_m: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<String>,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct NumericsInput {
    pub bubble_segments: usize,
    pub tolerance: f64,
    pub dphi_max: f64,
    pub dt_max: f64,
    pub quadrature_points: usize,
    pub singular_quadrature_points: usize,
    pub near_ratio: f64,
    pub redistribute_ratio: f64,
    pub curvature_refinement: f64,
    /// Cap on the curvature-refined node density, relative to equal arc length (none: no cap).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_node_density: Option<f64>,
    pub smoothing_interval: usize,
    pub jet_gap: f64,
    pub max_steps: usize,
}

impl Default for NumericsInput {
    fn default() -> Self {
        let n = Numerics::default();
        NumericsInput {
            bubble_segments: 24,
            tolerance: n.tolerance,
            dphi_max: n.dphi_max,
            dt_max: n.dt_max,
            quadrature_points: n.quadrature.regular_points,
            singular_quadrature_points: n.quadrature.singular_points,
            near_ratio: n.quadrature.near_ratio,
            redistribute_ratio: n.redistribute_ratio,
            curvature_refinement: n.curvature_refinement,
            max_node_density: None,
            smoothing_interval: n.smoothing_interval,
            jet_gap: n.jet_gap,
            max_steps: n.max_steps,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct OutputInput {
    /// Write a ParaView surface every this many steps (0: none; the first and last are
    /// always written when > 0).
    pub vtk_interval: usize,
    /// Azimuthal segments of the revolved surface (0: meridian lines only).
    pub revolve_segments: usize,
}

impl Default for OutputInput {
    fn default() -> Self {
        OutputInput {
            vtk_interval: 10,
            revolve_segments: 32,
        }
    }
}

/// Reference scales: length R_max (free-field maximum radius from the energy balance),
/// pressure P_o, time R_max sqrt(rho / P_o).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scales {
    pub length_m: f64,
    pub pressure_pa: f64,
    pub time_s: f64,
    pub density_kg_m3: f64,
}

impl Scales {
    pub fn velocity_m_s(&self) -> f64 {
        self.length_m / self.time_s
    }
    pub fn energy_j(&self) -> f64 {
        self.pressure_pa * self.length_m.powi(3)
    }
    pub fn volume_m3(&self) -> f64 {
        self.length_m.powi(3)
    }
    /// Impulse rho R^3 (R/T) = R^3 sqrt(rho P_o)... in N s: pressure * length^2 * time.
    pub fn impulse_n_s(&self) -> f64 {
        self.pressure_pa * self.length_m.powi(2) * self.time_s
    }
    pub fn force_n(&self) -> f64 {
        self.pressure_pa * self.length_m.powi(2)
    }
    /// Acceleration R_max / T^2 in m/s^2.
    pub fn acceleration_m_s2(&self) -> f64 {
        self.length_m / (self.time_s * self.time_s)
    }
    /// The added-mass operator's unit (pressure per acceleration), rho R_max = P_o T^2 /
    /// R_max, in Pa per m/s^2.
    pub fn added_mass_pa_s2_m(&self) -> f64 {
        self.pressure_pa * self.time_s * self.time_s / self.length_m
    }
}

/// What a charge resolves to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChargeResolution {
    pub explosive: String,
    pub similitude_max_radius_m: f64,
    pub similitude_period_s: f64,
    pub initial_radius_m: f64,
    pub initial_gas_pressure_pa: f64,
    pub source: String,
}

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

/// A case-file problem, with the key it concerns.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CaseError {
    #[error("line {line}, column {column}: {message}")]
    Syntax {
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{key}: {message}")]
    Invalid { key: String, message: String },
}

fn invalid(key: &str, message: impl Into<String>) -> CaseError {
    CaseError::Invalid {
        key: key.to_string(),
        message: message.into(),
    }
}

fn positive(key: &str, v: f64) -> Result<f64, CaseError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(key, format!("must be a positive number (got {v})")))
    }
}

fn non_negative(key: &str, v: f64) -> Result<f64, CaseError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(invalid(key, format!("must be zero or positive (got {v})")))
    }
}

/// Axial coordinate of a point that must lie on the symmetry axis.
fn on_axis(key: &str, p: &[f64]) -> Result<f64, CaseError> {
    match p {
        [r, z] | [r, _, z]
            if p.len() == 2 && *r == 0.0 || p.len() == 3 && *r == 0.0 && p[1] == 0.0 =>
        {
            if z.is_finite() {
                Ok(*z)
            } else {
                Err(invalid(key, "must be finite"))
            }
        }
        [_, _] | [_, _, _] => Err(invalid(
            key,
            "an axisymmetric scene needs this point on the axis (x = y = 0, or r = 0)",
        )),
        _ => Err(invalid(
            key,
            format!(
                "must have 2 ([r, z]) or 3 ([x, y, z]) components (got {})",
                p.len()
            ),
        )),
    }
}

/// (r, z) of any point.
fn meridian_point(key: &str, p: &[f64]) -> Result<(f64, f64), CaseError> {
    let (r, z) = match p {
        [r, z] => (*r, *z),
        [x, y, z] => (x.hypot(*y), *z),
        _ => {
            return Err(invalid(
                key,
                format!(
                    "must have 2 ([r, z]) or 3 ([x, y, z]) components (got {})",
                    p.len()
                ),
            ))
        }
    };
    if r.is_finite() && z.is_finite() && r >= 0.0 {
        Ok((r, z))
    } else {
        Err(invalid(key, "must be finite with r >= 0"))
    }
}

/// Parses the TOML text (syntax and unknown keys reported with line and column).
pub fn parse(text: &str) -> Result<CaseFile, CaseError> {
    toml::from_str::<CaseFile>(text).map_err(|e| {
        let (line, column) = e
            .span()
            .map(|s| {
                let before = &text[..s.start.min(text.len())];
                let line = before.matches('\n').count() + 1;
                let column = before
                    .rsplit('\n')
                    .next()
                    .map(|l| l.chars().count())
                    .unwrap_or(0)
                    + 1;
                (line, column)
            })
            .unwrap_or((0, 0));
        CaseError::Syntax {
            line,
            column,
            message: e.message().replace('\n', " "),
        }
    })
}

/// Parses and resolves.
pub fn resolve_str(text: &str) -> Result<Resolved, CaseError> {
    resolve(parse(text)?)
}

/// Validates a parsed case and builds the nondimensional scene.
pub fn resolve(case: CaseFile) -> Result<Resolved, CaseError> {
    // `geometry` has one value so far (GeometryKind): serde refuses any other
    if case.name.trim().is_empty() || case.name.contains(['/', '\\']) {
        return Err(invalid(
            "name",
            "must be a non-empty name without path separators",
        ));
    }
    let l = &case.liquid;
    let rho = positive("liquid.density_kg_m3", l.density_kg_m3)?;
    let p0 = positive("liquid.ambient_pressure_pa", l.ambient_pressure_pa)?;
    let pv = non_negative("liquid.vapour_pressure_pa", l.vapour_pressure_pa)?;
    if pv >= p0 {
        return Err(invalid(
            "liquid.vapour_pressure_pa",
            "must be below the ambient pressure",
        ));
    }
    let g = non_negative("liquid.gravity_m_s2", l.gravity_m_s2)?;
    let sigma = non_negative("liquid.surface_tension_n_m", l.surface_tension_n_m)?;
    let b = &case.bubble;
    let zc_m = on_axis("bubble.center_m", &b.center_m)?;
    let k = b.polytropic_index;
    if !(k.is_finite() && (1.0..=5.0 / 3.0).contains(&k)) {
        return Err(invalid(
            "bubble.polytropic_index",
            format!("must lie between 1 and 5/3 (got {k})"),
        ));
    }
    let (r0_m, pg_pa, charge) = match &b.charge {
        Some(c) => {
            if b.initial_radius_m.is_some() || b.initial_gas_pressure_pa.is_some() {
                return Err(invalid("bubble.charge", "give either [bubble.charge] or initial_radius_m and initial_gas_pressure_pa, not both"));
            }
            let ex = similitude::explosive_by_name(&c.explosive).ok_or_else(|| {
                invalid(
                    "bubble.charge.explosive",
                    format!("unknown explosive \"{}\" (known: TNT, CH-6)", c.explosive),
                )
            })?;
            let w = positive("bubble.charge.mass_kg", c.mass_kg)?;
            let depth = positive("bubble.charge.depth_m", c.depth_m)?;
            let head_pressure =
                rho * if g > 0.0 { g } else { 9.81 } * (depth + similitude::ATMOSPHERIC_HEAD_M);
            if ((head_pressure - p0) / p0).abs() > 0.02 {
                return Err(invalid(
                    "liquid.ambient_pressure_pa",
                    format!("{p0} Pa disagrees with the charge depth: rho g (depth + {} m) = {head_pressure:.0} Pa", similitude::ATMOSPHERIC_HEAD_M),
                ));
            }
            let (rmax, period) = similitude::free_field(&ex, w, depth);
            let t_ref = rmax * (rho / (p0 - pv)).sqrt();
            let (r0, eps) = similitude::calibrate(period / t_ref, k)
                .ok_or_else(|| invalid("bubble.charge", format!("no initial state with polytropic index {k} reproduces the similitude period")))?;
            let res = ChargeResolution {
                explosive: ex.name.into(),
                similitude_max_radius_m: rmax,
                similitude_period_s: period,
                initial_radius_m: r0 * rmax,
                initial_gas_pressure_pa: eps * (p0 - pv),
                source: ex.source.into(),
            };
            (r0 * rmax, eps * (p0 - pv), Some(res))
        }
        None => {
            let r0 = b.initial_radius_m.ok_or_else(|| {
                invalid(
                    "bubble.initial_radius_m",
                    "missing (or give a [bubble.charge])",
                )
            })?;
            let pg = b.initial_gas_pressure_pa.ok_or_else(|| {
                invalid(
                    "bubble.initial_gas_pressure_pa",
                    "missing (or give a [bubble.charge])",
                )
            })?;
            (
                positive("bubble.initial_radius_m", r0)?,
                non_negative("bubble.initial_gas_pressure_pa", pg)?,
                None,
            )
        }
    };
    // R_max in an infinite liquid from the energy balance; a cavity that cannot grow starts at
    // its maximum.
    let length = max_radius_from_energy(r0_m, pg_pa, p0 - pv, sigma, k).unwrap_or(r0_m);
    let scales = Scales {
        length_m: length,
        pressure_pa: p0,
        time_s: length * (rho / p0).sqrt(),
        density_kg_m3: rho,
    };
    let end = positive("time.end_s", case.time.end_s)? / scales.time_s;

    let wall = match &case.wall {
        None => Wall::None,
        Some(WallInput {
            kind: WallKind::RigidPlane,
        }) => Wall::PlaneZ0,
    };
    if wall == Wall::PlaneZ0 && zc_m - r0_m < -1e-12 * length {
        return Err(invalid("bubble.center_m", format!("the bubble (radius {r0_m} m) overlaps the wall z = 0: its centre is at z = {zc_m} m")));
    }
    let n_in = &case.numerics;
    if n_in.bubble_segments < 8 || n_in.bubble_segments > 400 {
        return Err(invalid(
            "numerics.bubble_segments",
            "must lie between 8 and 400",
        ));
    }
    positive("numerics.tolerance", n_in.tolerance)?;
    positive("numerics.dphi_max", n_in.dphi_max)?;
    positive("numerics.dt_max", n_in.dt_max)?;
    positive("numerics.near_ratio", n_in.near_ratio)?;
    positive("numerics.jet_gap", n_in.jet_gap)?;
    if !(2..=32).contains(&n_in.quadrature_points) {
        return Err(invalid(
            "numerics.quadrature_points",
            "must lie between 2 and 32",
        ));
    }
    if !(2..=24).contains(&n_in.singular_quadrature_points) {
        return Err(invalid(
            "numerics.singular_quadrature_points",
            "must lie between 2 and 24",
        ));
    }
    if n_in.redistribute_ratio.is_nan() || n_in.redistribute_ratio <= 1.0 {
        return Err(invalid(
            "numerics.redistribute_ratio",
            "must be greater than 1",
        ));
    }
    let numerics = Numerics {
        quadrature: QuadratureOptions {
            regular_points: n_in.quadrature_points,
            singular_points: n_in.singular_quadrature_points,
            near_ratio: n_in.near_ratio,
            ..Default::default()
        },
        tolerance: n_in.tolerance,
        dphi_max: n_in.dphi_max,
        dt_max: n_in.dt_max,
        dt_initial: 1e-6,
        redistribute_ratio: n_in.redistribute_ratio,
        curvature_refinement: non_negative(
            "numerics.curvature_refinement",
            n_in.curvature_refinement,
        )?,
        max_node_density: match n_in.max_node_density {
            None => f64::INFINITY,
            Some(v) if v >= 1.0 => v,
            Some(_) => {
                return Err(invalid(
                    "numerics.max_node_density",
                    "must be at least 1 (the density of equal arc length)",
                ))
            }
        },
        smoothing_interval: n_in.smoothing_interval,
        jet_gap: n_in.jet_gap,
        max_steps: n_in.max_steps,
    };

    let mut bodies = Vec::new();
    let mut names: Vec<String> = Vec::new();
    let mut structures = Vec::new();
    for (i, bi) in case.bodies.iter().enumerate() {
        let key = |k: &str| format!("body[{i}].{k}");
        if names.contains(&bi.name) || bi.name.trim().is_empty() || bi.name == "bubble" {
            return Err(invalid(
                &key("name"),
                format!("\"{}\" is empty, reserved or used twice", bi.name),
            ));
        }
        // a disk's plate: its flexible radius (m) and segments, validated once
        let mut plate_layout_m: Option<(f64, usize)> = None;
        let geometry = match bi.shape {
            BodyShape::Sphere => {
                let (zc, a) = centre_and_radius(bi, &key)?;
                let n = bi.segments.unwrap_or(48);
                if n < 8 {
                    return Err(invalid(&key("segments"), "must be at least 8"));
                }
                BodyGeometry::sphere(zc / length, a / length, n)
            }
            BodyShape::Disk => {
                let (zc, a) = centre_and_radius(bi, &key)?;
                let h = positive(
                    &key("thickness_m"),
                    bi.thickness_m
                        .ok_or_else(|| invalid(&key("thickness_m"), "missing"))?,
                )?;
                let n = bi.segments.unwrap_or(40);
                let ne = bi.edge_segments.unwrap_or(2);
                let axis_spacing = match bi.axis_spacing_m {
                    Some(v) => Some(positive(&key("axis_spacing_m"), v)? / length),
                    None => None,
                };
                if n < 4 || ne < 1 {
                    return Err(invalid(
                        &key("segments"),
                        "a disk needs at least 4 face segments and 1 edge segment",
                    ));
                }
                plate_layout_m = match (bi.motion, &bi.structure) {
                    (MotionKind::Structure, Some(st)) if st.kind == StructureModel::Fe => {
                        Some(plate_layout(st, &|k| key(&format!("structure.{k}")), a, n)?)
                    }
                    _ => None,
                };
                match plate_layout_m {
                    Some((flexible_m, n_flexible)) => {
                        if axis_spacing.is_some() {
                            return Err(invalid(
                                &key("axis_spacing_m"),
                                "not used by a disk with a plate: its flexible centre has uniform segments (structure.flexible_segments)",
                            ));
                        }
                        let radii = plate_face_radii(
                            flexible_m / length,
                            n_flexible,
                            a / length,
                            n - n_flexible,
                        );
                        BodyGeometry::disk_with_radii(
                            (zc - 0.5 * h) / length,
                            h / length,
                            &radii,
                            ne,
                        )
                    }
                    None => BodyGeometry::disk(
                        (zc - 0.5 * h) / length,
                        a / length,
                        h / length,
                        n,
                        ne,
                        axis_spacing,
                    ),
                }
            }
            BodyShape::Meridian => {
                let pts = bi
                    .points_m
                    .as_ref()
                    .ok_or_else(|| invalid(&key("points_m"), "missing"))?;
                if pts.len() < 3 {
                    return Err(invalid(&key("points_m"), "needs at least 3 points"));
                }
                if pts[0][0] != 0.0 || pts[pts.len() - 1][0] != 0.0 {
                    return Err(invalid(
                        &key("points_m"),
                        "the first and last points must lie on the axis (r = 0)",
                    ));
                }
                if pts
                    .iter()
                    .any(|p| !(p[0] >= 0.0 && p[0].is_finite() && p[1].is_finite()))
                {
                    return Err(invalid(
                        &key("points_m"),
                        "points must be finite with r >= 0",
                    ));
                }
                if pts.windows(2).any(|w| w[0] == w[1]) {
                    return Err(invalid(&key("points_m"), "two consecutive points coincide"));
                }
                let corners = bi.corners.clone().unwrap_or_default();
                if corners.iter().any(|&c| c == 0 || c >= pts.len() - 1) {
                    return Err(invalid(
                        &key("corners"),
                        "corner indices must be interior points",
                    ));
                }
                BodyGeometry {
                    r: pts.iter().map(|p| p[0] / length).collect(),
                    z: pts.iter().map(|p| p[1] / length).collect(),
                    corners,
                }
            }
        };
        if geometry.polygon_volume() <= 0.0 {
            return Err(invalid(&key("points_m"), "the meridian must run from the top axis point down to the bottom one (it encloses a negative volume)"));
        }
        if wall == Wall::PlaneZ0 && geometry.z.iter().any(|&z| z < 0.0) {
            return Err(invalid(
                &key("center_m"),
                "the body reaches below the wall z = 0",
            ));
        }
        // the bubble must start clear of the body
        let (zb, rb) = (zc_m / length, r0_m / length);
        let dmin = (0..geometry.len() - 1)
            .map(|j| {
                point_segment_distance(
                    (0.0, zb),
                    (geometry.r[j], geometry.z[j]),
                    (geometry.r[j + 1], geometry.z[j + 1]),
                )
            })
            .fold(f64::MAX, f64::min);
        if dmin <= rb || point_in_meridian((0.0, zb), &geometry) {
            return Err(invalid(&key("name"), format!("the bubble overlaps body \"{}\" (clearance {:.4} m from the bubble centre, radius {r0_m} m)", bi.name, dmin * length)));
        }
        let motion: Box<dyn BodyMotion> = match bi.motion {
            MotionKind::Fixed => {
                if bi.prescribed.is_some() {
                    return Err(invalid(
                        &key("prescribed"),
                        "only allowed with motion = \"prescribed\"",
                    ));
                }
                Box::new(Fixed)
            }
            MotionKind::Prescribed => {
                let p = bi.prescribed.as_ref().ok_or_else(|| {
                    invalid(
                        &key("prescribed"),
                        "motion = \"prescribed\" needs a [body.prescribed] table",
                    )
                })?;
                if p.times_s.is_empty() || p.times_s.len() != p.velocities_m_s.len() {
                    return Err(invalid(
                        &key("prescribed"),
                        "times_s and velocities_m_s must be non-empty and of equal length",
                    ));
                }
                if p.times_s.windows(2).any(|w| w[1].is_nan() || w[1] <= w[0]) || p.times_s[0] < 0.0
                {
                    return Err(invalid(
                        &key("prescribed.times_s"),
                        "must be non-negative and strictly increasing",
                    ));
                }
                if p.velocities_m_s.iter().any(|v| !v.is_finite()) {
                    return Err(invalid(&key("prescribed.velocities_m_s"), "must be finite"));
                }
                Box::new(PrescribedTranslation {
                    times: p.times_s.iter().map(|t| t / scales.time_s).collect(),
                    velocities: p
                        .velocities_m_s
                        .iter()
                        .map(|v| v / scales.velocity_m_s())
                        .collect(),
                })
            }
            MotionKind::Structure => {
                let st = bi.structure.as_ref().ok_or_else(|| {
                    invalid(
                        &key("structure"),
                        "motion = \"structure\" needs a [body.structure] table",
                    )
                })?;
                let centre_z_m = match bi.center_m.as_deref() {
                    Some(c) => on_axis(&key("center_m"), c)?,
                    None => 0.5 * (geometry.z[0] + geometry.z[geometry.len() - 1]) * length,
                };
                let kind = match st.kind {
                    StructureModel::Rigid => {
                        if let Some(k) = fe_only_keys(st).first() {
                            return Err(invalid(
                                &key(&format!("structure.{k}")),
                                "only used with kind = \"fe\"",
                            ));
                        }
                        let m = st
                            .mass_kg
                            .ok_or_else(|| invalid(&key("structure.mass_kg"), "missing"))?;
                        StructureKind::Rigid {
                            mass_kg: positive(&key("structure.mass_kg"), m)?,
                        }
                    }
                    StructureModel::Fe if bi.shape == BodyShape::Disk => {
                        let (zc_disk, _) = centre_and_radius(bi, &key)?;
                        let h = bi.thickness_m.unwrap_or(0.0);
                        StructureKind::FePlate(fe_plate(
                            st,
                            &|k| key(&format!("structure.{k}")),
                            plate_layout_m.expect("a disk with kind = \"fe\" has its plate layout"),
                            h,
                            zc_disk - 0.5 * h,
                            &|z| p0 + rho * g * (zc_m - z),
                        )?)
                    }
                    StructureModel::Fe => {
                        if bi.shape != BodyShape::Sphere {
                            return Err(invalid(
                                &key("structure.kind"),
                                format!(
                                    "kind = \"fe\" is available for shape = \"sphere\" or \"disk\" bodies only (got shape = \"{}\")",
                                    bi.shape.as_str()
                                ),
                            ));
                        }
                        let (_, radius_m) = centre_and_radius(bi, &key)?;
                        // the liquid's ambient pressure at the centre, as the fluid defines
                        // hydrostatics (P_o at the initial bubble centre)
                        let ambient_at_centre = p0 + rho * g * (zc_m - centre_z_m);
                        StructureKind::FeSphere(fe_sphere(
                            st,
                            &|k| key(&format!("structure.{k}")),
                            radius_m,
                            bi.segments.unwrap_or(48),
                            ambient_at_centre,
                        )?)
                    }
                };
                let body_nodes: Vec<usize> = match &kind {
                    StructureKind::FePlate(plate) => plate_body_nodes(&geometry, plate),
                    _ => (0..geometry.len()).collect(),
                };
                let neutrally_buoyant = st.neutrally_buoyant.unwrap_or(false);
                let structure_gravity_m_s2 = if neutrally_buoyant {
                    // the buoyancy of the facets the structure is loaded on: the displaced
                    // volume of the body's meridian as its nodes have it
                    let displaced_m3 = geometry.polygon_volume() * length.powi(3);
                    let mass_kg = match &kind {
                        StructureKind::Rigid { mass_kg } => *mass_kg,
                        StructureKind::FeSphere(fe) => match fe.shell {
                            ShellMass::TotalKg(m) => m,
                            // the mesh's outer facets are the body's, its inner ones the same
                            // polar angles at the inner radius
                            ShellMass::DensityKgM3(d) => {
                                let inner = 1.0 - fe.thickness_m / fe.radius_m;
                                d * displaced_m3 * (1.0 - inner.powi(3))
                            }
                        },
                        StructureKind::FePlate(_) => {
                            let why =
                                "a plate's weight is carried by its supports (it takes no gravity)";
                            return Err(invalid(&key("structure.neutrally_buoyant"), why));
                        }
                    };
                    g * rho * displaced_m3 / mass_kg
                } else {
                    g
                };
                structures.push(StructureSpec {
                    body: i,
                    name: bi.name.clone(),
                    kind,
                    nodes_m: body_nodes
                        .iter()
                        .map(|&j| [geometry.r[j] * length, geometry.z[j] * length])
                        .collect(),
                    body_nodes,
                    body_node_count: geometry.len(),
                    centre_z_m,
                    gravity_m_s2: structure_gravity_m_s2,
                    neutrally_buoyant,
                });
                let n = geometry.len();
                let rest = InterfaceState {
                    displacement: vec![0.0; 2 * n],
                    velocity: vec![0.0; 2 * n],
                    acceleration: None,
                };
                Box::new(WindowMotion {
                    t0: 0.0,
                    t1: 1.0,
                    start: rest.clone(),
                    end: rest,
                })
            }
        };
        if bi.structure.is_some() && bi.motion != MotionKind::Structure {
            return Err(invalid(
                &key("structure"),
                "only allowed with motion = \"structure\"",
            ));
        }
        names.push(bi.name.clone());
        bodies.push(Body {
            name: bi.name.clone(),
            geometry,
            motion,
        });
    }
    let mut probes = Vec::new();
    for (i, p) in case.probes.iter().enumerate() {
        let key = format!("probe[{i}]");
        let (r, z) = meridian_point(&format!("{key}.at_m"), &p.at_m)?;
        let (r, z) = (r / length, z / length);
        let location = match &p.body {
            Some(name) => {
                let bi = names.iter().position(|n| n == name).ok_or_else(|| {
                    invalid(&format!("{key}.body"), format!("no body named \"{name}\""))
                })?;
                let g = &bodies[bi].geometry;
                let node = (0..g.len())
                    .min_by(|&a, &b| {
                        let da = (g.r[a] - r).hypot(g.z[a] - z);
                        let db = (g.r[b] - r).hypot(g.z[b] - z);
                        da.total_cmp(&db)
                    })
                    .expect("bodies have nodes");
                ProbeLocation::BodyNode { body: bi, node }
            }
            None => {
                if wall == Wall::PlaneZ0 && z < 0.0 {
                    return Err(invalid(&format!("{key}.at_m"), "lies below the wall"));
                }
                ProbeLocation::Liquid { r, z }
            }
        };
        if p.name.is_empty()
            || !p
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(invalid(
                &format!("{key}.name"),
                "use letters, digits, '-' and '_' only (it names a CSV column)",
            ));
        }
        probes.push(Probe {
            name: p.name.clone(),
            location,
        });
    }
    let scene = Scene {
        bubble: BubbleSpec {
            initial_radius: r0_m / length,
            center_z: zc_m / length,
            strength: pg_pa / p0,
            polytropic_index: k,
            vapour_pressure: pv / p0,
            surface_tension: sigma / (p0 * length),
            segments: n_in.bubble_segments,
            initial_potential: 0.0,
        },
        gravity: rho * g * length / p0,
        wall,
        bodies,
        probes,
        numerics,
        end_time: end,
    };
    let coupling = coupling_options(&case.coupling, length)?;
    Ok(Resolved {
        case,
        scene,
        scales,
        charge,
        body_names: names,
        structures,
        coupling,
    })
}

/// The keys of `[body.structure]` that only a finite-element structure uses (those present).
fn fe_only_keys(st: &StructureInput) -> Vec<&'static str> {
    [
        ("thickness_m", st.thickness_m.is_some()),
        ("youngs_modulus_pa", st.youngs_modulus_pa.is_some()),
        ("poisson_ratio", st.poisson_ratio.is_some()),
        ("density_kg_m3", st.density_kg_m3.is_some()),
        ("internal_pressure_pa", st.internal_pressure_pa.is_some()),
        ("thickness_elements", st.thickness_elements.is_some()),
        ("formulation", st.formulation.is_some()),
        ("scheme", st.scheme.is_some()),
        ("rayleigh_alpha_per_s", st.rayleigh_alpha_per_s.is_some()),
        ("rayleigh_beta_s", st.rayleigh_beta_s.is_some()),
        ("flexible_radius_m", st.flexible_radius_m.is_some()),
        ("flexible_segments", st.flexible_segments.is_some()),
        ("mass_per_area_kg_m2", st.mass_per_area_kg_m2.is_some()),
        ("wetted_faces", st.wetted_faces.is_some()),
    ]
    .into_iter()
    .filter_map(|(k, present)| present.then_some(k))
    .collect()
}

/// The material, element and integrator keys of `[body.structure] kind = "fe"` (sphere or
/// plate).
struct FeCommon {
    youngs_modulus_pa: f64,
    poisson_ratio: f64,
    thickness_elements: usize,
    formulation: String,
    scheme: FeScheme,
    rayleigh_alpha_per_s: f64,
    rayleigh_beta_s: f64,
}

fn fe_common(st: &StructureInput, key: &dyn Fn(&str) -> String) -> Result<FeCommon, CaseError> {
    let required = |k: &str, v: Option<f64>| v.ok_or_else(|| invalid(&key(k), "missing"));
    let youngs_modulus_pa = positive(
        &key("youngs_modulus_pa"),
        required("youngs_modulus_pa", st.youngs_modulus_pa)?,
    )?;
    let nu = required("poisson_ratio", st.poisson_ratio)?;
    if !(nu > -1.0 && nu < 0.5) {
        return Err(invalid(
            &key("poisson_ratio"),
            format!("must lie in (-1, 0.5) (got {nu})"),
        ));
    }
    let thickness_elements = st.thickness_elements.unwrap_or(1);
    if !(1..=64).contains(&thickness_elements) {
        return Err(invalid(
            &key("thickness_elements"),
            format!("must lie between 1 and 64 (got {thickness_elements})"),
        ));
    }
    let formulation = st.formulation.unwrap_or_default().as_str().to_string();
    let scheme = match &st.scheme {
        None => FeScheme::AverageAcceleration,
        Some(toml::Value::String(s)) if s == "average-acceleration" => {
            FeScheme::AverageAcceleration
        }
        Some(toml::Value::Table(t)) if t.len() == 1 => {
            let (name, v) = t.iter().next().expect("one entry");
            let x = match v {
                toml::Value::Float(x) => *x,
                toml::Value::Integer(i) => *i as f64,
                _ => f64::NAN,
            };
            match name.as_str() {
                "hht_alpha" if (-1.0 / 3.0..=0.0).contains(&x) => FeScheme::Hht { alpha: x },
                "hht_alpha" => {
                    return Err(invalid(
                        &key("scheme.hht_alpha"),
                        format!("must lie in [-1/3, 0] (got {v})"),
                    ))
                }
                "generalized_alpha_rho_inf" if (0.0..=1.0).contains(&x) => {
                    FeScheme::GeneralizedAlpha { rho_inf: x }
                }
                "generalized_alpha_rho_inf" => {
                    return Err(invalid(
                        &key("scheme.generalized_alpha_rho_inf"),
                        format!("must lie in [0, 1] (got {v})"),
                    ))
                }
                other => {
                    return Err(invalid(
                        &key("scheme"),
                        format!("unknown key \"{other}\" (hht_alpha, generalized_alpha_rho_inf)"),
                    ))
                }
            }
        }
        Some(other) => {
            return Err(invalid(
                &key("scheme"),
                format!("expected \"average-acceleration\", {{ hht_alpha = A }} or {{ generalized_alpha_rho_inf = R }} (got {other})"),
            ))
        }
    };
    Ok(FeCommon {
        youngs_modulus_pa,
        poisson_ratio: nu,
        thickness_elements,
        formulation,
        scheme,
        rayleigh_alpha_per_s: non_negative(
            &key("rayleigh_alpha_per_s"),
            st.rayleigh_alpha_per_s.unwrap_or(0.0),
        )?,
        rayleigh_beta_s: non_negative(&key("rayleigh_beta_s"), st.rayleigh_beta_s.unwrap_or(0.0))?,
    })
}

/// Which of two alternative keys was given, with its value.
enum OneOf {
    First(f64),
    Second(f64),
}

/// Exactly one of two alternative positive keys (`b.2` says what the second one is).
fn one_positive_of(
    key: &dyn Fn(&str) -> String,
    a: (&str, Option<f64>),
    b: (&str, Option<f64>, &str),
) -> Result<OneOf, CaseError> {
    match (a.1, b.1) {
        (Some(x), None) => Ok(OneOf::First(positive(&key(a.0), x)?)),
        (None, Some(y)) => Ok(OneOf::Second(positive(&key(b.0), y)?)),
        (Some(_), Some(_)) => Err(invalid(
            &key(b.0),
            format!("give either {} or {} ({}), not both", a.0, b.0, b.2),
        )),
        (None, None) => Err(invalid(
            &key(a.0),
            format!("missing (or give {}, {})", b.0, b.2),
        )),
    }
}

/// The plate keys of `[body.structure]` (those present).
fn plate_only_keys(st: &StructureInput) -> Vec<&'static str> {
    [
        ("flexible_radius_m", st.flexible_radius_m.is_some()),
        ("flexible_segments", st.flexible_segments.is_some()),
        ("mass_per_area_kg_m2", st.mass_per_area_kg_m2.is_some()),
        ("wetted_faces", st.wetted_faces.is_some()),
    ]
    .into_iter()
    .filter_map(|(k, present)| present.then_some(k))
    .collect()
}

/// Validates `[body.structure] kind = "fe"` of a sphere of radius `radius_m` with `segments`
/// meridian segments (`key` names a key of the table).
fn fe_sphere(
    st: &StructureInput,
    key: &dyn Fn(&str) -> String,
    radius_m: f64,
    segments: usize,
    ambient_at_centre_pa: f64,
) -> Result<FeSphere, CaseError> {
    if let Some(k) = plate_only_keys(st).first() {
        return Err(invalid(
            &key(k),
            "only used by a disk's plate (shape = \"disk\")",
        ));
    }
    let thickness_m = positive(
        &key("thickness_m"),
        st.thickness_m
            .ok_or_else(|| invalid(&key("thickness_m"), "missing"))?,
    )?;
    if thickness_m >= 0.5 * radius_m {
        return Err(invalid(
            &key("thickness_m"),
            format!("must be below half the sphere's radius {radius_m} m (got {thickness_m} m)"),
        ));
    }
    let common = fe_common(st, key)?;
    let shell = match one_positive_of(
        key,
        ("density_kg_m3", st.density_kg_m3),
        ("mass_kg", st.mass_kg, "the shell's total mass"),
    )? {
        OneOf::First(d) => ShellMass::DensityKgM3(d),
        OneOf::Second(m) => ShellMass::TotalKg(m),
    };
    let internal_pressure_pa = match st.internal_pressure_pa {
        Some(p) => non_negative(&key("internal_pressure_pa"), p)?,
        None => ambient_at_centre_pa,
    };
    Ok(FeSphere {
        radius_m,
        thickness_m,
        youngs_modulus_pa: common.youngs_modulus_pa,
        poisson_ratio: common.poisson_ratio,
        shell,
        internal_pressure_pa,
        circumferential_elements: segments,
        thickness_elements: common.thickness_elements,
        formulation: common.formulation,
        scheme: common.scheme,
        rayleigh_alpha_per_s: common.rayleigh_alpha_per_s,
        rayleigh_beta_s: common.rayleigh_beta_s,
    })
}

/// The flexible centre of an FE disk: its radius and uniform face segments (m, count), from
/// the disk's radius `radius_m` and `segments` face segments.
fn plate_layout(
    st: &StructureInput,
    key: &dyn Fn(&str) -> String,
    radius_m: f64,
    segments: usize,
) -> Result<(f64, usize), CaseError> {
    let flexible = match st.flexible_radius_m {
        Some(r) => positive(&key("flexible_radius_m"), r)?,
        None => radius_m,
    };
    if flexible > radius_m * (1.0 + 1e-12) {
        return Err(invalid(
            &key("flexible_radius_m"),
            format!("{flexible} m exceeds the disk's radius {radius_m} m"),
        ));
    }
    let whole = flexible >= radius_m * (1.0 - 1e-12);
    let n_flexible = match st.flexible_segments {
        Some(n) => n,
        None if whole => segments,
        None => {
            return Err(invalid(
                &key("flexible_segments"),
                "missing: give the face segments across the flexible centre (the rest of the disk's segments go to the rigid part)",
            ))
        }
    };
    if n_flexible < 2 {
        return Err(invalid(
            &key("flexible_segments"),
            format!("must be at least 2 (got {n_flexible})"),
        ));
    }
    if whole && n_flexible != segments {
        return Err(invalid(
            &key("flexible_segments"),
            format!("the whole disk is flexible, so it must equal the disk's segments ({segments}; got {n_flexible})"),
        ));
    }
    if !whole && n_flexible >= segments {
        return Err(invalid(
            &key("flexible_segments"),
            format!("must be below the disk's segments ({segments}; got {n_flexible}), which also cover the rigid part out to {radius_m} m"),
        ));
    }
    Ok((if whole { radius_m } else { flexible }, n_flexible))
}

/// Validates `[body.structure] kind = "fe"` of a disk (its plate's [`plate_layout`], the
/// disk's thickness `thickness_m` and bottom face at `z_bottom_m`).
fn fe_plate(
    st: &StructureInput,
    key: &dyn Fn(&str) -> String,
    (flexible_radius_m, radial_elements): (f64, usize),
    thickness_m: f64,
    z_bottom_m: f64,
    ambient_at: &dyn Fn(f64) -> f64,
) -> Result<FePlate, CaseError> {
    if st.mass_kg.is_some() {
        return Err(invalid(
            &key("mass_kg"),
            "give a plate's density_kg_m3 or mass_per_area_kg_m2",
        ));
    }
    let common = fe_common(st, key)?;
    let wetted_faces = st.wetted_faces.unwrap_or_default();
    // a plate wetted on one face may be thinner than the disk: it lies against that face, the
    // rest of the disk a rigid backing with a dry cavity behind the plate
    let disk_thickness_m = thickness_m;
    let thickness_m = match st.thickness_m {
        None => disk_thickness_m,
        Some(t) => {
            let t = positive(&key("thickness_m"), t)?;
            let same = (t - disk_thickness_m).abs() <= 1e-9 * disk_thickness_m;
            if wetted_faces == WettedFaces::Both && !same {
                return Err(invalid(
                    &key("thickness_m"),
                    format!("with both faces wetted the plate is the disk's whole thickness ({disk_thickness_m} m; got {t} m)"),
                ));
            }
            if t > disk_thickness_m * (1.0 + 1e-9) {
                return Err(invalid(
                    &key("thickness_m"),
                    format!("exceeds the disk's thickness {disk_thickness_m} m (got {t} m)"),
                ));
            }
            if same {
                disk_thickness_m
            } else {
                t
            }
        }
    };
    let z_bottom_m = match wetted_faces {
        WettedFaces::Top => z_bottom_m + disk_thickness_m - thickness_m,
        _ => z_bottom_m,
    };
    let density_kg_m3 = match one_positive_of(
        key,
        ("density_kg_m3", st.density_kg_m3),
        (
            "mass_per_area_kg_m2",
            st.mass_per_area_kg_m2,
            "the plate's mass per unit area",
        ),
    )? {
        OneOf::First(d) => d,
        OneOf::Second(m) => m / thickness_m,
    };
    let dry_z = match wetted_faces {
        WettedFaces::Both => {
            if st.internal_pressure_pa.is_some() {
                return Err(invalid(
                    &key("internal_pressure_pa"),
                    "both faces are wetted (wetted_faces = \"both\"): there is no dry face to load",
                ));
            }
            z_bottom_m
        }
        WettedFaces::Bottom => z_bottom_m + thickness_m,
        WettedFaces::Top => z_bottom_m,
    };
    let dry_face_pressure_pa = match st.internal_pressure_pa {
        Some(p) => non_negative(&key("internal_pressure_pa"), p)?,
        None => ambient_at(dry_z),
    };
    Ok(FePlate {
        flexible_radius_m,
        radial_elements,
        thickness_m,
        z_bottom_m,
        youngs_modulus_pa: common.youngs_modulus_pa,
        poisson_ratio: common.poisson_ratio,
        density_kg_m3,
        wetted_faces,
        dry_face_pressure_pa,
        thickness_elements: common.thickness_elements,
        formulation: common.formulation,
        scheme: common.scheme,
        rayleigh_alpha_per_s: common.rayleigh_alpha_per_s,
        rayleigh_beta_s: common.rayleigh_beta_s,
    })
}

/// The body nodes a plate's structure moves, in the body's order: the face nodes out to the
/// flexible radius (`n_face` nodes per face: `radial_elements + 1`) of the wetted faces.
fn plate_body_nodes(geometry: &BodyGeometry, plate: &FePlate) -> Vec<usize> {
    let n = plate.radial_elements + 1;
    let len = geometry.len();
    let top = 0..n;
    let bottom = len - n..len;
    match plate.wetted_faces {
        WettedFaces::Both => top.chain(bottom).collect(),
        WettedFaces::Top => top.collect(),
        WettedFaces::Bottom => bottom.collect(),
    }
}

/// The axial centre and the radius of a sphere or disk body (both required).
fn centre_and_radius(
    bi: &BodyInput,
    key: &dyn Fn(&str) -> String,
) -> Result<(f64, f64), CaseError> {
    let centre = bi
        .center_m
        .as_deref()
        .ok_or_else(|| invalid(&key("center_m"), "missing"))?;
    let zc = on_axis(&key("center_m"), centre)?;
    let radius = bi
        .radius_m
        .ok_or_else(|| invalid(&key("radius_m"), "missing"))?;
    Ok((zc, positive(&key("radius_m"), radius)?))
}

fn coupling_options(c: &CouplingInput, length_m: f64) -> Result<CouplingOptions, CaseError> {
    let omega = positive("coupling.relaxation", c.relaxation)?;
    if omega > 1.0 {
        return Err(invalid("coupling.relaxation", "must lie in (0, 1]"));
    }
    let scheme = match c.scheme {
        CouplingSchemeKind::Explicit => Scheme::Explicit,
        CouplingSchemeKind::Implicit => Scheme::Implicit(match c.acceleration {
            AccelerationKind::IqnIls => Acceleration::IqnIls {
                initial_omega: omega,
                reuse: c.reuse,
            },
            AccelerationKind::Aitken => Acceleration::Aitken {
                initial_omega: omega,
            },
            AccelerationKind::Constant => Acceleration::Constant { omega },
        }),
    };
    positive("coupling.step_timeout_s", c.step_timeout_s)?;
    if c.max_iterations == 0 {
        return Err(invalid("coupling.max_iterations", "must be at least 1"));
    }
    Ok(CouplingOptions {
        scheme,
        relative_tolerance: positive("coupling.relative_tolerance", c.relative_tolerance)?,
        absolute_tolerance: non_negative("coupling.absolute_tolerance", c.absolute_tolerance)?,
        max_iterations: c.max_iterations,
        non_convergence_retries: c.non_convergence_retries,
        added_mass: c.added_mass,
        structure_tolerance: match c.structure_tolerance_m {
            Some(v) => positive("coupling.structure_tolerance_m", v)? / length_m,
            None => CouplingOptions::default().structure_tolerance,
        },
    })
}

/// Whether an axis point lies inside the body (between its top and bottom axis points).
fn point_in_meridian(p: (f64, f64), g: &BodyGeometry) -> bool {
    let (top, bottom) = (g.z[0], g.z[g.len() - 1]);
    p.1 < top && p.1 > bottom
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const MINIMAL: &str = r#"
name = "rayleigh-free-field"
geometry = "axisymmetric"
[liquid]
density_kg_m3 = 1000.0
ambient_pressure_pa = 1.0e5
vapour_pressure_pa = 0.0
gravity_m_s2 = 0.0
surface_tension_n_m = 0.0
[bubble]
center_m = [0.0, 0.0, 0.0]
initial_radius_m = 0.1485
initial_gas_pressure_pa = 1.0e7
polytropic_index = 1.25
[time]
end_s = 0.02
"#;

    #[test]
    fn minimal_case_resolves_with_the_energy_balance_scale() {
        let r = resolve_str(MINIMAL).unwrap();
        // R0 = 0.1485 m, eps = 100, k = 1.25 gives R_max = 1.000 m (docs/REFERENCES.md s. 1)
        assert!(
            (r.scales.length_m - 1.0).abs() < 2e-4,
            "{}",
            r.scales.length_m
        );
        assert!((r.scales.time_s - 0.1).abs() < 1e-4);
        assert!((r.scene.bubble.strength - 100.0).abs() < 1e-12);
    }

    #[test]
    fn unknown_key_and_syntax_errors_name_line_and_column() {
        let bad = MINIMAL.replace(
            "vapour_pressure_pa = 0.0",
            "vapour_pressure_pa = 0.0\nviscosity = 1.0",
        );
        match parse(&bad) {
            Err(CaseError::Syntax { line, message, .. }) => {
                assert_eq!(line, 8);
                assert!(message.contains("viscosity"), "{message}");
            }
            other => panic!("{other:?}"),
        }
        match parse("name = \n") {
            Err(CaseError::Syntax { line: 1, .. }) => {}
            other => panic!("{other:?}"),
        }
    }

    /// Every enumerated key (serde enums): an unknown value is an error at its line and column
    /// that names the allowed values.
    #[test]
    fn unknown_enumerated_values_name_the_line_and_the_allowed_values() {
        let sphere_fe = |key: &str, value: &str| {
            FE_SPHERE.replace(
                "mass_kg = 82251.0",
                &format!("mass_kg = 82251.0\n{key} = {value}"),
            )
        };
        let with_wall = format!("{MINIMAL}\n[wall]\nkind = \"rigid-plane\"\n");
        let with_coupling = |key: &str| format!("{FE_SPHERE}\n[coupling]\n{key} = \"newton\"\n");
        let cases: Vec<(String, &str, &[&str])> = vec![
            (
                MINIMAL.replace("\"axisymmetric\"", "\"3d-panels\""),
                "3d-panels",
                &["axisymmetric"],
            ),
            (
                with_wall.replace("\"rigid-plane\"", "\"elastic\""),
                "elastic",
                &["rigid-plane"],
            ),
            (
                FE_SPHERE.replace("shape = \"sphere\"", "shape = \"cube\""),
                "cube",
                &["sphere", "disk", "meridian"],
            ),
            (
                FE_SPHERE.replace("motion = \"structure\"", "motion = \"drifting\""),
                "drifting",
                &["fixed", "prescribed", "structure"],
            ),
            (
                FE_SPHERE.replace("kind = \"fe\"", "kind = \"shell\""),
                "shell",
                &["rigid", "fe"],
            ),
            (
                sphere_fe("formulation", "\"q4\""),
                "q4",
                &["incompatible-modes", "b-bar", "plain"],
            ),
            (
                sphere_fe("wetted_faces", "\"left\""),
                "left",
                &["both", "bottom", "top"],
            ),
            (with_coupling("scheme"), "newton", &["implicit", "explicit"]),
            (
                with_coupling("acceleration"),
                "newton",
                &["iqn-ils", "aitken", "constant"],
            ),
        ];
        for (text, value, allowed) in cases {
            match parse(&text) {
                Err(CaseError::Syntax { line, message, .. }) => {
                    let key_line = text.lines().nth(line - 1).unwrap_or("");
                    assert!(
                        key_line.contains(value),
                        "line {line} is {key_line:?}: {message}"
                    );
                    assert!(
                        message.contains(&format!("unknown variant `{value}`")),
                        "{message}"
                    );
                    for a in allowed {
                        assert!(message.contains(&format!("`{a}`")), "{a}: {message}");
                    }
                }
                other => panic!("{value}: {other:?}"),
            }
        }
    }

    #[test]
    fn invalid_values_name_the_key() {
        let bad = MINIMAL.replace("initial_radius_m = 0.1485", "initial_radius_m = -0.1");
        let e = resolve_str(&bad).unwrap_err().to_string();
        assert!(e.starts_with("bubble.initial_radius_m"), "{e}");
        let capped = |v: &str| format!("{MINIMAL}\n[numerics]\nmax_node_density = {v}\n");
        let e = resolve_str(&capped("0.5")).unwrap_err().to_string();
        assert!(e.starts_with("numerics.max_node_density"), "{e}");
        let r = resolve_str(&capped("6.0")).unwrap();
        assert_eq!(r.scene.numerics.max_node_density, 6.0);
        assert!(resolve_str(MINIMAL)
            .unwrap()
            .scene
            .numerics
            .max_node_density
            .is_infinite());
        let wall = format!("{MINIMAL}\n[wall]\nkind = \"rigid-plane\"\n");
        let e = resolve_str(&wall).unwrap_err().to_string();
        assert!(e.contains("overlaps the wall"), "{e}");
    }

    /// The flexible sphere of cases/sphere-1.5-flexible.toml, in a minimal scene.
    const FE_SPHERE: &str = r#"
name = "fe"
geometry = "axisymmetric"
[liquid]
density_kg_m3 = 1000.0
ambient_pressure_pa = 923016.0
vapour_pressure_pa = 0.0
gravity_m_s2 = 9.81
surface_tension_n_m = 0.0
[bubble]
center_m = [0.0, 0.0, 2.439647]
initial_radius_m = 0.177
initial_gas_pressure_pa = 6.83e6
polytropic_index = 1.25
[[body]]
name = "sphere"
shape = "sphere"
center_m = [0.0, 0.0, 0.0]
radius_m = 1.774289
segments = 64
motion = "structure"
[body.structure]
kind = "fe"
thickness_m = 0.033268
youngs_modulus_pa = 9.5070648e9
poisson_ratio = 0.3
mass_kg = 82251.0
[time]
end_s = 0.0365
"#;

    #[test]
    fn a_probe_hydrostatic_pressure_is_that_of_the_liquid_at_rest_where_it_stands() {
        // the sphere's top is 0.665358 m below the bubble centre (where the ambient is P_o),
        // a liquid point 1 m above it: P_o + rho g 0.665358 and P_o - rho g 1
        let text = format!(
            "{FE_SPHERE}\n[[probe]]\nname = \"top\"\nat_m = [0.0, 1.774289]\nbody = \"sphere\"\n\
             [[probe]]\nname = \"above\"\nat_m = [0.0, 3.439647]\n"
        );
        let r = resolve_str(&text).unwrap();
        let pa = |i| r.scene.probe_hydrostatic_pressure(i) * r.scales.pressure_pa;
        assert_relative_eq!(pa(0), 923016.0 + 9810.0 * 0.665358, max_relative = 1e-9);
        assert_relative_eq!(pa(1), 923016.0 - 9810.0, max_relative = 1e-9);
        let no_gravity = text.replace("gravity_m_s2 = 9.81", "gravity_m_s2 = 0.0");
        let r = resolve_str(&no_gravity).unwrap();
        assert_eq!(r.scene.probe_hydrostatic_pressure(0), 1.0);
    }

    #[test]
    fn a_neutrally_buoyant_structure_weighs_what_it_displaces() {
        let neutral = FE_SPHERE.replace(
            "mass_kg = 82251.0",
            "mass_kg = 82251.0\nneutrally_buoyant = true",
        );
        let r = resolve_str(&neutral).unwrap();
        let s = &r.structures[0];
        assert!(s.neutrally_buoyant);
        // the facets' displaced mass: 64 segments give the sphere's 23 397 kg less 0.06 %
        let displaced_kg =
            1000.0 * r.scene.bodies[0].geometry.polygon_volume() * r.scales.length_m.powi(3);
        let sphere_kg = 1000.0 * 4.0 / 3.0 * std::f64::consts::PI * 1.774289f64.powi(3);
        assert_relative_eq!(displaced_kg, sphere_kg, max_relative = 1e-3);
        assert_relative_eq!(
            82251.0 * s.gravity_m_s2,
            displaced_kg * 9.81,
            max_relative = 1e-12
        );
        // by density: the mesh's volume between the outer facets and the inner ones
        let by_density = neutral.replace("mass_kg = 82251.0", "density_kg_m3 = 7850.0");
        let r = resolve_str(&by_density).unwrap();
        let inner = 1.0 - 0.033268 / 1.774289;
        let shell_kg = 7850.0 * displaced_kg / 1000.0 * (1.0 - inner * inner * inner);
        assert_relative_eq!(
            shell_kg * r.structures[0].gravity_m_s2,
            displaced_kg * 9.81,
            max_relative = 1e-12
        );
        // a rigid body
        let rigid = FE_SPHERE
            .split("[body.structure]")
            .next()
            .unwrap()
            .to_string()
            + "[body.structure]\nkind = \"rigid\"\nmass_kg = 50000.0\nneutrally_buoyant = true\n[time]\nend_s = 0.01\n";
        let r = resolve_str(&rigid).unwrap();
        assert_relative_eq!(
            50000.0 * r.structures[0].gravity_m_s2,
            displaced_kg * 9.81,
            max_relative = 1e-12
        );
        // default: the liquid's gravity
        assert_eq!(
            resolve_str(FE_SPHERE).unwrap().structures[0].gravity_m_s2,
            9.81
        );
        // a plate takes no gravity: the key is an error naming it
        let plate = PLATE.replace(
            "wetted_faces = \"both\"",
            "wetted_faces = \"both\"\nneutrally_buoyant = true",
        );
        assert_ne!(plate, PLATE);
        let e = resolve_str(&plate).unwrap_err().to_string();
        assert!(
            e.contains("structure.neutrally_buoyant") && e.contains("supports"),
            "{e}"
        );
    }

    const PLATE: &str = include_str!("../../cases/plate-flexible.toml");

    #[test]
    fn fe_plate_resolves_its_flexible_centre_onto_the_disk_nodes() {
        let r = resolve_str(PLATE).unwrap();
        let s = &r.structures[0];
        let StructureKind::FePlate(p) = &s.kind else {
            panic!("{:?}", s.kind)
        };
        // 97 lbm/ft^2 over R_max / 32
        assert_relative_eq!(
            p.density_kg_m3 * p.thickness_m,
            473.59548,
            max_relative = 1e-12
        );
        assert_eq!(p.radial_elements, 20);
        assert_eq!(p.wetted_faces, WettedFaces::Both);
        // 40 segments per face and one on the rim: 82 nodes; both faces out to R_f wetted
        assert_eq!(s.body_node_count, 82);
        assert_eq!(s.body_nodes.len(), 42);
        let g = &r.scene.bodies[0].geometry;
        let l = r.scales.length_m;
        for (k, &j) in s.body_nodes.iter().enumerate() {
            assert_relative_eq!(s.nodes_m[k][0], g.r[j] * l, epsilon = 1e-15);
            assert_relative_eq!(s.nodes_m[k][1], g.z[j] * l, epsilon = 1e-15);
            assert!(g.r[j] * l <= p.flexible_radius_m * (1.0 + 1e-12));
        }
        // uniform across the plate, R_f a node, growing out to R_p
        let rf = p.flexible_radius_m / l;
        for i in 0..=20 {
            assert_relative_eq!(g.r[i], rf * i as f64 / 20.0, max_relative = 1e-12);
        }
        let outer: Vec<f64> = g.r[20..=40].windows(2).map(|w| w[1] - w[0]).collect();
        assert_relative_eq!(outer[0], rf / 20.0, max_relative = 1e-9);
        assert!(outer.windows(2).all(|w| w[1] > w[0]));
        assert_relative_eq!(g.r[40] * l, 15.576404, max_relative = 1e-12);
        // the bottom face, rim to axis, ends the meridian
        assert_relative_eq!(s.nodes_m[41][0], 0.0);
        assert_relative_eq!(s.nodes_m[41][1], 0.1416037, max_relative = 1e-6);
    }

    #[test]
    fn fe_plate_errors_name_the_key() {
        let e = |from: &str, to: &str| {
            let text = PLATE.replace(from, to);
            assert_ne!(text, PLATE, "{from} not in the case");
            resolve_str(&text).unwrap_err().to_string()
        };
        let key = "body[0].structure.";
        for (from, to, want) in [
            (
                "flexible_radius_m = 0.47201225",
                "flexible_radius_m = 20.0",
                "flexible_radius_m",
            ),
            (
                "flexible_segments = 20",
                "flexible_segments = 40",
                "flexible_segments",
            ),
            ("flexible_segments = 20", "", "flexible_segments"),
            (
                "wetted_faces = \"both\"",
                "internal_pressure_pa = 1e5",
                "internal_pressure_pa",
            ),
            (
                "wetted_faces = \"both\"",
                "thickness_m = 0.003",
                "thickness_m",
            ),
            (
                "wetted_faces = \"both\"",
                "wetted_faces = \"bottom\"\nthickness_m = 0.01",
                "thickness_m",
            ),
            (
                "mass_per_area_kg_m2 = 473.59548",
                "mass_per_area_kg_m2 = 473.59548\ndensity_kg_m3 = 7850.0",
                "mass_per_area_kg_m2",
            ),
        ] {
            let got = e(from, to);
            assert!(got.starts_with(&format!("{key}{want}:")), "{to}: {got}");
        }
        // axis spacing is the plate's own business
        let got = e(
            "edge_segments = 1",
            "edge_segments = 1\naxis_spacing_m = 0.01",
        );
        assert!(got.starts_with("body[0].axis_spacing_m:"), "{got}");
        // plate keys on a sphere
        let got = fe_error(
            "mass_kg = 82251.0",
            "mass_kg = 82251.0\nflexible_radius_m = 1.0",
        );
        assert!(
            got.starts_with("body[0].structure.flexible_radius_m:"),
            "{got}"
        );
        // one wetted face: the plate may be thinner, against that face, its dry face loaded
        let r = resolve_str(&PLATE.replace(
            "wetted_faces = \"both\"",
            "wetted_faces = \"top\"\nthickness_m = 0.003",
        ))
        .unwrap();
        let StructureKind::FePlate(p) = &r.structures[0].kind else {
            panic!()
        };
        // the disk's top face: its centre plus half its thickness
        assert_relative_eq!(
            p.z_bottom_m + p.thickness_m,
            0.1445537 + 0.5 * 0.0059001531,
            max_relative = 1e-12
        );
        assert_relative_eq!(p.density_kg_m3, 473.59548 / 0.003, max_relative = 1e-12);
        // the ambient pressure at the dry (bottom) face of the plate: P_o - rho g z
        assert_relative_eq!(
            p.dry_face_pressure_pa,
            598425.7 - 1000.0 * 9.81 * p.z_bottom_m,
            max_relative = 1e-12
        );
        assert_eq!(r.structures[0].body_nodes, (0..21).collect::<Vec<_>>());
    }

    fn fe_error(from: &str, to: &str) -> String {
        let text = FE_SPHERE.replace(from, to);
        assert_ne!(text, FE_SPHERE, "{from} not in the case");
        resolve_str(&text).unwrap_err().to_string()
    }

    #[test]
    fn fe_sphere_resolves_with_its_defaults() {
        let r = resolve_str(FE_SPHERE).unwrap();
        assert_eq!(r.structures.len(), 1);
        let s = &r.structures[0];
        assert_eq!(s.nodes_m.len(), 65);
        let StructureKind::FeSphere(fe) = &s.kind else {
            panic!("{:?}", s.kind)
        };
        assert_eq!(fe.radius_m, 1.774289);
        assert_eq!(fe.thickness_m, 0.033268);
        assert_eq!(fe.shell, ShellMass::TotalKg(82251.0));
        assert_eq!(fe.circumferential_elements, 64);
        assert_eq!(fe.thickness_elements, 1);
        assert_eq!(fe.formulation, "incompatible-modes");
        assert_eq!(fe.scheme, FeScheme::AverageAcceleration);
        assert_eq!((fe.rayleigh_alpha_per_s, fe.rayleigh_beta_s), (0.0, 0.0));
        // the ambient pressure at the sphere's centre: P_o is at the bubble centre
        let expected = 923016.0 + 1000.0 * 9.81 * 2.439647;
        assert!(
            (fe.internal_pressure_pa - expected).abs() < 1e-6,
            "{}",
            fe.internal_pressure_pa
        );
        assert_eq!(s.gravity_m_s2, 9.81);
        // every optional key
        let text = FE_SPHERE.replace(
            "mass_kg = 82251.0",
            "density_kg_m3 = 7850.0\ninternal_pressure_pa = 1e5\nthickness_elements = 2\nformulation = \"b-bar\"\nscheme = { generalized_alpha_rho_inf = 0.9 }\nrayleigh_alpha_per_s = 1.0\nrayleigh_beta_s = 1e-6",
        );
        let r = resolve_str(&text).unwrap();
        let StructureKind::FeSphere(fe) = &r.structures[0].kind else {
            panic!()
        };
        assert_eq!(fe.shell, ShellMass::DensityKgM3(7850.0));
        assert_eq!(fe.internal_pressure_pa, 1e5);
        assert_eq!(fe.thickness_elements, 2);
        assert_eq!(fe.formulation, "b-bar");
        assert_eq!(fe.scheme, FeScheme::GeneralizedAlpha { rho_inf: 0.9 });
        assert_eq!((fe.rayleigh_alpha_per_s, fe.rayleigh_beta_s), (1.0, 1e-6));
        let hht = FE_SPHERE.replace(
            "mass_kg = 82251.0",
            "mass_kg = 82251.0\nscheme = { hht_alpha = -0.1 }",
        );
        let r = resolve_str(&hht).unwrap();
        let StructureKind::FeSphere(fe) = &r.structures[0].kind else {
            panic!()
        };
        assert_eq!(fe.scheme, FeScheme::Hht { alpha: -0.1 });
    }

    #[test]
    fn fe_sphere_errors_name_the_key() {
        let key = "body[0].structure.";
        for (from, to, want) in [
            (
                "mass_kg = 82251.0",
                "mass_kg = 82251.0\ndensity_kg_m3 = 7850.0",
                "mass_kg",
            ),
            ("mass_kg = 82251.0", "", "density_kg_m3"),
            ("mass_kg = 82251.0", "mass_kg = -1.0", "mass_kg"),
            ("thickness_m = 0.033268", "", "thickness_m"),
            ("thickness_m = 0.033268", "thickness_m = 1.0", "thickness_m"),
            (
                "poisson_ratio = 0.3",
                "poisson_ratio = 0.5",
                "poisson_ratio",
            ),
            (
                "youngs_modulus_pa = 9.5070648e9",
                "youngs_modulus_pa = 0.0",
                "youngs_modulus_pa",
            ),
            (
                "mass_kg = 82251.0",
                "mass_kg = 82251.0\ninternal_pressure_pa = -1.0",
                "internal_pressure_pa",
            ),
            (
                "mass_kg = 82251.0",
                "mass_kg = 82251.0\nthickness_elements = 0",
                "thickness_elements",
            ),
            (
                "mass_kg = 82251.0",
                "mass_kg = 82251.0\nscheme = \"central\"",
                "scheme",
            ),
            (
                "mass_kg = 82251.0",
                "mass_kg = 82251.0\nscheme = { hht_alpha = 0.5 }",
                "scheme.hht_alpha",
            ),
            (
                "mass_kg = 82251.0",
                "mass_kg = 82251.0\nscheme = { generalized_alpha_rho_inf = 2 }",
                "scheme.generalized_alpha_rho_inf",
            ),
            (
                "mass_kg = 82251.0",
                "mass_kg = 82251.0\nrayleigh_beta_s = -1.0",
                "rayleigh_beta_s",
            ),
            // keys of the other kind
            ("kind = \"fe\"", "kind = \"rigid\"", "thickness_m"),
        ] {
            let e = fe_error(from, to);
            assert!(
                e.starts_with(&format!("{key}{want}:")),
                "{from} -> {to}: {e}"
            );
        }
        // a disk's FE structure is a plate: the sphere's total mass is refused by name
        let disk = FE_SPHERE.replace("shape = \"sphere\"", "shape = \"disk\"\nthickness_m = 0.1");
        let e = resolve_str(&disk).unwrap_err().to_string();
        assert!(
            e.starts_with("body[0].structure.mass_kg:") && e.contains("mass_per_area_kg_m2"),
            "{e}"
        );
        // a meridian body cannot be an FE structure
        let meridian = FE_SPHERE.replace(
            "shape = \"sphere\"",
            "shape = \"meridian\"\npoints_m = [[0.0, 1.0], [1.0, 0.0], [0.0, -1.0]]",
        );
        let e = resolve_str(&meridian).unwrap_err().to_string();
        assert!(
            e.starts_with("body[0].structure.kind:") && e.contains("\"sphere\" or \"disk\""),
            "{e}"
        );
        // a rigid body still needs its mass
        let rigid = "[body.structure]\nkind = \"rigid\"\n";
        let text = format!(
            "{}{rigid}[time]\nend_s = 0.0365\n",
            &FE_SPHERE[..FE_SPHERE.find("[body.structure]").unwrap()]
        );
        let e = resolve_str(&text).unwrap_err().to_string();
        assert!(e.starts_with("body[0].structure.mass_kg: missing"), "{e}");
        // unknown keys stay errors, with their line
        match parse(&FE_SPHERE.replace(
            "poisson_ratio = 0.3",
            "poisson_ratio = 0.3\ncircumferential_elements = 60",
        )) {
            Err(CaseError::Syntax { message, .. }) => {
                assert!(message.contains("circumferential_elements"), "{message}")
            }
            other => panic!("{other:?}"),
        }
    }
}
