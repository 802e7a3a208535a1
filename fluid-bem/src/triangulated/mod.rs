//! The three-dimensional boundary-element method on triangulated surfaces, as a
//! [`Discretisation`] of the shared bubble core: flat three-node triangles with the potential
//! and normal velocity linear on each and collocated at the nodes ([`operators`]), normals,
//! curvatures and surface gradients from local quadratic fits ([`fit`]), the generated bubble
//! ([`mesh`]), and symmetry planes and the wall by images ([`symmetry`]).
//!
//! State vector: the nodes' x, y and z (three blocks of `n`), then the potential (`n`).
//!
//! Bodies are closed triangulated surfaces ([`BodyShape::Surface`]) with the normal velocity
//! given (fixed, prescribed or structure-driven); their pressures, forces and added mass come
//! from the phi_t solve with the factorised operator ([`bodies`]). Liquid probes are not yet
//! modelled in 3D.

pub mod bodies;
pub mod fit;
pub mod mesh;
pub mod operators;
pub mod symmetry;

use crate::bem::Wall;
use crate::dynamics::{
    Discretisation, Event, Pole, Pressures, SimError, Snapshot, SurfaceIntegrals, SurfaceMotion,
};
use crate::scene::{BodyShape, Scene, SurfaceKinematics};
use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::Mat;
use fit::{fit_node, LocalFit};
use mesh::{dot, norm, sub, Facet, TriangleMesh, Vec3};
use operators::Patch;
pub use operators::TriangleQuadrature;
use std::f64::consts::PI;
use std::ops::Range;
use symmetry::{images, Axis, Image, Mirror};

/// How the bubble is triangulated.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TriangulatedOptions {
    /// Each face of the octahedron is split into `level^2` triangles (`4 level^2 + 2` nodes
    /// on the whole sphere).
    pub level: usize,
    /// Symmetry planes through the bubble's centre (`x`, `y`: vertical planes through the
    /// axis; `z`: the horizontal plane through the centre, only without gravity and wall).
    pub symmetry: Vec<Axis>,
    /// Triangle quadrature.
    #[serde(default)]
    pub quadrature: TriangleQuadrature,
    /// The fit about a node takes the nodes within this many times its longest edge.
    #[serde(default = "default_fit_radius")]
    pub fit_radius: f64,
    /// Curved (quadratic) triangles from the nodes' fitted normals, or flat ones.
    #[serde(default = "default_curved")]
    pub curved: bool,
}

fn default_curved() -> bool {
    true
}

fn default_fit_radius() -> f64 {
    2.0
}

/// Why a scene cannot be run on the triangulated surface.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum NotTriangulable {
    /// Liquid probes (not yet in 3D).
    #[error("the 3D boundary-element method does not model liquid probes yet")]
    Probes,
    /// A body given as a meridian.
    #[error("body '{0}' is an axisymmetric meridian: the 3D method takes triangulated surfaces")]
    MeridianBody(String),
    /// A body whose open edges do not lie on the symmetry planes.
    #[error("body '{0}': {1}")]
    BodyMesh(String, String),
    /// The horizontal symmetry plane with bodies.
    #[error("the horizontal symmetry plane z = z_c is not modelled with bodies")]
    HorizontalSymmetryWithBodies,
    /// A symmetry plane the scene does not have.
    #[error("the horizontal symmetry plane z = z_c needs a scene without gravity and wall")]
    NoHorizontalSymmetry,
    /// The same plane twice.
    #[error("a symmetry plane is named twice")]
    RepeatedPlane,
    /// A mesh too coarse to fit.
    #[error("level {0} is too coarse: at least 2 is needed for the local fits")]
    TooCoarse(usize),
}

/// The local fits and the patches of a surface at one state.
type SurfaceGeometry = (Vec<LocalFit>, Vec<Patch>);

/// The liquid's boundary triangulated: the bubble (nodes `0..n`, the integrator's) and the
/// bodies (their nodes after the bubble's, in scene order), with the symmetry planes and the
/// wall.
#[derive(Clone, Debug)]
pub struct Triangulated {
    /// The bubble's part at t = 0.
    mesh: TriangleMesh,
    /// Every surface's nodes (the bubble's at t = 0, the bodies' at rest) and triangles.
    all: TriangleMesh,
    /// The node range of each surface: the bubble's, then each body's.
    surfaces: Vec<Range<usize>>,
    /// The triangle range of each surface.
    surface_triangles: Vec<Range<usize>>,
    /// The surface of each node.
    node_surface: Vec<usize>,
    /// The symmetry planes the bubble is cut by (the model is a `1 / 2^k` part).
    cutting: Vec<Mirror>,
    /// Every image of a source point: the cutting planes' and the wall's compositions.
    images: Vec<Image>,
    /// The images that make the whole bubble from the part.
    part_images: Vec<Image>,
    /// Per node, the coordinates a cutting plane holds fixed (the node lies on it).
    on_plane: Vec<[Option<f64>; 3]>,
    node_triangles: Vec<Vec<usize>>,
    node_neighbours: Vec<Vec<usize>>,
    options: TriangulatedOptions,
    wall: bool,
}

/// The boundary-value problem solved on the triangulated boundary (bubble and bodies).
pub struct TriangulatedSolution {
    /// Node positions (every surface's).
    pub positions: Vec<Vec3>,
    /// The triangles as the integrals see them (curved or flat).
    pub patches: Vec<Patch>,
    /// The local fit at each node.
    pub fits: Vec<LocalFit>,
    /// Potential at the nodes.
    pub phi: Vec<f64>,
    /// Normal velocity (into the liquid) at the nodes.
    pub psi: Vec<f64>,
    /// The whole bubble's volume.
    pub volume: f64,
    /// The whole bubble's area.
    pub area: f64,
    /// The operators `h` (with the free term) and `g` over every node.
    pub operators: operators::Operators,
    /// The mixed system's LU: unknowns psi on the bubble, phi on the bodies.
    lu: PartialPivLu<f64>,
}

impl std::fmt::Debug for TriangulatedSolution {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TriangulatedSolution")
            .field("nodes", &self.positions.len())
            .field("volume", &self.volume)
            .field("area", &self.area)
            .finish()
    }
}

impl Triangulated {
    /// The triangulated boundary of `scene`: the bubble generated at `options.level`, and the
    /// scene's bodies, each a closed surface or, with symmetry planes, the part of one on the
    /// kept side of every plane (its open edges on the planes).
    pub fn new(scene: &Scene, options: TriangulatedOptions) -> Result<Self, NotTriangulable> {
        if !scene.probes.is_empty() {
            return Err(NotTriangulable::Probes);
        }
        if options.level < 2 {
            return Err(NotTriangulable::TooCoarse(options.level));
        }
        let wall = scene.wall == Wall::PlaneZ0;
        let zc = scene.bubble.center_z;
        let mut cutting = Vec::new();
        for &axis in &options.symmetry {
            if cutting.iter().any(|m: &Mirror| m.axis == axis) {
                return Err(NotTriangulable::RepeatedPlane);
            }
            if axis == Axis::Z && (wall || scene.gravity != 0.0) {
                return Err(NotTriangulable::NoHorizontalSymmetry);
            }
            if axis == Axis::Z && !scene.bodies.is_empty() {
                return Err(NotTriangulable::HorizontalSymmetryWithBodies);
            }
            let offset = if axis == Axis::Z { zc } else { 0.0 };
            cutting.push(Mirror { axis, offset });
        }
        let center = [0.0, 0.0, zc];
        let mut mesh = TriangleMesh::octahedral_sphere(
            options.level,
            scene.bubble.initial_radius,
            center,
            &cutting,
        );
        let mut body_meshes = Vec::new();
        for body in &scene.bodies {
            let BodyShape::Surface(m) = &body.geometry else {
                return Err(NotTriangulable::MeridianBody(body.name.clone()));
            };
            bodies::check_part(m, &cutting)
                .map_err(|why| NotTriangulable::BodyMesh(body.name.clone(), why))?;
            body_meshes.push(m);
        }
        let mut all_mirrors = cutting.clone();
        if wall {
            all_mirrors.push(Mirror {
                axis: Axis::Z,
                offset: 0.0,
            });
        }
        // the bubble's nodes and triangles first, then each body's
        let mut all = mesh.clone();
        let mut surfaces: Vec<Range<usize>> = Vec::new();
        surfaces.push(0..mesh.len());
        let mut surface_triangles: Vec<Range<usize>> = Vec::new();
        surface_triangles.push(0..mesh.triangles.len());
        for m in &body_meshes {
            let (n0, t0) = (all.len(), all.triangles.len());
            all.nodes.extend_from_slice(&m.nodes);
            all.triangles
                .extend(m.triangles.iter().map(|t| t.map(|v| v + n0)));
            surfaces.push(n0..all.len());
            surface_triangles.push(t0..all.triangles.len());
        }
        let on_plane = all
            .nodes
            .iter()
            .map(|p| {
                let mut fixed = [None; 3];
                for m in &cutting {
                    let c = m.axis.index();
                    if p[c] == m.offset {
                        fixed[c] = Some(m.offset);
                    }
                }
                fixed
            })
            .collect();
        let node_surface = surfaces
            .iter()
            .enumerate()
            .flat_map(|(k, r)| r.clone().map(move |_| k))
            .collect();
        let mut surface = Triangulated {
            node_triangles: all.node_triangles(),
            node_neighbours: all.node_neighbours(),
            mesh: mesh.clone(),
            all,
            surfaces,
            surface_triangles,
            node_surface,
            images: images(&all_mirrors),
            part_images: images(&cutting),
            cutting,
            on_plane,
            options,
            wall,
        };
        // the discrete surface encloses the sphere's volume: the gas law starts where it should
        let zero = vec![0.0; surface.all.len()];
        let (_, patches) = surface
            .geometry(&surface.all.nodes, &zero)
            .map_err(|(node, why)| match surface.node_surface[node] {
                0 => NotTriangulable::TooCoarse(surface.options.level),
                k => NotTriangulable::BodyMesh(
                    scene.bodies[k - 1].name.clone(),
                    format!(
                        "node {}: {why} (a local fit needs at least five neighbours)",
                        node - surface.surfaces[k].start
                    ),
                ),
            })?;
        let (v_discrete, _) = operators::volume_and_area(
            &patches[surface.surface_triangles[0].clone()],
            &surface.cutting,
        );
        let v_sphere = 4.0 / 3.0 * PI * scene.bubble.initial_radius.powi(3);
        let s = (v_sphere / v_discrete).cbrt();
        for p in &mut mesh.nodes {
            for k in 0..3 {
                p[k] = center[k] + s * (p[k] - center[k]);
            }
        }
        surface.all.nodes[..mesh.len()].copy_from_slice(&mesh.nodes);
        surface.mesh = mesh;
        Ok(surface)
    }

    /// The fits and the patches of the surface at `positions` with potential
    /// `phi`, or the first node that cannot be fitted.
    fn geometry(
        &self,
        positions: &[Vec3],
        phi: &[f64],
    ) -> Result<SurfaceGeometry, (usize, fit::FitError)> {
        let facets: Vec<Facet> = (0..self.all.triangles.len())
            .map(|k| self.all.facet(positions, k))
            .collect();
        let fits = (0..self.all.len())
            .map(|i| {
                let pts: Vec<(Vec3, f64)> = self
                    .stencil(positions, i, self.options.fit_radius)
                    .into_iter()
                    .map(|(q, j, _)| (q, phi[j]))
                    .collect();
                let approx = self.approximate_normal(&facets, i);
                fit_node(positions[i], phi[i], approx, &pts).map_err(|e| (i, e))
            })
            .collect::<Result<Vec<LocalFit>, _>>()?;
        let patches = if self.options.curved {
            let normals: Vec<Vec3> = fits.iter().map(|f| f.normal).collect();
            operators::curved_patches(&self.all, positions, &normals)
        } else {
            operators::flat_patches(&self.all, positions)
        };
        Ok((fits, patches))
    }

    /// The triangulated part of the bubble at t = 0.
    pub fn mesh(&self) -> &TriangleMesh {
        &self.mesh
    }

    /// How many parts the symmetry planes cut the bubble into (the model is one).
    pub fn parts(&self) -> usize {
        self.part_images.len()
    }

    fn positions(&self, y: &[f64]) -> Vec<Vec3> {
        let n = self.mesh.len();
        (0..n).map(|i| [y[i], y[n + i], y[2 * n + i]]).collect()
    }

    /// Every surface's node positions: the bubble's from the state `y`, the bodies' from
    /// their kinematics.
    fn all_positions(&self, y: &[f64], bodies: &[SurfaceKinematics]) -> Vec<Vec3> {
        let mut out = self.positions(y);
        out.reserve(self.all.len() - out.len());
        for k in bodies {
            out.extend((0..k.len()).map(|j| {
                let p = k.point(j);
                [p[0], p[1], p[2]]
            }));
        }
        out
    }

    /// The nodes about node `i` of its own surface (images included, the node itself
    /// excluded) within `ball` times its longest edge: (position, node, the image it is of
    /// the node).
    fn stencil(&self, positions: &[Vec3], i: usize, ball: f64) -> Vec<(Vec3, usize, Image)> {
        let x = positions[i];
        let longest = self.node_neighbours[i]
            .iter()
            .map(|&j| norm(sub(positions[j], x)))
            .fold(0.0, f64::max);
        let radius = ball * longest;
        let mut out = Vec::new();
        let own = self.surfaces[self.node_surface[i]].clone();
        for (j, &p) in positions.iter().enumerate().take(own.end).skip(own.start) {
            // at most 8 images (three planes), no allocation per node pair
            let mut seen = [[0.0; 3]; 8];
            let mut distinct = 0;
            for image in &self.part_images {
                let q = image.point(p);
                if seen[..distinct].contains(&q) {
                    continue;
                }
                seen[distinct] = q;
                distinct += 1;
                if (j == i && q == x) || norm(sub(q, x)) > radius {
                    continue;
                }
                out.push((q, j, *image));
            }
        }
        out
    }

    /// Solves the mixed problem `h phi = g psi` with the factorised system `lu`: `phi` is
    /// given on the bubble and `psi` on the bodies (the other entries are ignored, then
    /// overwritten by the solution).
    fn solve_mixed(
        &self,
        ops: &operators::Operators,
        lu: &PartialPivLu<f64>,
        phi: &mut [f64],
        psi: &mut [f64],
    ) {
        let n = self.mesh.len();
        let nn = ops.n;
        for v in &mut psi[..n] {
            *v = 0.0;
        }
        for v in &mut phi[n..] {
            *v = 0.0;
        }
        let mut rhs = Mat::<f64>::from_fn(nn, 1, |i, _| {
            let (h, g) = (&ops.h[i * nn..(i + 1) * nn], &ops.g[i * nn..(i + 1) * nn]);
            (0..nn).map(|j| g[j] * psi[j] - h[j] * phi[j]).sum::<f64>()
        });
        lu.solve_in_place(&mut rhs);
        for i in 0..nn {
            if i < n {
                psi[i] = rhs[(i, 0)];
            } else {
                phi[i] = rhs[(i, 0)];
            }
        }
    }

    /// The area-weighted normal of the triangles about node `i`, with the components a
    /// symmetry plane through the node forbids removed.
    fn approximate_normal(&self, facets: &[Facet], i: usize) -> Vec3 {
        let mut n = [0.0; 3];
        for &t in &self.node_triangles[i] {
            for k in 0..3 {
                n[k] += facets[t].area * facets[t].normal[k];
            }
        }
        for (c, fixed) in self.on_plane[i].iter().enumerate() {
            if fixed.is_some() {
                n[c] = 0.0;
            }
        }
        n
    }
}

impl Discretisation for Triangulated {
    type Solution = TriangulatedSolution;

    fn bubble_nodes(&self) -> usize {
        self.mesh.len()
    }

    fn initial_state(&self, scene: &Scene) -> Vec<f64> {
        let n = self.mesh.len();
        let mut y = vec![0.0; 4 * n];
        for (i, p) in self.mesh.nodes.iter().enumerate() {
            for k in 0..3 {
                y[k * n + i] = p[k];
            }
            y[3 * n + i] = scene.bubble.initial_potential;
        }
        y
    }

    /// Bubble nodes on a symmetry plane stay on it.
    fn constrain(&self, y: &mut [f64]) {
        let n = self.mesh.len();
        for (i, fixed) in self.on_plane.iter().enumerate().take(n) {
            for (c, v) in fixed.iter().enumerate() {
                if let Some(v) = v {
                    y[c * n + i] = *v;
                }
            }
        }
    }

    fn solve(
        &self,
        _: &Scene,
        t: f64,
        y: &[f64],
        bodies: &[SurfaceKinematics],
    ) -> Result<TriangulatedSolution, SimError> {
        let n = self.mesh.len();
        let nn = self.all.len();
        let positions = self.all_positions(y, bodies);
        let mut phi = vec![0.0; nn];
        phi[..n].copy_from_slice(&y[3 * n..4 * n]);
        let (fits, patches) = self
            .geometry(&positions, &phi)
            .map_err(|(node, source)| SimError::SurfaceFit { t, node, source })?;
        let ops = operators::assemble(
            &self.all,
            &positions,
            &patches,
            &self.images,
            &self.options.quadrature,
        );
        // the bodies' normal velocity from their nodes' velocities and the fitted normals
        let mut psi = vec![0.0; nn];
        for (b, k) in bodies.iter().enumerate() {
            let range = self.surfaces[b + 1].clone();
            for (j, i) in range.enumerate() {
                let v = k.velocity_of(j);
                psi[i] = dot([v[0], v[1], v[2]], fits[i].normal);
            }
        }
        // unknowns: psi on the bubble (the column of -G), phi on the bodies (the column of H)
        let a = Mat::<f64>::from_fn(nn, nn, |i, j| {
            if j < n {
                -ops.g[i * nn + j]
            } else {
                ops.h[i * nn + j]
            }
        });
        let lu = a.partial_piv_lu();
        self.solve_mixed(&ops, &lu, &mut phi, &mut psi);
        if let Some(node) = psi.iter().chain(&phi).position(|v| !v.is_finite()) {
            return Err(SimError::NotFinite { t, node: node % nn });
        }
        let (volume, area) =
            operators::volume_and_area(&patches[self.surface_triangles[0].clone()], &self.cutting);
        Ok(TriangulatedSolution {
            positions,
            patches,
            fits,
            phi,
            psi,
            volume,
            area,
            operators: ops,
            lu,
        })
    }

    fn volume(&self, s: &TriangulatedSolution) -> f64 {
        s.volume
    }

    fn area(&self, s: &TriangulatedSolution) -> f64 {
        s.area
    }

    /// `u = psi n + grad_s phi` with the normal and the surface gradient of the local fits.
    fn surface_motion(&self, _: &Scene, s: &TriangulatedSolution) -> SurfaceMotion {
        let n = self.mesh.len();
        let mut velocity = vec![0.0; 3 * n];
        let mut curvature = vec![0.0; n];
        let mut z = vec![0.0; n];
        for (i, fit) in s.fits.iter().enumerate().take(n) {
            z[i] = s.positions[i][2];
            curvature[i] = fit.curvature;
            for k in 0..3 {
                let v = s.psi[i] * fit.normal[k] + fit.gradient[k];
                velocity[k * n + i] = if self.on_plane[i][k].is_some() {
                    0.0
                } else {
                    v
                };
            }
        }
        SurfaceMotion {
            velocity,
            curvature,
            z,
        }
    }

    fn pressures(
        &self,
        scene: &Scene,
        snap: &Snapshot<Self>,
        bubble_phi_t: Vec<f64>,
    ) -> Result<Pressures, SimError> {
        Ok(self.body_pressures(scene, snap, bubble_phi_t))
    }

    fn added_mass_operator(
        &self,
        _: &Scene,
        snap: &Snapshot<Self>,
        b: usize,
    ) -> Result<Vec<f64>, SimError> {
        Ok(self.nodal_added_mass(snap, b))
    }

    fn added_mass_z(&self, scene: &Scene, snap: &Snapshot<Self>) -> Result<Vec<f64>, SimError> {
        Ok((0..scene.bodies.len())
            .map(|b| self.rigid_added_mass_column(snap, b, 2, [0.0; 3])[2])
            .collect())
    }

    fn integrals(&self, scene: &Scene, snap: &Snapshot<Self>, _: &[f64]) -> SurfaceIntegrals {
        let s = &snap.solution;
        let n = self.mesh.len();
        let parts = self.parts() as f64;
        let zc = scene.bubble.center_z;
        let mut kinetic = 0.0;
        let mut flux = 0.0;
        let mut impulse_z = 0.0;
        let mut moment = 0.0;
        // the bodies' share of the kinetic energy, their volume and its first moment
        let (mut body_volume, mut body_moment) = (0.0, 0.0);
        for range in &self.surface_triangles[1..] {
            for t in range.clone() {
                let (tri, patch) = (self.all.triangles[t], &s.patches[t]);
                let phi = tri.map(|v| s.phi[v]);
                let psi = tri.map(|v| s.psi[v]);
                let at = |f: [f64; 3], l: [f64; 3]| f[0] * l[0] + f[1] * l[1] + f[2] * l[2];
                for (p, l, w) in patch.rule() {
                    let da = w * norm(p.area_vector);
                    kinetic += -0.5 * da * at(phi, l) * at(psi, l);
                }
                for image in &self.part_images {
                    for (p, _, w) in patch.imaged(image).rule() {
                        // n into the liquid is out of the body: V = int z n_z dS
                        body_volume += w * p.area_vector[2] * p.y[2];
                        body_moment += w * p.area_vector[2] * 0.5 * (p.y[2] - zc).powi(2);
                    }
                }
            }
        }
        for (tri, patch) in self.mesh.triangles.iter().zip(&s.patches) {
            let phi = tri.map(|v| s.phi[v]);
            let psi = tri.map(|v| s.psi[v]);
            let at = |f: [f64; 3], l: [f64; 3]| f[0] * l[0] + f[1] * l[1] + f[2] * l[2];
            for (p, l, w) in patch.rule() {
                let da = w * norm(p.area_vector);
                kinetic += -0.5 * da * at(phi, l) * at(psi, l);
                flux += da * at(psi, l);
            }
            for image in &self.part_images {
                for (p, l, w) in patch.imaged(image).rule() {
                    // n into the bubble is minus the area vector's direction
                    impulse_z -= w * p.area_vector[2] * at(phi, l);
                    // int (z - z_c) dV = int (z - z_c)^2 / 2 n_z dS
                    moment += w * p.area_vector[2] * 0.5 * (p.y[2] - zc).powi(2);
                }
            }
        }
        let mut top: Option<Pole> = None;
        let mut bottom: Option<Pole> = None;
        for i in 0..n {
            for image in &self.part_images {
                let p = image.point(s.positions[i]);
                let u = image.vector([
                    snap.velocity[i],
                    snap.velocity[n + i],
                    snap.velocity[2 * n + i],
                ]);
                let pole = Pole {
                    z: p[2],
                    uz: u[2],
                    phi: s.phi[i],
                };
                if top.is_none_or(|t| pole.z > t.z) {
                    top = Some(pole);
                }
                if bottom.is_none_or(|b| pole.z < b.z) {
                    bottom = Some(pole);
                }
            }
        }
        SurfaceIntegrals {
            kinetic_energy: parts * kinetic,
            volume_rate: parts * flux,
            kelvin_impulse_z: impulse_z,
            first_moment: moment,
            body_volume,
            body_first_moment: body_moment,
            top: top.unwrap_or_default(),
            bottom: bottom.unwrap_or_default(),
        }
    }

    fn sphericity_error(&self, y: &[f64], z_centroid: f64, radius: f64) -> f64 {
        self.positions(y)
            .iter()
            .map(|p| (norm(sub(*p, [0.0, 0.0, z_centroid])) - radius).abs() / radius)
            .fold(0.0, f64::max)
    }

    /// Contact with the wall (a bubble node below z = 0) or a body (a bubble node within
    /// 1e-3 of a body node's tangent plane, on or inside it). (Jet impact needs the mesh kept
    /// good through the jet's growth first: docs/BEM3D.md.)
    fn detect_event(&self, scene: &Scene, snap: &Snapshot<Self>, _: &[f64]) -> Option<Event> {
        let s = &snap.solution;
        let bubble = &s.positions[..self.mesh.len()];
        if self.wall && bubble.iter().any(|p| p[2] < -1e-9) {
            return Some(Event::Contact {
                time: snap.t,
                what: "the wall".to_string(),
            });
        }
        for (b, body) in scene.bodies.iter().enumerate() {
            if self.touches_body(s, b) {
                return Some(Event::Contact {
                    time: snap.t,
                    what: format!("body '{}'", body.name),
                });
            }
        }
        None
    }

    fn redistribute(&self, _: &Scene, _: usize, _: &Snapshot<Self>, _: &[f64]) -> Option<Vec<f64>> {
        None
    }

    /// The worst triangle: its shape (inscribed over circumscribed radius, 1/2 for an
    /// equilateral triangle).
    fn surface_diagnosis(&self, y: &[f64]) -> Option<String> {
        let positions = self.positions(y);
        let (t, quality) = (0..self.mesh.triangles.len())
            .map(|t| {
                let f = self.mesh.facet(&positions, t);
                let [a, b, c] = f.vertices;
                let (la, lb, lc) = (norm(sub(b, c)), norm(sub(c, a)), norm(sub(a, b)));
                let s = 0.5 * (la + lb + lc);
                // r / R = 4 A^2 / (s la lb lc)
                (t, 4.0 * f.area * f.area / (s * la * lb * lc))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        Some(format!(
            "worst triangle {t}: inscribed / circumscribed radius {quality:.3} (0.5 equilateral)"
        ))
    }
}
