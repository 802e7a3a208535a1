//! The three-dimensional boundary-element method on triangulated surfaces, as a
//! [`Discretisation`] of the shared bubble core: flat three-node triangles with the potential
//! and normal velocity linear on each and collocated at the nodes ([`operators`]), normals,
//! curvatures and surface gradients from local quadratic fits ([`fit`]), the generated bubble
//! ([`mesh`]), and symmetry planes and the wall by images ([`symmetry`]).
//!
//! State vector: the nodes' x, y and z (three blocks of `n`), then the potential (`n`).
//!
//! This first step models the bubble alone (free field, or with the wall and gravity); bodies
//! and probes are refused until the 3D bodies land.

pub mod fit;
pub mod mesh;
pub mod operators;
pub mod symmetry;

use crate::bem::Wall;
use crate::dynamics::{
    Discretisation, Event, Pole, Pressures, SimError, Snapshot, SurfaceIntegrals, SurfaceMotion,
};
use crate::scene::{Scene, SurfaceKinematics};
use faer::linalg::solvers::Solve;
use faer::Mat;
use fit::{fit_node, LocalFit};
use mesh::{norm, sub, Facet, TriangleMesh, Vec3};
use operators::Patch;
pub use operators::TriangleQuadrature;
use std::f64::consts::PI;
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
    /// Bodies or probes (not yet in 3D).
    #[error("the 3D boundary-element method does not model bodies or liquid probes yet")]
    BodiesOrProbes,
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

/// The bubble surface triangulated, with its symmetry planes and the wall.
#[derive(Clone, Debug)]
pub struct Triangulated {
    mesh: TriangleMesh,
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

/// The boundary-value problem solved on the triangulated bubble.
pub struct TriangulatedSolution {
    /// Node positions.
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
    /// The triangulated bubble of `scene`.
    pub fn new(scene: &Scene, options: TriangulatedOptions) -> Result<Self, NotTriangulable> {
        if !scene.bodies.is_empty() || !scene.probes.is_empty() {
            return Err(NotTriangulable::BodiesOrProbes);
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
            let offset = if axis == Axis::Z { zc } else { 0.0 };
            cutting.push(Mirror { axis, offset });
        }
        let center = [0.0, 0.0, zc];
        let mesh = TriangleMesh::octahedral_sphere(
            options.level,
            scene.bubble.initial_radius,
            center,
            &cutting,
        );
        let mut all = cutting.clone();
        if wall {
            all.push(Mirror {
                axis: Axis::Z,
                offset: 0.0,
            });
        }
        let on_plane = mesh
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
        let mut surface = Triangulated {
            node_triangles: mesh.node_triangles(),
            node_neighbours: mesh.node_neighbours(),
            mesh,
            images: images(&all),
            part_images: images(&cutting),
            cutting,
            on_plane,
            options,
            wall,
        };
        // the discrete surface encloses the sphere's volume: the gas law starts where it should
        let zero = vec![0.0; surface.mesh.len()];
        let (_, patches) = surface
            .geometry(&surface.mesh.nodes, &zero)
            .map_err(|_| NotTriangulable::TooCoarse(surface.options.level))?;
        let (v_discrete, _) = operators::volume_and_area(&patches, &surface.cutting);
        let v_sphere = 4.0 / 3.0 * PI * scene.bubble.initial_radius.powi(3);
        let s = (v_sphere / v_discrete).cbrt();
        for p in &mut surface.mesh.nodes {
            for k in 0..3 {
                p[k] = center[k] + s * (p[k] - center[k]);
            }
        }
        Ok(surface)
    }

    /// The fits and the patches of the surface at `positions` with potential
    /// `phi`, or the first node that cannot be fitted.
    fn geometry(
        &self,
        positions: &[Vec3],
        phi: &[f64],
    ) -> Result<SurfaceGeometry, (usize, fit::FitError)> {
        let facets: Vec<Facet> = (0..self.mesh.triangles.len())
            .map(|k| self.mesh.facet(positions, k))
            .collect();
        let fits = (0..self.mesh.len())
            .map(|i| {
                let pts = self.stencil(positions, phi, i);
                let approx = self.approximate_normal(&facets, i);
                fit_node(positions[i], phi[i], approx, &pts).map_err(|e| (i, e))
            })
            .collect::<Result<Vec<LocalFit>, _>>()?;
        let patches = if self.options.curved {
            let normals: Vec<Vec3> = fits.iter().map(|f| f.normal).collect();
            operators::curved_patches(&self.mesh, positions, &normals)
        } else {
            operators::flat_patches(&self.mesh, positions)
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

    /// The nodes about node `i` (images included, the node itself excluded) within the fit
    /// radius: (position, potential).
    fn stencil(&self, positions: &[Vec3], phi: &[f64], i: usize) -> Vec<(Vec3, f64)> {
        let x = positions[i];
        let longest = self.node_neighbours[i]
            .iter()
            .map(|&j| norm(sub(positions[j], x)))
            .fold(0.0, f64::max);
        let radius = self.options.fit_radius * longest;
        let mut out = Vec::new();
        for (j, &p) in positions.iter().enumerate() {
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
                out.push((q, phi[j]));
            }
        }
        out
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

    /// Nodes on a symmetry plane stay on it.
    fn constrain(&self, y: &mut [f64]) {
        let n = self.mesh.len();
        for (i, fixed) in self.on_plane.iter().enumerate() {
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
        _: &[SurfaceKinematics],
    ) -> Result<TriangulatedSolution, SimError> {
        let n = self.mesh.len();
        let positions = self.positions(y);
        let phi = y[3 * n..4 * n].to_vec();
        let (fits, patches) = self
            .geometry(&positions, &phi)
            .map_err(|(node, source)| SimError::SurfaceFit { t, node, source })?;
        let ops = operators::assemble(
            &self.mesh,
            &positions,
            &patches,
            &self.images,
            &self.options.quadrature,
        );
        let g = Mat::<f64>::from_fn(n, n, |i, j| ops.g[i * n + j]);
        let lu = g.partial_piv_lu();
        let mut rhs = Mat::<f64>::from_fn(n, 1, |i, _| {
            let row = &ops.h[i * n..(i + 1) * n];
            row.iter().zip(&phi).map(|(a, b)| a * b).sum::<f64>()
        });
        lu.solve_in_place(&mut rhs);
        let psi: Vec<f64> = (0..n).map(|i| rhs[(i, 0)]).collect();
        if let Some(node) = psi.iter().position(|v| !v.is_finite()) {
            return Err(SimError::NotFinite { t, node });
        }
        let (volume, area) = operators::volume_and_area(&patches, &self.cutting);
        Ok(TriangulatedSolution {
            positions,
            patches,
            fits,
            phi,
            psi,
            volume,
            area,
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
        for (i, fit) in s.fits.iter().enumerate() {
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

    fn pressures(&self, _: &Scene, _: &Snapshot<Self>, _: Vec<f64>) -> Result<Pressures, SimError> {
        Ok(Pressures::default())
    }

    /// The triangulated bubble has no bodies yet.
    fn added_mass_operator(
        &self,
        _: &Scene,
        _: &Snapshot<Self>,
        b: usize,
    ) -> Result<Vec<f64>, SimError> {
        panic!("the triangulated scene has no body {b}")
    }

    fn added_mass_z(&self, _: &Scene, _: &Snapshot<Self>) -> Result<Vec<f64>, SimError> {
        Ok(Vec::new())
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
            body_volume: 0.0,
            body_first_moment: 0.0,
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

    /// Contact with the wall (a node below z = 0). (Jet impact needs the mesh kept good
    /// through the jet's growth first: docs/BEM3D.md.)
    fn detect_event(&self, _: &Scene, snap: &Snapshot<Self>, _: &[f64]) -> Option<Event> {
        if self.wall && snap.solution.positions.iter().any(|p| p[2] < -1e-9) {
            return Some(Event::Contact {
                time: snap.t,
                what: "the wall".to_string(),
            });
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
