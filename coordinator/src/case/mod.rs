//! The case file: a TOML document in SI units (`deny_unknown_fields` everywhere), validated and
//! resolved into the fluid's nondimensional [`Scene`](fluid_bem::scene::Scene) with its
//! [`Scales`] and the structures' specifications. Pure: the text comes in as a string; reading
//! the file is `crate::io`'s job. Every key is documented in `cases/README.md`. Only the
//! coordinator knows this schema: the fluid and the structures read inputs of their own
//! (`fluid_bem::input`, `struct_fe::config`).

mod participants;
mod resolve;
mod resolved;
#[cfg(test)]
mod tests;

pub use fluid_bem::scales::{ChargeResolution, Scales};
pub use participants::{fluid_input, structure_endpoint};
pub use resolve::{resolve, resolve_str};
pub use resolved::*;

use fluid_bem::scene::Numerics;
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

/// Segments along a sphere body's meridian when `segments` is not given.
pub const SPHERE_SEGMENTS: usize = 48;
/// Segments across each face of a disk body when `segments` is not given.
pub const DISK_SEGMENTS: usize = 40;

impl BodyInput {
    /// `segments`, or its shape's default ([`SPHERE_SEGMENTS`], [`DISK_SEGMENTS`]); `None` for
    /// a meridian body, which has its points instead.
    pub fn segments_or_default(&self) -> Option<usize> {
        match self.shape {
            BodyShape::Sphere => Some(self.segments.unwrap_or(SPHERE_SEGMENTS)),
            BodyShape::Disk => Some(self.segments.unwrap_or(DISK_SEGMENTS)),
            BodyShape::Meridian => None,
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

/// `[body.structure] scheme`, the structure's time integrator as the case file writes it:
/// `"average-acceleration"`, `{ hht_alpha = A }` or `{ generalized_alpha_rho_inf = R }` (the
/// parameter's range is checked when the case is resolved).
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq)]
pub enum FeSchemeInput {
    /// Newmark's trapezoidal rule (no numerical dissipation).
    #[default]
    #[serde(rename = "average-acceleration")]
    AverageAcceleration,
    /// Hilber-Hughes-Taylor with this alpha, in [-1/3, 0].
    #[serde(rename = "hht_alpha")]
    HhtAlpha(f64),
    /// Generalised-alpha with this spectral radius at infinite frequency, in [0, 1].
    #[serde(rename = "generalized_alpha_rho_inf")]
    GeneralizedAlphaRhoInf(f64),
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
    pub scheme: Option<FeSchemeInput>,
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

/// The defaults are the fluid's own (`fluid_bem::coupling::CouplingOptions::default`), written
/// once there.
impl Default for CouplingInput {
    fn default() -> Self {
        let o = fluid_bem::coupling::CouplingOptions::default();
        let (scheme, acceleration, relaxation, reuse) = scheme_keys(o.scheme);
        CouplingInput {
            scheme,
            acceleration,
            relaxation,
            reuse,
            relative_tolerance: o.relative_tolerance,
            absolute_tolerance: o.absolute_tolerance,
            max_iterations: o.max_iterations,
            non_convergence_retries: o.non_convergence_retries,
            step_timeout_s: 600.0,
            added_mass: o.added_mass,
            structure_tolerance_m: None,
        }
    }
}

/// The `[coupling]` keys `scheme`, `acceleration`, `relaxation` and `reuse` that give the
/// fluid's `scheme`; those the scheme does not use keep their defaults (IQN-ILS, relaxation 1,
/// no reuse).
fn scheme_keys(
    scheme: fluid_bem::coupling::Scheme,
) -> (CouplingSchemeKind, AccelerationKind, f64, usize) {
    use fluid_bem::coupling::{Acceleration, Scheme};
    match scheme {
        Scheme::Explicit => (
            CouplingSchemeKind::Explicit,
            AccelerationKind::IqnIls,
            1.0,
            0,
        ),
        Scheme::Implicit(Acceleration::IqnIls {
            initial_omega,
            reuse,
        }) => (
            CouplingSchemeKind::Implicit,
            AccelerationKind::IqnIls,
            initial_omega,
            reuse,
        ),
        Scheme::Implicit(Acceleration::Aitken { initial_omega }) => (
            CouplingSchemeKind::Implicit,
            AccelerationKind::Aitken,
            initial_omega,
            0,
        ),
        Scheme::Implicit(Acceleration::Constant { omega }) => (
            CouplingSchemeKind::Implicit,
            AccelerationKind::Constant,
            omega,
            0,
        ),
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
