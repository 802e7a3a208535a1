//! The nondimensional problem: bubble, liquid, wall, bodies, probes and numerical settings.
//! Lengths are in R_max, pressures in P_o (ambient at the initial bubble centre), time in
//! R_max sqrt(rho / P_o). The coordinator resolves the user's case file into a `Scene`.

use crate::bem::{QuadratureOptions, Wall};
use crate::triangulated::mesh::TriangleMesh;

/// The bubble's physics (all nondimensional).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BubbleSpec {
    /// Initial radius R0, R_max.
    pub initial_radius: f64,
    /// Initial centre on the axis.
    pub center_z: f64,
    /// P_g0 / P_o.
    pub strength: f64,
    /// Polytropic index k of the gas (p_g V^k constant).
    pub polytropic_index: f64,
    /// P_v / P_o.
    pub vapour_pressure: f64,
    /// sigma / (P_o R_max).
    pub surface_tension: f64,
    /// Number of segments of the meridian.
    pub segments: usize,
    /// Initial potential on the surface (0: at rest).
    pub initial_potential: f64,
}

/// Meridian of a body, from its top axis point to its bottom axis point (liquid outside).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyGeometry {
    /// Radial coordinates of the nodes, R_max.
    pub r: Vec<f64>,
    /// Axial coordinates of the nodes, R_max.
    pub z: Vec<f64>,
    /// Indices of corner nodes (plate edges).
    pub corners: Vec<usize>,
}

impl BodyGeometry {
    /// Sphere of radius `a` centred at `zc` on the axis, nodes equally spaced in polar angle.
    pub fn sphere(zc: f64, a: f64, segments: usize) -> Self {
        let n = segments;
        let th: Vec<f64> = (0..=n)
            .map(|i| std::f64::consts::PI * i as f64 / n as f64)
            .collect();
        BodyGeometry {
            r: th
                .iter()
                .enumerate()
                .map(|(i, t)| if i == 0 || i == n { 0.0 } else { a * t.sin() })
                .collect(),
            z: th.iter().map(|t| zc + a * t.cos()).collect(),
            corners: vec![],
        }
    }

    /// Disk of radius `a` and thickness `h` whose bottom face is at `z_bottom`, with
    /// `face_segments` per face and `edge_segments` on the rim. Face nodes follow
    /// [`face_radii`]: geometric growth from `axis_spacing` at the axis when that is finer than
    /// uniform, otherwise a blend of uniform and cosine spacing (dense at the axis and the rim).
    pub fn disk(
        z_bottom: f64,
        a: f64,
        h: f64,
        face_segments: usize,
        edge_segments: usize,
        axis_spacing: Option<f64>,
    ) -> Self {
        let f = face_radii(a, face_segments, axis_spacing);
        Self::disk_with_radii(z_bottom, h, &f, edge_segments)
    }

    /// Disk of thickness `h` whose bottom face is at `z_bottom`, with face nodes at `radii`
    /// (increasing from 0 to the rim) and `edge_segments` on the rim.
    pub fn disk_with_radii(z_bottom: f64, h: f64, radii: &[f64], edge_segments: usize) -> Self {
        let a = *radii.last().expect("a disk face has nodes");
        let face_segments = radii.len() - 1;
        let mut r = Vec::new();
        let mut z = Vec::new();
        let f = radii;
        for v in f {
            r.push(*v);
            z.push(z_bottom + h);
        }
        for i in 1..edge_segments {
            r.push(a);
            z.push(z_bottom + h - h * i as f64 / edge_segments as f64);
        }
        for v in f.iter().rev() {
            r.push(*v);
            z.push(z_bottom);
        }
        let c1 = face_segments;
        let c2 = face_segments + edge_segments;
        BodyGeometry {
            r,
            z,
            corners: vec![c1, c2],
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.r.len()
    }

    /// True if the meridian has no nodes.
    pub fn is_empty(&self) -> bool {
        self.r.is_empty()
    }

    /// Volume enclosed by the polygonal meridian revolved about the axis (Pappus per segment).
    pub fn polygon_volume(&self) -> f64 {
        let mut v = 0.0;
        for i in 0..self.len() - 1 {
            let (r1, z1, r2, z2) = (self.r[i], self.z[i], self.r[i + 1], self.z[i + 1]);
            // -pi * int r^2 dz along the path (top to bottom)
            v -= std::f64::consts::PI * (z2 - z1) * (r1 * r1 + r1 * r2 + r2 * r2) / 3.0;
        }
        v
    }
}

/// Radii of the nodes of a disk face with a plate in its centre: `n_inner` uniform segments
/// out to `r_inner`, then `n_outer` segments growing geometrically from that spacing out to
/// the rim `a` (the growth ratio by bisection; below 1 if uniform spacing would overshoot).
pub fn plate_face_radii(r_inner: f64, n_inner: usize, a: f64, n_outer: usize) -> Vec<f64> {
    let h0 = r_inner / n_inner as f64;
    let mut out: Vec<f64> = (0..=n_inner).map(|i| h0 * i as f64).collect();
    out[n_inner] = r_inner;
    if n_outer == 0 {
        return out;
    }
    let span = a - r_inner;
    let total = |q: f64| {
        if (q - 1.0).abs() < 1e-12 {
            h0 * n_outer as f64
        } else {
            h0 * (q.powi(n_outer as i32) - 1.0) / (q - 1.0)
        }
    };
    let (mut lo, mut hi) = (1e-3_f64, 1e3_f64);
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if total(mid) < span {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let q = (lo * hi).sqrt();
    let mut spacing = h0;
    let mut x = r_inner;
    for _ in 0..n_outer {
        x += spacing;
        out.push(x);
        spacing *= q;
    }
    // the rim exactly, the small bisection remainder spread over the outer part
    let scale = span / (x - r_inner);
    for v in &mut out[n_inner + 1..] {
        *v = r_inner + (*v - r_inner) * scale;
    }
    out
}

/// Radii of the nodes of a disk face, from the axis (0) to the rim (`a`), `n` segments.
pub fn face_radii(a: f64, n: usize, axis_spacing: Option<f64>) -> Vec<f64> {
    match axis_spacing {
        Some(h0) if h0 * n as f64 <= 0.999 * a => {
            // growth ratio q with h0 (q^n - 1) / (q - 1) = a, by bisection
            let total = |q: f64| h0 * (q.powi(n as i32) - 1.0) / (q - 1.0);
            let (mut lo, mut hi) = (1.0 + 1e-12, 2.0);
            while total(hi) < a {
                hi *= 2.0;
            }
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if total(mid) < a {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let q = 0.5 * (lo + hi);
            let mut out = vec![0.0];
            let mut spacing = h0;
            for _ in 0..n {
                let next = out.last().unwrap() + spacing;
                out.push(next);
                spacing *= q;
            }
            let scale = a / out[n];
            out.iter().map(|v| v * scale).collect()
        }
        _ => {
            let axis_fraction = 0.3;
            (0..=n)
                .map(|i| {
                    let s = i as f64 / n as f64;
                    let fine = 0.5 * (1.0 - (std::f64::consts::PI * s).cos());
                    (axis_fraction * s + (1.0 - axis_fraction) * fine) * a
                })
                .collect()
        }
    }
}

/// A body's surface at rest: a meridian for the axisymmetric method, a closed triangulated
/// surface (triangles counter-clockwise seen from the liquid) for the three-dimensional one.
#[derive(Clone, Debug, PartialEq)]
pub enum BodyShape {
    /// The meridian of an axisymmetric body.
    Meridian(BodyGeometry),
    /// A triangulated surface, R_max.
    Surface(TriangleMesh),
}

impl From<BodyGeometry> for BodyShape {
    fn from(g: BodyGeometry) -> Self {
        BodyShape::Meridian(g)
    }
}

impl BodyShape {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        match self {
            BodyShape::Meridian(g) => g.len(),
            BodyShape::Surface(m) => m.len(),
        }
    }

    /// True without nodes.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Coordinates per node: 2 on a meridian (r, z), 3 on a surface (x, y, z).
    pub fn dimension(&self) -> usize {
        match self {
            BodyShape::Meridian(_) => 2,
            BodyShape::Surface(_) => 3,
        }
    }

    /// The nodes' coordinates, `dimension()` per node, node after node.
    pub fn coordinates(&self) -> Vec<f64> {
        match self {
            BodyShape::Meridian(g) => g.r.iter().zip(&g.z).flat_map(|(r, z)| [*r, *z]).collect(),
            BodyShape::Surface(m) => m.nodes.iter().flatten().copied().collect(),
        }
    }

    /// Height (z) of node `j`.
    pub fn height(&self, j: usize) -> f64 {
        match self {
            BodyShape::Meridian(g) => g.z[j],
            BodyShape::Surface(m) => m.nodes[j][2],
        }
    }

    /// The meridian of an axisymmetric body.
    ///
    /// # Panics
    /// On a triangulated surface: the axisymmetric method and the case resolution, which ask
    /// for it, refuse or never build such bodies.
    pub fn meridian(&self) -> &BodyGeometry {
        match self {
            BodyShape::Meridian(g) => g,
            BodyShape::Surface(_) => panic!("an axisymmetric meridian was expected, not a surface"),
        }
    }
}

/// Positions, velocities and accelerations of a body's wetted-surface nodes, `dimension`
/// components per node, node after node: (r, z) on a meridian, (x, y, z) on a surface.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SurfaceKinematics {
    /// Components per node (2 or 3).
    pub dimension: usize,
    /// Node positions, R_max.
    pub position: Vec<f64>,
    /// Node velocities, sqrt(P_o / rho).
    pub velocity: Vec<f64>,
    /// Node accelerations, P_o / (rho R_max).
    pub acceleration: Vec<f64>,
}

impl SurfaceKinematics {
    /// The surface at rest in its reference position.
    pub fn at_rest(shape: &BodyShape) -> Self {
        let position = shape.coordinates();
        let zero = vec![0.0; position.len()];
        SurfaceKinematics {
            dimension: shape.dimension(),
            position,
            velocity: zero.clone(),
            acceleration: zero,
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.position.len() / self.dimension.max(1)
    }

    /// True without nodes.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Node `j`'s position.
    pub fn point(&self, j: usize) -> &[f64] {
        &self.position[j * self.dimension..(j + 1) * self.dimension]
    }

    /// Node `j`'s velocity.
    pub fn velocity_of(&self, j: usize) -> &[f64] {
        &self.velocity[j * self.dimension..(j + 1) * self.dimension]
    }

    /// Node `j`'s acceleration.
    pub fn acceleration_of(&self, j: usize) -> &[f64] {
        &self.acceleration[j * self.dimension..(j + 1) * self.dimension]
    }

    /// Component `c` of every node's position (on a meridian 0 is r, 1 is z).
    pub fn component(&self, c: usize) -> Vec<f64> {
        self.position
            .iter()
            .skip(c)
            .step_by(self.dimension)
            .copied()
            .collect()
    }
}

/// What moves a body's wetted surface. The fluid process asks for the surface state at any
/// time inside a step; a fixed body, a prescribed motion and the structure process behind
/// the coupling protocol all answer through this trait, on meridians and surfaces alike.
pub trait BodyMotion: Send + Sync + std::fmt::Debug {
    /// The surface's nodes at time `t` (R_max sqrt(rho / P_o)), from the body's reference
    /// shape.
    fn kinematics(&self, t: f64, reference: &BodyShape) -> SurfaceKinematics;
    /// True if the surface never moves (its operators can be cached).
    fn is_fixed(&self) -> bool {
        false
    }
    /// This motion as data, for a fluid input file (`None`: a motion written in code only).
    fn describe(&self) -> Option<crate::input::MotionInput> {
        None
    }
}

/// A body held fixed.
#[derive(Clone, Debug, Default)]
pub struct Fixed;

impl BodyMotion for Fixed {
    fn kinematics(&self, _t: f64, g: &BodyShape) -> SurfaceKinematics {
        SurfaceKinematics::at_rest(g)
    }
    fn is_fixed(&self) -> bool {
        true
    }
    fn describe(&self) -> Option<crate::input::MotionInput> {
        Some(crate::input::MotionInput::Fixed)
    }
}

/// Rigid translation along the axis (z) with a piecewise-linear velocity history
/// `(times[i], velocities[i])` (zero before the first time, held after the last).
#[derive(Clone, Debug)]
pub struct PrescribedTranslation {
    /// Sample times, increasing, R_max sqrt(rho / P_o).
    pub times: Vec<f64>,
    /// Axial velocity at each sample time, sqrt(P_o / rho).
    pub velocities: Vec<f64>,
}

impl PrescribedTranslation {
    /// (displacement, velocity, acceleration) at t.
    pub fn state(&self, t: f64) -> (f64, f64, f64) {
        let (ts, vs) = (&self.times, &self.velocities);
        if ts.is_empty() || t <= ts[0] {
            return (0.0, 0.0, 0.0);
        }
        let mut disp = 0.0;
        for i in 0..ts.len() {
            if i + 1 == ts.len() || t <= ts[i + 1] {
                if i + 1 == ts.len() {
                    // before ts[0] the body is at rest; the first sample's velocity jumps in
                    return (disp + vs[i] * (t - ts[i]), vs[i], 0.0);
                }
                let a = (vs[i + 1] - vs[i]) / (ts[i + 1] - ts[i]);
                let dt = t - ts[i];
                return (disp + vs[i] * dt + 0.5 * a * dt * dt, vs[i] + a * dt, a);
            }
            disp += 0.5 * (vs[i] + vs[i + 1]) * (ts[i + 1] - ts[i]);
        }
        unreachable!()
    }
}

impl BodyMotion for PrescribedTranslation {
    fn kinematics(&self, t: f64, g: &BodyShape) -> SurfaceKinematics {
        let (d, v, a) = self.state(t);
        let mut k = SurfaceKinematics::at_rest(g);
        let dim = k.dimension;
        for j in 0..k.len() {
            let z = j * dim + dim - 1;
            k.position[z] += d;
            k.velocity[z] = v;
            k.acceleration[z] = a;
        }
        k
    }
    fn describe(&self) -> Option<crate::input::MotionInput> {
        Some(crate::input::MotionInput::Prescribed {
            times: self.times.clone(),
            velocities: self.velocities.clone(),
        })
    }
}

/// A body in the scene.
#[derive(Debug)]
pub struct Body {
    /// Name for outputs and messages.
    pub name: String,
    /// The body at t = 0.
    pub geometry: BodyShape,
    /// What moves it.
    pub motion: Box<dyn BodyMotion>,
}

/// Where a pressure probe reads.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProbeLocation {
    /// A node of a body's wetted surface.
    BodyNode {
        /// Index of the body in the scene.
        body: usize,
        /// Index of the node on the body's meridian.
        node: usize,
    },
    /// A point of the liquid (or of the infinite wall).
    Liquid {
        /// Radial coordinate, R_max.
        r: f64,
        /// Axial coordinate, R_max.
        z: f64,
    },
}

/// A pressure probe: a named point where the liquid's pressure is recorded every step.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Probe {
    /// Name for outputs (`p_<name>_pa` in history.csv).
    pub name: String,
    /// Where it reads.
    pub location: ProbeLocation,
}

/// Numerical settings.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    /// Quadrature of the boundary integrals.
    pub quadrature: QuadratureOptions,
    /// Local error tolerance of the Dormand-Prince 5(4) step on positions and potential.
    pub tolerance: f64,
    /// Largest change of potential allowed in a step at any node.
    pub dphi_max: f64,
    /// Longest step, R_max sqrt(rho / P_o).
    pub dt_max: f64,
    /// First step, R_max sqrt(rho / P_o).
    pub dt_initial: f64,
    /// Redistribute the bubble nodes at equal arc length when the longest segment exceeds this
    /// ratio times the shortest.
    pub redistribute_ratio: f64,
    /// Strength c of the curvature refinement of the node distribution (0: equal arc length).
    pub curvature_refinement: f64,
    /// Largest node density the curvature refinement may ask for, relative to equal arc
    /// length (infinity: no cap). A cap keeps a thin, fast jet's tip from crowding nodes
    /// until the tip goes unstable.
    pub max_node_density: f64,
    /// Apply 5-point smoothing (Longuet-Higgins & Cokelet) every this many steps (0: never).
    pub smoothing_interval: usize,
    /// Jet impact is declared when the axial gap between the poles falls below this.
    pub jet_gap: f64,
    /// Accepted steps after which the run stops with an error.
    pub max_steps: usize,
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            quadrature: QuadratureOptions::default(),
            tolerance: 1e-7,
            dphi_max: 0.1,
            dt_max: 0.02,
            dt_initial: 1e-6,
            redistribute_ratio: 2.0,
            curvature_refinement: 0.5,
            max_node_density: f64::INFINITY,
            smoothing_interval: 0,
            jet_gap: 0.02,
            max_steps: 200_000,
        }
    }
}

/// The whole nondimensional problem.
#[derive(Debug)]
pub struct Scene {
    /// The bubble.
    pub bubble: BubbleSpec,
    /// Buoyancy parameter squared, rho g R_max / P_o (0: no gravity).
    pub gravity: f64,
    /// Whether a rigid wall bounds the liquid at z = 0.
    pub wall: Wall,
    /// The bodies, in node order after the bubble.
    pub bodies: Vec<Body>,
    /// The pressure probes.
    pub probes: Vec<Probe>,
    /// Numerical settings.
    pub numerics: Numerics,
    /// Time at which the run ends (unless an event ends it first), R_max sqrt(rho / P_o).
    pub end_time: f64,
}

impl Scene {
    /// `bubble` alone in an unbounded liquid without gravity (no wall, bodies or probes),
    /// integrated at the local `tolerance` to `end_time`, the other numerics the defaults.
    pub fn free_field(bubble: BubbleSpec, tolerance: f64, end_time: f64) -> Self {
        Scene {
            bubble,
            gravity: 0.0,
            wall: crate::bem::Wall::None,
            bodies: Vec::new(),
            probes: Vec::new(),
            numerics: Numerics {
                tolerance,
                ..Numerics::default()
            },
            end_time,
        }
    }

    /// The undisturbed liquid's (hydrostatic) pressure at height `z`, units of P_o:
    /// `1 - gravity (z - z_bubble)` (P_o at the initial bubble centre); the liquid's pressure
    /// is this less `phi_t + |grad phi|^2 / 2`.
    #[inline]
    pub fn hydrostatic_pressure(&self, z: f64) -> f64 {
        1.0 - self.gravity * (z - self.bubble.center_z)
    }

    /// The hydrostatic pressure at probe `i`'s initial position, units of P_o. A probe's
    /// overpressure is its pressure less this.
    pub fn probe_hydrostatic_pressure(&self, i: usize) -> f64 {
        let z = match self.probes[i].location {
            ProbeLocation::BodyNode { body, node } => self.bodies[body].geometry.height(node),
            ProbeLocation::Liquid { z, .. } => z,
        };
        self.hydrostatic_pressure(z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    proptest! {
        /// Plate radii: uniform across the plate, the plate's edge and the rim exact, increasing,
        /// the first outer spacing the plate's, the outer spacings a geometric series.
        #[test]
        fn plate_face_radii_are_uniform_inside_and_geometric_outside(
            r_inner in 0.1f64..10.0,
            n_inner in 2usize..40,
            ratio in 1.0f64..100.0,
            n_outer in 0usize..40,
        ) {
            // the outer part longer than one plate spacing (a growth ratio above 0 exists),
            // up to 100 times the uniform length
            let h0 = r_inner / n_inner as f64;
            let a = if n_outer == 0 { r_inner } else { r_inner + h0 * (1.01 + ratio * n_outer as f64) };
            let r = plate_face_radii(r_inner, n_inner, a, n_outer);
            prop_assert_eq!(r.len(), n_inner + n_outer + 1);
            for (i, v) in r[..=n_inner].iter().enumerate() {
                prop_assert!((v - r_inner * i as f64 / n_inner as f64).abs() <= 1e-12 * r_inner);
            }
            prop_assert_eq!(r[n_inner], r_inner);
            prop_assert!((r[r.len() - 1] - a).abs() <= 1e-12 * a);
            prop_assert!(r.windows(2).all(|w| w[1] > w[0]));
            if n_outer >= 2 {
                let h: Vec<f64> = r[n_inner..].windows(2).map(|w| w[1] - w[0]).collect();
                let q = h[1] / h[0];
                for w in h.windows(2) {
                    prop_assert!((w[1] / w[0] - q).abs() <= 1e-9 * q);
                }
                prop_assert!((h[0] / (r_inner / n_inner as f64) - 1.0).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn disk_with_radii_runs_top_face_out_rim_down_bottom_face_in() {
        let g = BodyGeometry::disk_with_radii(1.0, 0.5, &[0.0, 1.0, 3.0], 2);
        assert_eq!(g.r, [0.0, 1.0, 3.0, 3.0, 3.0, 1.0, 0.0]);
        assert_eq!(g.z, [1.5, 1.5, 1.5, 1.25, 1.0, 1.0, 1.0]);
        assert_eq!(g.corners, [2, 4]);
        assert_relative_eq!(
            g.polygon_volume(),
            std::f64::consts::PI * 9.0 * 0.5,
            max_relative = 1e-12
        );
    }
}
