//! The boundary integral equation on flat three-node triangles,
//!
//!   c(x) phi(x) = -int_S G psi dS + int_S phi dG/dn dS,    G = 1 / |x - y|,
//!
//! as in the axisymmetric [`crate::bem`] (normal n into the liquid, psi = dphi/dn, the free
//! term c from the rigid-mode identity `c = 4 pi + int_S dG/dn dS`), with potential and normal
//! velocity linear on each triangle and collocated at the nodes. Every source point carries its
//! mirror images (symmetry planes, the wall).
//!
//! Integration: a triangle with the collocation point at a vertex (or an image of one) is
//! integrated in Duffy's coordinates from that vertex, which cancel the 1/r singularity of G
//! (the double-layer kernel vanishes there: the point lies in the triangle's plane); any other
//! triangle by the 7-point degree-5 rule, split into four while the point is closer to its
//! centroid than `near_ratio` times its longest edge.

use super::mesh::{add, cross, dot, norm, scale, sub, Facet, TriangleMesh, Vec3};
use super::symmetry::{Image, Mirror};
use crate::quadrature::cached_legendre;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Quadrature settings of the triangle assembly.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TriangleQuadrature {
    /// Gauss-Legendre points in Duffy's angular coordinate on a singular triangle (the radial
    /// one takes two, exact for linear elements).
    pub singular_points: usize,
    /// A triangle (or part of one) whose centroid is closer to the field point than this times
    /// its longest edge is split into four.
    pub near_ratio: f64,
    /// Maximum splitting depth.
    pub max_depth: u32,
}

impl Default for TriangleQuadrature {
    fn default() -> Self {
        TriangleQuadrature {
            singular_points: 12,
            near_ratio: 2.0,
            max_depth: 8,
        }
    }
}

/// Dunavant's 7-point rule, exact for polynomials of degree 5: barycentric points and weights
/// (summing to 1).
const DUNAVANT_7: [([f64; 3], f64); 7] = {
    const A1: f64 = 0.059_715_871_789_770;
    const B1: f64 = 0.470_142_064_105_115;
    const W1: f64 = 0.132_394_152_788_506;
    const A2: f64 = 0.797_426_985_353_087;
    const B2: f64 = 0.101_286_507_323_456;
    const W2: f64 = 0.125_939_180_544_827;
    [
        ([1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0], 0.225),
        ([A1, B1, B1], W1),
        ([B1, A1, B1], W1),
        ([B1, B1, A1], W1),
        ([A2, B2, B2], W2),
        ([B2, A2, B2], W2),
        ([B2, B2, A2], W2),
    ]
};

/// The integrals of the three shape functions times G and times dG/dn over one triangle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TriangleMoments {
    /// `int N_k / |x - y| dS`.
    pub g: [f64; 3],
    /// `int N_k n . (x - y) / |x - y|^3 dS`.
    pub h: [f64; 3],
}

/// A curved triangle: the quadratic patch through its three corners and three edge points,
/// `y(l) = sum_k l_k (2 l_k - 1) P_k + 4 (l0 l1 M01 + l1 l2 M12 + l2 l0 M20)` in barycentric
/// coordinates `l` (a flat triangle when the edge points are the edges' midpoints). Potential
/// and normal velocity stay linear in `l` (the shape functions are `l_k`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Patch {
    /// Corners, counter-clockwise seen from the liquid.
    pub corners: [Vec3; 3],
    /// Edge points: of edge 0-1, 1-2, 2-0.
    pub edges: [Vec3; 3],
    /// +1, or -1 for the image in an odd number of mirrors (the map's orientation reversed).
    pub orientation: f64,
    /// The map as a polynomial in `(l1, l2)`: coefficients of 1, l1, l2, l1^2, l1 l2, l2^2.
    coefficients: [Vec3; 6],
}

/// A point of a patch: position, and the cross product of its tangents `y_1 x y_2` (along
/// `l1` and `l2`, `l0 = 1 - l1 - l2`) with the patch's orientation: the normal into the liquid
/// times the area element of the reference triangle (whose area is 1/2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatchPoint {
    /// Position.
    pub y: Vec3,
    /// Oriented area vector per unit reference area.
    pub area_vector: Vec3,
}

impl Patch {
    /// The patch through `corners` and the edge points `edges` (of edge 0-1, 1-2, 2-0).
    pub fn new(corners: [Vec3; 3], edges: [Vec3; 3], orientation: f64) -> Self {
        let [p0, p1, p2] = corners;
        let [m01, m12, m20] = edges;
        let mut c = [[0.0; 3]; 6];
        for k in 0..3 {
            c[0][k] = p0[k];
            c[1][k] = -3.0 * p0[k] - p1[k] + 4.0 * m01[k];
            c[2][k] = -3.0 * p0[k] - p2[k] + 4.0 * m20[k];
            c[3][k] = 2.0 * p0[k] + 2.0 * p1[k] - 4.0 * m01[k];
            c[4][k] = 4.0 * (p0[k] - m01[k] + m12[k] - m20[k]);
            c[5][k] = 2.0 * p0[k] + 2.0 * p2[k] - 4.0 * m20[k];
        }
        Patch {
            corners,
            edges,
            orientation,
            coefficients: c,
        }
    }

    /// The flat triangle of `f`.
    pub fn flat(f: &Facet) -> Self {
        let [a, b, c] = f.vertices;
        let mid = |p: Vec3, q: Vec3| scale(add(p, q), 0.5);
        Patch::new(f.vertices, [mid(a, b), mid(b, c), mid(c, a)], 1.0)
    }

    /// The curved triangle through `corners` whose edges leave each corner perpendicular to
    /// its normal in `normals` (unit, into the liquid): each edge point is the chord's midpoint
    /// moved along the mean normal `m` by `delta = (b - a) . (n_b - n_a) / (4 (m . n_a + m .
    /// n_b))`, which makes the edge's quadratic tangent to both corner planes on average (on
    /// a sphere of radius R, `L^2 / 8R`: the arc's sagitta to O(L^4)).
    pub fn from_normals(corners: [Vec3; 3], normals: [Vec3; 3]) -> Self {
        let edge = |i: usize, j: usize| -> Vec3 {
            let (a, b) = (corners[i], corners[j]);
            let (na, nb) = (normals[i], normals[j]);
            let mean = add(na, nb);
            let mean = scale(mean, 1.0 / norm(mean));
            let delta = dot(sub(b, a), sub(nb, na)) / (4.0 * (dot(mean, na) + dot(mean, nb)));
            add(scale(add(a, b), 0.5), scale(mean, delta))
        };
        Patch::new(corners, [edge(0, 1), edge(1, 2), edge(2, 0)], 1.0)
    }

    /// Position and area vector at barycentric `l`.
    #[inline]
    pub fn point(&self, l: [f64; 3]) -> PatchPoint {
        let (u, v) = (l[1], l[2]);
        let c = &self.coefficients;
        let mut y = [0.0; 3];
        let mut d1 = [0.0; 3];
        let mut d2 = [0.0; 3];
        for k in 0..3 {
            y[k] =
                c[0][k] + u * (c[1][k] + u * c[3][k] + v * c[4][k]) + v * (c[2][k] + v * c[5][k]);
            d1[k] = c[1][k] + 2.0 * u * c[3][k] + v * c[4][k];
            d2[k] = c[2][k] + u * c[4][k] + 2.0 * v * c[5][k];
        }
        PatchPoint {
            y,
            area_vector: scale(cross(d1, d2), self.orientation),
        }
    }

    /// The position at barycentric `l` of the flat triangle through the corners.
    #[inline]
    fn chord_point(&self, l: [f64; 3]) -> Vec3 {
        let [a, b, c] = self.corners;
        let mut p = [0.0; 3];
        for k in 0..3 {
            p[k] = l[0] * a[k] + l[1] * b[k] + l[2] * c[k];
        }
        p
    }

    /// The patch seen through `image`.
    pub fn imaged(&self, image: &Image) -> Self {
        if image.is_identity() {
            return *self;
        }
        let reflections = image.flip.iter().filter(|f| **f).count();
        Patch::new(
            self.corners.map(|p| image.point(p)),
            self.edges.map(|p| image.point(p)),
            if reflections % 2 == 1 {
                -self.orientation
            } else {
                self.orientation
            },
        )
    }

    fn centroid_and_diameter(&self) -> (Vec3, f64) {
        let [a, b, c] = self.corners;
        let centroid = scale(add(add(a, b), c), 1.0 / 3.0);
        let diameter = norm(sub(a, b)).max(norm(sub(b, c))).max(norm(sub(c, a)));
        (centroid, diameter)
    }

    /// The 7-point rule on the patch: point, shape functions, weight (the reference triangle's
    /// area 1/2 included; times `|area_vector|` it is the area element).
    pub fn rule(&self) -> [(PatchPoint, [f64; 3], f64); 7] {
        DUNAVANT_7.map(|(l, w)| (self.point(l), l, 0.5 * w))
    }
}

#[inline]
fn lerp3(l: &[[f64; 3]; 3], w: [f64; 3]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for k in 0..3 {
        out[k] = w[0] * l[0][k] + w[1] * l[1][k] + w[2] * l[2][k];
    }
    out
}

#[inline]
fn add_point(m: &mut TriangleMoments, x: Vec3, p: &PatchPoint, l: [f64; 3], weight: f64) {
    let d = sub(x, p.y);
    let r2 = dot(d, d);
    let r = r2.sqrt();
    let g = weight * norm(p.area_vector) / r;
    let h = weight * dot(p.area_vector, d) / (r2 * r);
    for k in 0..3 {
        m.g[k] += l[k] * g;
        m.h[k] += l[k] * h;
    }
}

/// Adds the 7-point rule on the part of `patch` with barycentric corners `corners`, split
/// near `x`.
fn regular(
    patch: &Patch,
    corners: &[[f64; 3]; 3],
    x: Vec3,
    depth: u32,
    q: &TriangleQuadrature,
    m: &mut TriangleMoments,
) {
    // the splitting criterion on the chord triangle (within O(h^2) of the patch)
    let pa = patch.chord_point(corners[0]);
    let pb = patch.chord_point(corners[1]);
    let pc = patch.chord_point(corners[2]);
    let centroid = scale(add(add(pa, pb), pc), 1.0 / 3.0);
    let diam = norm(sub(pa, pb))
        .max(norm(sub(pb, pc)))
        .max(norm(sub(pc, pa)));
    if norm(sub(x, centroid)) < q.near_ratio * diam && depth < q.max_depth {
        let mid = |i: usize, j: usize| -> [f64; 3] {
            let mut o = [0.0; 3];
            for k in 0..3 {
                o[k] = 0.5 * (corners[i][k] + corners[j][k]);
            }
            o
        };
        let (ab, bc, ca) = (mid(0, 1), mid(1, 2), mid(2, 0));
        for sub_corners in [
            [corners[0], ab, ca],
            [ab, corners[1], bc],
            [ca, bc, corners[2]],
            [ab, bc, ca],
        ] {
            regular(patch, &sub_corners, x, depth + 1, q, m);
        }
        return;
    }
    let part = 0.5 * 0.25f64.powi(depth as i32);
    for (w, weight) in DUNAVANT_7 {
        let l = lerp3(corners, w);
        add_point(m, x, &patch.point(l), l, weight * part);
    }
}

/// The patch with the field point at corner `v`, in Duffy's coordinates from it:
/// `l = e_v + s ((e_1 - e_v) + t (e_2 - e_1))` (reference area element `s ds dt`), which
/// cancels the 1/r of G; the double-layer kernel, O(curvature / r) there, becomes bounded.
fn singular(patch: &Patch, v: usize, q: &TriangleQuadrature, m: &mut TriangleMoments) {
    let (i1, i2) = ((v + 1) % 3, (v + 2) % 3);
    let x = patch.corners[v];
    let rule = cached_legendre(q.singular_points);
    for (t, wt) in rule.nodes.iter().zip(&rule.weights) {
        for (s, ws) in rule.nodes.iter().zip(&rule.weights) {
            let mut l = [0.0; 3];
            l[v] = 1.0 - s;
            l[i1] = s * (1.0 - t);
            l[i2] = s * t;
            add_point(m, x, &patch.point(l), l, s * wt * ws);
        }
    }
}

/// The moments of `patch` for the field point `x`.
pub fn triangle_moments(patch: &Patch, x: Vec3, q: &TriangleQuadrature) -> TriangleMoments {
    let mut m = TriangleMoments::default();
    let (_, scale_len) = patch.centroid_and_diameter();
    let coincident = (0..3).find(|&k| norm(sub(patch.corners[k], x)) <= 1e-12 * scale_len);
    match coincident {
        Some(v) => singular(patch, v, q, &mut m),
        None => regular(patch, &IDENTITY_CORNERS, x, 0, q, &mut m),
    }
    m
}

const IDENTITY_CORNERS: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Discrete operators on a triangulated boundary: `h` (n x n, row-major) with the free term,
/// `h = H - diag(c)` (every row sums to -4 pi), and `g` (n x n, row-major), so that the
/// discrete equation is `h phi = g psi`.
#[derive(Clone, Debug, PartialEq)]
pub struct Operators {
    /// Number of nodes.
    pub n: usize,
    /// Double-layer operator with the free term.
    pub h: Vec<f64>,
    /// Single-layer operator.
    pub g: Vec<f64>,
}

/// A source triangle (one image of one patch) with what every row needs of it: its centroid,
/// its longest edge and its 7-point rule's points and weights.
#[derive(Clone, Copy, Debug)]
pub struct SourcePatch {
    /// The (imaged) patch.
    pub patch: Patch,
    /// Its node indices.
    pub nodes: [usize; 3],
    centroid: Vec3,
    diameter: f64,
    /// Per point: position, weighted area vector, weighted area.
    points: [(Vec3, Vec3, f64); 7],
}

impl SourcePatch {
    /// The patch of nodes `nodes` seen through `image`.
    pub fn new(patch: &Patch, nodes: [usize; 3], image: &Image) -> Self {
        let patch = patch.imaged(image);
        let (centroid, diameter) = patch.centroid_and_diameter();
        let points = DUNAVANT_7.map(|(l, w)| {
            let p = patch.point(l);
            let a = scale(p.area_vector, 0.5 * w);
            (p.y, a, norm(a))
        });
        SourcePatch {
            patch,
            nodes,
            centroid,
            diameter,
            points,
        }
    }

    /// The moments for the field point `x`: the precomputed rule where the point is far, the
    /// split or singular integration of [`triangle_moments`] where it is near.
    #[inline]
    pub fn moments(&self, x: Vec3, q: &TriangleQuadrature) -> TriangleMoments {
        let d = sub(x, self.centroid);
        if dot(d, d) < (q.near_ratio * self.diameter).powi(2) {
            return triangle_moments(&self.patch, x, q);
        }
        let mut m = TriangleMoments::default();
        for ((y, a, wa), (lambda, _)) in self.points.iter().zip(DUNAVANT_7) {
            let d = sub(x, *y);
            let r2 = dot(d, d);
            let r = r2.sqrt();
            let g = wa / r;
            let h = dot(*a, d) / (r2 * r);
            for k in 0..3 {
                m.g[k] += lambda[k] * g;
                m.h[k] += lambda[k] * h;
            }
        }
        m
    }
}

/// Every image of every patch (triangle `t` of `mesh` is `patches[t]`).
pub fn source_patches(
    mesh: &TriangleMesh,
    patches: &[Patch],
    images: &[Image],
) -> Vec<SourcePatch> {
    let mut out = Vec::with_capacity(mesh.triangles.len() * images.len());
    for (tri, patch) in mesh.triangles.iter().zip(patches) {
        for image in images {
            out.push(SourcePatch::new(patch, *tri, image));
        }
    }
    out
}

/// The flat patches of `mesh` at `positions`.
pub fn flat_patches(mesh: &TriangleMesh, positions: &[Vec3]) -> Vec<Patch> {
    (0..mesh.triangles.len())
        .map(|t| Patch::flat(&mesh.facet(positions, t)))
        .collect()
}

/// The whole surface's enclosed volume and area from a part's `patches` and the symmetry
/// planes (`cutting`) that cut the whole into parts: `1/3 int (x - o) . n dS` with `o` on every
/// cutting plane (the planes' own faces add nothing), and the area, over the part, times the
/// number of parts. The volume is exact for the quadratic patches (the integrand is of degree
/// 4, the rule of degree 5).
pub fn volume_and_area(patches: &[Patch], cutting: &[Mirror]) -> (f64, f64) {
    let mut o = [0.0; 3];
    for m in cutting {
        o[m.axis.index()] = m.offset;
    }
    let (mut volume, mut area) = (0.0, 0.0);
    for patch in patches {
        for (p, _, w) in patch.rule() {
            volume += w * dot(sub(p.y, o), p.area_vector);
            area += w * norm(p.area_vector);
        }
    }
    let parts = (1usize << cutting.len()) as f64;
    (volume / 3.0 * parts, area * parts)
}

/// The curved patches of `mesh` at `positions` with the nodes' unit `normals`.
pub fn curved_patches(mesh: &TriangleMesh, positions: &[Vec3], normals: &[Vec3]) -> Vec<Patch> {
    mesh.triangles
        .iter()
        .map(|tri| Patch::from_normals(tri.map(|i| positions[i]), tri.map(|i| normals[i])))
        .collect()
}

/// The rows (H without the free term, G) of the field point `x` over the `sources` of a mesh
/// of `n` nodes.
pub fn row(
    n: usize,
    sources: &[SourcePatch],
    x: Vec3,
    q: &TriangleQuadrature,
) -> (Vec<f64>, Vec<f64>) {
    let mut h = vec![0.0; n];
    let mut g = vec![0.0; n];
    for src in sources {
        let m = src.moments(x, q);
        for k in 0..3 {
            g[src.nodes[k]] += m.g[k];
            h[src.nodes[k]] += m.h[k];
        }
    }
    (h, g)
}

/// Assembles the operators collocated at every node (rows in parallel).
pub fn assemble(
    mesh: &TriangleMesh,
    positions: &[Vec3],
    patches: &[Patch],
    images: &[Image],
    q: &TriangleQuadrature,
) -> Operators {
    let n = mesh.len();
    let sources = source_patches(mesh, patches, images);
    let rows: Vec<(Vec<f64>, Vec<f64>)> = (0..n)
        .into_par_iter()
        .map(|i| {
            let (mut h, g) = row(n, &sources, positions[i], q);
            let c = 4.0 * PI + h.iter().sum::<f64>();
            h[i] -= c;
            (h, g)
        })
        .collect();
    let mut h = Vec::with_capacity(n * n);
    let mut g = Vec::with_capacity(n * n);
    for (hr, gr) in rows {
        h.extend_from_slice(&hr);
        g.extend_from_slice(&gr);
    }
    Operators { n, h, g }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The solid angle subtended at `x` by the triangle `f` (Van Oosterom and Strackee, 1983),
    /// signed positive when `x` is on the side the normal points away from. Used to check the
    /// double-layer moments: `sum_k h_k = -omega`.
    fn solid_angle(f: &Facet, x: Vec3) -> f64 {
        let [a, b, c] = f.vertices.map(|v| sub(v, x));
        let (la, lb, lc) = (norm(a), norm(b), norm(c));
        let numerator = dot(a, cross(b, c));
        let denominator = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb;
        2.0 * numerator.atan2(denominator)
    }

    fn facet() -> Facet {
        Facet::new([[0.0, 0.0, 0.0], [1.0, 0.2, 0.1], [0.3, 0.9, -0.2]])
    }

    #[test]
    fn the_double_layer_moments_of_a_triangle_sum_to_its_solid_angle() {
        let f = facet();
        // split until every piece is 8 of its sizes away: the rule's error is then far below
        // the check's tolerance (the default, 2 sizes, leaves 3e-5 of a triangle two sizes away)
        let q = TriangleQuadrature {
            near_ratio: 8.0,
            max_depth: 12,
            ..TriangleQuadrature::default()
        };
        for x in [
            [0.4, 0.4, 0.5],
            [0.4, 0.3, 0.05],
            [2.0, -1.0, 0.7],
            [0.45, 0.35, -0.01],
        ] {
            let m = triangle_moments(&Patch::flat(&f), x, &q);
            let sum: f64 = m.h.iter().sum();
            // n . (x - y) / r^3 dS is the solid angle element seen from x, with the sign of
            // the normal towards x: positive when x is on the normal's side
            // measured: 3.7e-9 of the far point's
            assert_relative_eq!(sum, -solid_angle(&f, x), max_relative = 1e-8);
        }
    }

    #[test]
    fn duffy_integration_of_the_single_layer_at_a_vertex_matches_the_closed_form() {
        // int over a right isosceles triangle of legs L with x at the right-angle vertex of
        // 1 / r dS = sqrt 2 L ln(1 + sqrt 2) (polar coordinates: the hypotenuse at distance
        // L / (cos(theta) + sin(theta)), integrated over 0 < theta < pi / 2)
        let l = 0.7;
        let f = Facet::new([[0.0, 0.0, 0.0], [l, 0.0, 0.0], [0.0, l, 0.0]]);
        let m = triangle_moments(&Patch::flat(&f), [0.0; 3], &TriangleQuadrature::default());
        let total: f64 = m.g.iter().sum();
        assert_relative_eq!(
            total,
            2f64.sqrt() * l * (1.0 + 2f64.sqrt()).ln(),
            // 12 points in the angle: measured 1.8e-10
            max_relative = 1e-9
        );
        for h in m.h {
            assert!(
                h.abs() < 1e-14,
                "the double layer vanishes in the plane: {h}"
            );
        }
        // the same integral with the point at another vertex, by symmetry of the two legs'
        // ends: equal for the two acute vertices
        let m1 = triangle_moments(
            &Patch::flat(&f),
            [l, 0.0, 0.0],
            &TriangleQuadrature::default(),
        );
        let m2 = triangle_moments(
            &Patch::flat(&f),
            [0.0, l, 0.0],
            &TriangleQuadrature::default(),
        );
        assert_relative_eq!(
            m1.g.iter().sum::<f64>(),
            m2.g.iter().sum::<f64>(),
            max_relative = 1e-12
        );
    }

    #[test]
    fn split_regular_integration_above_a_vertex_converges_to_the_duffy_value_at_it() {
        // the single layer of a flat sheet is continuous: 1e-9 above the vertex it differs
        // from its value at the vertex by about the vertex angle times 1e-9; split 20 times,
        // the regular rule leaves the last corner piece's integral (~ 1e-6) as its error
        let f = facet();
        let q = TriangleQuadrature {
            max_depth: 20,
            ..TriangleQuadrature::default()
        };
        let exact = triangle_moments(&Patch::flat(&f), f.vertices[1], &q);
        let above = [
            f.vertices[1][0] + 1e-9 * f.normal[0],
            f.vertices[1][1] + 1e-9 * f.normal[1],
            f.vertices[1][2] + 1e-9 * f.normal[2],
        ];
        let m = triangle_moments(&Patch::flat(&f), above, &q);
        for k in 0..3 {
            assert_relative_eq!(m.g[k], exact.g[k], max_relative = 1e-5);
        }
    }

    #[test]
    fn a_patch_passes_through_its_corners_and_edge_points_and_a_flat_one_has_its_facets_normal() {
        let corners = [[0.0, 0.0, 0.0], [1.0, 0.1, 0.2], [0.2, 0.9, -0.1]];
        let edges = [[0.5, 0.1, 0.3], [0.6, 0.5, 0.2], [0.1, 0.4, 0.1]];
        let p = Patch::new(corners, edges, 1.0);
        let bary = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        for k in 0..3 {
            for c in 0..3 {
                assert_relative_eq!(p.point(bary[k]).y[c], corners[k][c], epsilon = 1e-15);
            }
        }
        for (k, l) in [[0.5, 0.5, 0.0], [0.0, 0.5, 0.5], [0.5, 0.0, 0.5]]
            .iter()
            .enumerate()
        {
            for c in 0..3 {
                assert_relative_eq!(p.point(*l).y[c], edges[k][c], epsilon = 1e-15);
            }
        }
        let f = Facet::new(corners);
        let flat = Patch::flat(&f);
        for (pt, _, _) in flat.rule() {
            for c in 0..3 {
                // the reference triangle's area is 1/2
                assert_relative_eq!(
                    pt.area_vector[c],
                    2.0 * f.area * f.normal[c],
                    epsilon = 1e-14
                );
            }
        }
    }

    #[test]
    fn curved_patches_of_a_sphere_lie_on_it_to_fourth_order_in_the_edge() {
        let deviation = |level: usize| {
            let mesh = TriangleMesh::octahedral_sphere(level, 1.0, [0.0; 3], &[]);
            let patches = curved_patches(&mesh, &mesh.nodes, &mesh.nodes);
            let flat = flat_patches(&mesh, &mesh.nodes);
            let worst = |ps: &[Patch]| {
                ps.iter()
                    .flat_map(|p| p.rule())
                    .map(|(pt, _, _)| (norm(pt.y) - 1.0).abs())
                    .fold(0.0, f64::max)
            };
            (worst(&patches), worst(&flat))
        };
        let (c4, f4) = deviation(4);
        let (c8, f8) = deviation(8);
        println!("curved {c4:.2e} -> {c8:.2e}, flat {f4:.2e} -> {f8:.2e}");
        assert!(c4 / c8 > 12.0, "curved: {c4:.2e} -> {c8:.2e}");
        // the chords' second order (3.5 between these coarse levels)
        assert!(f4 / f8 > 3.0, "flat: {f4:.2e} -> {f8:.2e}");
        assert!(c8 < 0.01 * f8);
    }

    #[test]
    fn duffy_integration_on_a_curved_patch_converges_and_matches_the_split_rule_above_it() {
        let mesh = TriangleMesh::octahedral_sphere(2, 1.0, [0.0; 3], &[]);
        let patch = curved_patches(&mesh, &mesh.nodes, &mesh.nodes)[0];
        let x = patch.corners[0];
        let q = TriangleQuadrature::default();
        let fine = TriangleQuadrature {
            singular_points: 32,
            ..q
        };
        let m = triangle_moments(&patch, x, &q);
        let m_fine = triangle_moments(&patch, x, &fine);
        for k in 0..3 {
            assert_relative_eq!(m.g[k], m_fine.g[k], max_relative = 1e-9);
            assert_relative_eq!(m.h[k], m_fine.h[k], max_relative = 1e-7);
            assert!(
                m.h[k] < 0.0,
                "a convex patch's double layer at its corner is negative"
            );
        }
        let n = scale(x, 1.0 / norm(x));
        let above = add(x, scale(n, 1e-9));
        let deep = TriangleQuadrature { max_depth: 20, ..q };
        let m_above = triangle_moments(&patch, above, &deep);
        for k in 0..3 {
            assert_relative_eq!(m_above.g[k], m.g[k], max_relative = 1e-5);
        }
    }
}
