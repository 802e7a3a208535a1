//! The case file: a TOML document in SI units (`deny_unknown_fields` everywhere), validated and
//! resolved into a nondimensional [`Scene`] with its [`Scales`]. Pure: the text comes in as a
//! string; reading the file is `crate::io`'s job. Every key is documented in `cases/README.md`.

use crate::bem::{QuadratureOptions, Wall};
use crate::coupling::{Acceleration, CouplingOptions, InterfaceState, Scheme, WindowMotion};
use crate::mesh::point_segment_distance;
use crate::rayleigh_plesset::max_radius_from_energy;
use crate::scene::{
    Body, BodyGeometry, BodyMotion, BubbleSpec, Fixed, Numerics, PrescribedTranslation, Probe,
    ProbeLocation, Scene,
};
use crate::similitude;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    pub geometry: String,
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
    /// Only "rigid-plane": the plane z = 0 with the liquid above it (image method, no panels).
    pub kind: String,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BodyInput {
    pub name: String,
    /// "sphere", "disk" or "meridian".
    pub shape: String,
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
    /// "fixed" (default) or "prescribed".
    #[serde(default = "default_motion")]
    pub motion: String,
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
    /// "rigid": a rigid body translating along the axis (the only free DOF in axisymmetry).
    pub kind: String,
    pub mass_kg: f64,
}

/// Coupling of the fluid with the structures.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CouplingInput {
    /// "implicit" (default) or "explicit".
    pub scheme: String,
    /// Implicit: "iqn-ils" (default), "aitken" or "constant".
    pub acceleration: String,
    /// Relaxation factor of the first iteration (and of every one with "constant").
    pub relaxation: f64,
    /// IQN-ILS: windows whose columns are reused.
    pub reuse: usize,
    pub relative_tolerance: f64,
    pub absolute_tolerance: f64,
    pub max_iterations: u32,
    /// How long one exchange with a structure process may take before the structure counts as
    /// hung and the run stops, s.
    pub step_timeout_s: f64,
    /// Hand the structures the liquid's added-mass operator on their wetted surfaces, to take
    /// into their own implicit solve (for structures that declare the capability).
    pub added_mass: bool,
}

impl Default for CouplingInput {
    fn default() -> Self {
        CouplingInput {
            scheme: "implicit".into(),
            acceleration: "iqn-ils".into(),
            relaxation: 0.1,
            reuse: 0,
            relative_tolerance: 1e-6,
            absolute_tolerance: 1e-10,
            max_iterations: 50,
            step_timeout_s: 600.0,
            added_mass: false,
        }
    }
}

fn default_motion() -> String {
    "fixed".into()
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
}

/// What a charge resolves to.
#[derive(Clone, Debug, PartialEq, Serialize)]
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
    /// Wetted nodes (r, z), m, from the top axis point to the bottom one.
    pub nodes_m: Vec<[f64; 2]>,
    /// The body's reference centre on the axis, m.
    pub centre_z_m: f64,
    pub gravity_m_s2: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub enum StructureKind {
    Rigid { mass_kg: f64 },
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
    if case.geometry != "axisymmetric" {
        return Err(invalid(
            "geometry",
            format!(
                "only \"axisymmetric\" is available (got \"{}\")",
                case.geometry
            ),
        ));
    }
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
        Some(w) if w.kind == "rigid-plane" => Wall::PlaneZ0,
        Some(w) => {
            return Err(invalid(
                "wall.kind",
                format!("only \"rigid-plane\" is available (got \"{}\")", w.kind),
            ))
        }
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
        let geometry = match bi.shape.as_str() {
            "sphere" => {
                let (zc, a) = centre_and_radius(bi, &key)?;
                let n = bi.segments.unwrap_or(48);
                if n < 8 {
                    return Err(invalid(&key("segments"), "must be at least 8"));
                }
                BodyGeometry::sphere(zc / length, a / length, n)
            }
            "disk" => {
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
                BodyGeometry::disk(
                    (zc - 0.5 * h) / length,
                    a / length,
                    h / length,
                    n,
                    ne,
                    axis_spacing,
                )
            }
            "meridian" => {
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
            other => {
                return Err(invalid(
                    &key("shape"),
                    format!("unknown shape \"{other}\" (sphere, disk, meridian)"),
                ))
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
        let motion: Box<dyn BodyMotion> = match bi.motion.as_str() {
            "fixed" => {
                if bi.prescribed.is_some() {
                    return Err(invalid(
                        &key("prescribed"),
                        "only allowed with motion = \"prescribed\"",
                    ));
                }
                Box::new(Fixed)
            }
            "prescribed" => {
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
            "structure" => {
                let st = bi.structure.as_ref().ok_or_else(|| {
                    invalid(
                        &key("structure"),
                        "motion = \"structure\" needs a [body.structure] table",
                    )
                })?;
                let kind = match st.kind.as_str() {
                    "rigid" => StructureKind::Rigid {
                        mass_kg: positive(&key("structure.mass_kg"), st.mass_kg)?,
                    },
                    other => {
                        return Err(invalid(
                            &key("structure.kind"),
                            format!("unknown structure \"{other}\" (rigid)"),
                        ))
                    }
                };
                let centre_z_m = match bi.center_m.as_deref() {
                    Some(c) => on_axis(&key("center_m"), c)?,
                    None => 0.5 * (geometry.z[0] + geometry.z[geometry.len() - 1]) * length,
                };
                structures.push(StructureSpec {
                    body: i,
                    name: bi.name.clone(),
                    kind,
                    nodes_m: geometry
                        .r
                        .iter()
                        .zip(&geometry.z)
                        .map(|(r, z)| [r * length, z * length])
                        .collect(),
                    centre_z_m,
                    gravity_m_s2: g,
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
            other => {
                return Err(invalid(
                    &key("motion"),
                    format!("unknown motion \"{other}\" (fixed, prescribed, structure)"),
                ))
            }
        };
        if bi.structure.is_some() && bi.motion != "structure" {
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
    let coupling = coupling_options(&case.coupling)?;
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

fn coupling_options(c: &CouplingInput) -> Result<CouplingOptions, CaseError> {
    let omega = positive("coupling.relaxation", c.relaxation)?;
    if omega > 1.0 {
        return Err(invalid("coupling.relaxation", "must lie in (0, 1]"));
    }
    let scheme = match c.scheme.as_str() {
        "explicit" => Scheme::Explicit,
        "implicit" => Scheme::Implicit(match c.acceleration.as_str() {
            "iqn-ils" => Acceleration::IqnIls {
                initial_omega: omega,
                reuse: c.reuse,
            },
            "aitken" => Acceleration::Aitken {
                initial_omega: omega,
            },
            "constant" => Acceleration::Constant { omega },
            other => {
                return Err(invalid(
                    "coupling.acceleration",
                    format!("unknown \"{other}\" (iqn-ils, aitken, constant)"),
                ))
            }
        }),
        other => {
            return Err(invalid(
                "coupling.scheme",
                format!("unknown \"{other}\" (implicit, explicit)"),
            ))
        }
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
        added_mass: c.added_mass,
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
        // R0 = 0.1485 m, eps = 100, k = 1.25 gives R_max = 1.000 m (references, section 1)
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

    #[test]
    fn invalid_values_name_the_key() {
        let bad = MINIMAL.replace("initial_radius_m = 0.1485", "initial_radius_m = -0.1");
        let e = resolve_str(&bad).unwrap_err().to_string();
        assert!(e.starts_with("bubble.initial_radius_m"), "{e}");
        let wall = format!("{MINIMAL}\n[wall]\nkind = \"rigid-plane\"\n");
        let e = resolve_str(&wall).unwrap_err().to_string();
        assert!(e.contains("overlaps the wall"), "{e}");
    }
}
