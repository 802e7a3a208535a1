//! The case file: a TOML document in SI units (`deny_unknown_fields` everywhere), validated and
//! resolved into the fluid's nondimensional [`Scene`](fluid_bem::scene::Scene) with its
//! [`Scales`] and the structures' specifications. Pure: the text comes in as a string; reading
//! the file is `crate::io`'s job. Every key is documented in `cases/README.md`. Only the
//! coordinator knows this schema: the fluid and the structures read inputs of their own
//! (`fluid_bem::input`, `struct_fe::config`).

pub mod mach;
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
    /// A sphere on the axis (`center_m`, `radius_m`, `segments` along its meridian).
    Sphere,
    /// A disk on the axis (`center_m` at mid-thickness, `radius_m`, `thickness_m`, `segments`
    /// per face, `edge_segments`, `axis_spacing_m`).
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
    /// Held in place (the default).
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
    /// Incompatible modes (Wilson-Taylor): no shear locking in thin plates (the default).
    #[default]
    IncompatibleModes,
    /// Mean dilatation (B-bar), for nearly incompressible materials.
    BBar,
    /// Plain bilinear elements, full 2 x 2 integration.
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
    /// Interface quasi-Newton with inverse least-squares (the default).
    #[default]
    IqnIls,
    /// Aitken's dynamic relaxation.
    Aitken,
    /// Constant relaxation by `relaxation`.
    Constant,
}

/// A case file as written: every table and key of `cases/README.md`, SI.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    /// Names the run directory `results/<name>/`; no path separators.
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// How the liquid's boundary is discretised.
    pub geometry: GeometryKind,
    /// `[liquid]`.
    pub liquid: Liquid,
    /// `[bubble]`.
    pub bubble: BubbleInput,
    /// `[time]`.
    pub time: TimeInput,
    /// `[wall]`: none without it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall: Option<WallInput>,
    /// `[[body]]`, in order.
    #[serde(default, rename = "body", skip_serializing_if = "Vec::is_empty")]
    pub bodies: Vec<BodyInput>,
    /// `[[probe]]`, in order.
    #[serde(default, rename = "probe", skip_serializing_if = "Vec::is_empty")]
    pub probes: Vec<ProbeInput>,
    /// `[numerics]`.
    #[serde(default)]
    pub numerics: NumericsInput,
    /// `[coupling]`.
    #[serde(default)]
    pub coupling: CouplingInput,
    /// `[output]`.
    #[serde(default)]
    pub output: OutputInput,
}

/// `[liquid]`: the liquid at rest.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Liquid {
    /// rho, kg/m^3.
    pub density_kg_m3: f64,
    /// P_o, the ambient pressure at the initial bubble centre, Pa.
    pub ambient_pressure_pa: f64,
    /// P_v, Pa, acting inside the bubble; below P_o.
    pub vapour_pressure_pa: f64,
    /// g along -z, m/s^2; 0 for none.
    pub gravity_m_s2: f64,
    /// sigma, N/m.
    pub surface_tension_n_m: f64,
    /// c, m/s: the liquid's speed of sound, against which `check` and `run` measure the
    /// bubble's wall and jet speeds (the model is incompressible; a warning above Mach 0.1).
    /// Default [`WATER_SOUND_SPEED_M_S`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sound_speed_m_s: Option<f64>,
}

/// The speed of sound in water, m/s (1482 m/s in fresh water at 20 C, 1500 m/s in sea water:
/// the round 1480 m/s of the underwater-explosion literature, e.g. Cole, Underwater
/// Explosions, 1948, and the bubble-dynamics codes, e.g. Keller-Miksis' c): the default of
/// `[liquid] sound_speed_m_s`.
pub const WATER_SOUND_SPEED_M_S: f64 = 1480.0;

impl Liquid {
    /// `sound_speed_m_s`, or water's.
    pub fn sound_speed_or_default(&self) -> f64 {
        self.sound_speed_m_s.unwrap_or(WATER_SOUND_SPEED_M_S)
    }
}

/// `[bubble]`: its initial state, given (R0, P_g0) or from a charge.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BubbleInput {
    /// Initial centre on the axis, m: `[0, 0, z]` or `[0, z]`.
    pub center_m: Vec<f64>,
    /// R0, m (or a `charge`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_radius_m: Option<f64>,
    /// P_g0, Pa (or a `charge`); 0 for an empty cavity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_gas_pressure_pa: Option<f64>,
    /// k in P_g0 (V0 / V)^k, between 1 and 5/3.
    pub polytropic_index: f64,
    /// `[bubble.charge]`: R0 and P_g0 by similitude instead.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub charge: Option<ChargeInput>,
}

/// `[bubble.charge]`: an explosive charge whose bubble the similitude gives.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ChargeInput {
    /// `"TNT"` or `"CH-6"`.
    pub explosive: String,
    /// W, kg.
    pub mass_kg: f64,
    /// Depth of the charge, m.
    pub depth_m: f64,
}

/// `[time]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TimeInput {
    /// Simulated time at which the run stops, s.
    pub end_s: f64,
}

/// `[wall]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WallInput {
    /// The wall's kind.
    pub kind: WallKind,
}

/// `[[body]]`: a body in the liquid, its shape and its motion.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BodyInput {
    /// Unique; names the body's output columns and probes' `body`.
    pub name: String,
    /// The body's shape.
    pub shape: BodyShape,
    /// Centre on the axis ([x, y, z] with x = y = 0, or [r, z] with r = 0), m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_m: Option<Vec<f64>>,
    /// Sphere or disk: radius, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
    /// Disk: thickness, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness_m: Option<f64>,
    /// For shape = "meridian": [r, z] points, m, from the top axis point to the bottom one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points_m: Option<Vec<[f64; 2]>>,
    /// For shape = "meridian": indices of corner points.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub corners: Option<Vec<usize>>,
    /// Sphere: segments of the meridian; disk: segments of each face.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segments: Option<usize>,
    /// Disk: node spacing at the axis, m (geometric growth towards the rim when finer than
    /// uniform spacing).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis_spacing_m: Option<f64>,
    /// Disk: segments across the rim.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub edge_segments: Option<usize>,
    /// Fixed by default.
    #[serde(default)]
    pub motion: MotionKind,
    /// For motion = "prescribed": its axial velocities.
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
    /// Rigid: the body's mass, kg. FE sphere: the shell's total mass, kg (or `density_kg_m3`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// FE sphere: wall thickness, m (the outer radius is the body's radius). FE disk wetted on
    /// one face: the plate's thickness, m, if thinner than the disk (default: the disk's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness_m: Option<f64>,
    /// FE: Young's modulus E, Pa.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub youngs_modulus_pa: Option<f64>,
    /// FE: Poisson's ratio nu, in (-1, 0.5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    /// FE: the material's density, kg/m^3 (or `mass_kg`, `mass_per_area_kg_m2`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density_kg_m3: Option<f64>,
    /// FE: pressure inside the sphere, or on a plate's dry face, Pa (default: the liquid's
    /// ambient pressure at the sphere's centre, at the dry face's height).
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
    /// FE: the mass term alpha of Rayleigh damping `C = alpha M + beta K`, 1/s (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rayleigh_alpha_per_s: Option<f64>,
    /// FE: the stiffness term beta of Rayleigh damping, s (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rayleigh_beta_s: Option<f64>,
    /// FE disk: radius of the flexible (elastic) centre, m, clamped at its edge; the disk beyond
    /// it is rigid and fixed (default: the disk's radius, the whole disk flexible).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flexible_radius_m: Option<f64>,
    /// FE disk: face segments (and radial elements) across the flexible centre, uniform; the
    /// rest of the body's `segments` grow geometrically from that spacing out to the rim.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flexible_segments: Option<usize>,
    /// FE disk: the plate's mass per unit area, kg/m^2 (or `density_kg_m3`).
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
    /// Implicit (iterated) by default.
    pub scheme: CouplingSchemeKind,
    /// Implicit: IQN-ILS by default.
    pub acceleration: AccelerationKind,
    /// Relaxation factor of the first iteration (and of every one with "constant").
    pub relaxation: f64,
    /// IQN-ILS: windows whose columns are reused.
    pub reuse: usize,
    /// A window converges when the change of the structure's end state (nondimensional) is
    /// below `relative_tolerance * |state| + absolute_tolerance`.
    pub relative_tolerance: f64,
    /// See `relative_tolerance`.
    pub absolute_tolerance: f64,
    /// Iterations of a window before it counts as not converged.
    pub max_iterations: u32,
    /// Times a window that does not converge is tried again with half the step.
    pub non_convergence_retries: u32,
    /// How long one exchange with a structure process may take before the structure counts as
    /// hung and the run stops, s.
    pub step_timeout_s: f64,
    /// How long a structure process that has not stopped by itself at the end of a run (a
    /// hung one, one the fluid could not shut down) is given after SIGTERM before SIGKILL, s.
    pub stop_grace_s: f64,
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
            stop_grace_s: crate::io::processes::DEFAULT_STOP_GRACE_S,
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

/// `[body.prescribed]`: an axial velocity, piecewise linear in time, zero before the first
/// time and held after the last.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PrescribedInput {
    /// Times, s, non-negative and increasing.
    pub times_s: Vec<f64>,
    /// Axial velocity at those times, m/s (piecewise linear in between).
    pub velocities_m_s: Vec<f64>,
}

/// `[[probe]]`: a pressure probe.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ProbeInput {
    /// Letters, digits, `-` and `_`: it names the `p_<name>_pa` column of `history.csv`.
    pub name: String,
    /// A point ([x, y, z] or [r, z]), m; with `body` the nearest node of that body's surface.
    pub at_m: Vec<f64>,
    /// The body whose node it is; a point of the liquid without it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<String>,
}

/// `[numerics]`: the fluid's discretisation and step control, nondimensional (lengths in
/// R_max, times in T = R_max sqrt(rho / P_o)).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct NumericsInput {
    /// Segments of the bubble's meridian (8 to 400).
    pub bubble_segments: usize,
    /// Local error tolerance of the Dormand-Prince 5(4) step (relative to 1 + |value|).
    pub tolerance: f64,
    /// Largest change of the potential at any node in one step, R_max^2 / T.
    pub dphi_max: f64,
    /// Largest step, T.
    pub dt_max: f64,
    /// Gauss points per regular segment.
    pub quadrature_points: usize,
    /// Gauss points per rule on the two segments next to a collocation node.
    pub singular_quadrature_points: usize,
    /// A segment nearer to the field point than this times its length is bisected.
    pub near_ratio: f64,
    /// The bubble's nodes are redistributed when its segment lengths (density-weighted)
    /// differ by more than this factor.
    pub redistribute_ratio: f64,
    /// c in the node density sqrt(1 + (c kappa L / pi)^2) along the meridian; 0 for equal arc
    /// length.
    pub curvature_refinement: f64,
    /// Cap on the curvature-refined node density, relative to equal arc length (none: no cap).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_node_density: Option<f64>,
    /// 5-point smoothing every this many steps (0: never).
    pub smoothing_interval: usize,
    /// Jet impact when the axial gap between the poles falls below this, R_max.
    pub jet_gap: f64,
    /// A run that needs more steps stops with an error.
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

/// `[output]`: the ParaView surfaces of a run.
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
    /// Not TOML, or a key or value the schema does not know (0, 0 when TOML gives no place).
    #[error("line {line}, column {column}: {message}")]
    Syntax {
        /// From 1.
        line: usize,
        /// From 1, in characters.
        column: usize,
        /// TOML's message, on one line.
        message: String,
    },
    /// A value the schema knows but the case cannot use.
    #[error("{key}: {message}")]
    Invalid {
        /// The key, as `table.key` (`body[0].structure.mass_kg`).
        key: String,
        /// What is wrong with its value.
        message: String,
    },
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
        let message = e.message().replace('\n', " ");
        // the key whose value is wrong (a number where an integer belongs, ...), named as the
        // schema's own errors name theirs
        let key = e.span().and_then(|s| key_at(text, s.start));
        CaseError::Syntax {
            line,
            column,
            message: match key {
                Some(k) if !message.contains(&format!("`{k}`")) => format!("{k}: {message}"),
                _ => message,
            },
        }
    })
}

/// The dotted key (`numerics.bubble_segments`, `body[1].structure.mass_kg`) of the value at
/// byte `offset` of a TOML document: the last table header before it (arrays of tables
/// numbered from 0) and the keys of its line up to it (inline tables nest). None where the
/// offset is not in a `key = value` (a header, a syntax error before any key).
fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let before = text.get(..offset)?;
    let mut table: Vec<String> = Vec::new();
    let mut arrays: std::collections::HashMap<String, usize> = Default::default();
    // the line holding the key: the last one before the offset that starts with `key =`
    let mut key_line = None;
    let mut line_start = 0;
    for line in before.split_inclusive('\n') {
        let t = line.trim_start();
        if let Some(h) = t.strip_prefix("[[") {
            let name = h.split("]]").next().unwrap_or("").trim().to_string();
            let n = arrays
                .entry(name.clone())
                .and_modify(|n| *n += 1)
                .or_insert(0);
            table = vec![format!("{name}[{n}]")];
            key_line = None;
        } else if let Some(h) = t.strip_prefix('[') {
            // `[body.structure]`: within the current element of the array of tables `body`
            let parts: Vec<&str> = h.split(']').next().unwrap_or("").split('.').collect();
            let parts: Vec<String> = parts.iter().map(|p| p.trim().to_string()).collect();
            let array = (1..=parts.len()).rev().find_map(|n| {
                let name = parts[..n].join(".");
                arrays.get(&name).map(|i| (n, format!("{name}[{i}]")))
            });
            table = match array {
                Some((n, numbered)) => std::iter::once(numbered)
                    .chain(parts[n..].iter().cloned())
                    .collect(),
                None => parts,
            };
            key_line = None;
        } else if t
            .split('=')
            .next()
            .is_some_and(|k| t.contains('=') && is_bare_key(k.trim()))
        {
            key_line = Some(line_start + (line.len() - t.len()));
        }
        line_start += line.len();
    }
    // an offset at the start of a line's text is a key itself (an unknown one): TOML names it
    if before
        .rsplit('\n')
        .next()
        .is_some_and(|l| l.trim().is_empty())
    {
        return None;
    }
    let start = key_line?;
    // the keys from the key's start to the offset, nested by inline tables
    let mut keys: Vec<(usize, String)> = Vec::new();
    let (mut depth, mut word, mut in_string) = (0usize, String::new(), None::<char>);
    for c in text.get(start..offset)?.chars() {
        match (in_string, c) {
            (Some(q), c) if c == q => in_string = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => in_string = Some(c),
            (None, '{') => {
                depth += 1;
                word.clear();
            }
            (None, '}') => {
                depth = depth.saturating_sub(1);
                keys.retain(|(d, _)| *d <= depth);
            }
            (None, '=') => {
                let k = word.trim().to_string();
                if is_bare_key(&k) {
                    keys.retain(|(d, _)| *d < depth);
                    keys.push((depth, k));
                }
                word.clear();
            }
            (None, ',' | '[' | ']') => word.clear(),
            (None, c) => word.push(c),
        }
    }
    if keys.is_empty() {
        return None;
    }
    Some(
        table
            .into_iter()
            .chain(keys.into_iter().map(|(_, k)| k))
            .collect::<Vec<_>>()
            .join("."),
    )
}

/// A TOML bare key (or a dotted one): letters, digits, `_`, `-`, `.`.
fn is_bare_key(k: &str) -> bool {
    !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
}
