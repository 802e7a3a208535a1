//! Assembly and solution of the axisymmetric boundary integral equation
//!
//!   c(x) phi(x) = -int_S G psi dS + int_S phi dG/dn dS,     c(x) = 4 pi + int_S dG/dn dS,
//!
//! (normal n into the liquid, psi = dphi/dn), collocated at the nodes, with potential and normal
//! velocity interpolated by the same cubic splines as the geometry. The free term c comes from
//! the rigid-mode identity (a uniform potential carries no flux), so no solid angle is ever
//! computed geometrically. An infinite rigid wall at z = 0 adds the image ring to both kernels.

use crate::kernels::{ring_batch, ring_log_split, SourcePoint, RING_LANES};
use crate::mesh::{point_segment_distance, BoundaryKind, Geometry, Piece, QuadPoint, Topology};
use crate::quadrature::{cached_legendre, cached_log};
use crate::spline;
use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::Mat;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Quadrature settings of the assembly.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadratureOptions {
    /// Gauss-Legendre points on a regular segment (also fixes the precomputed points).
    pub regular_points: usize,
    /// Points of each of the two rules (regular and log-weighted) on a singular segment.
    pub singular_points: usize,
    /// A segment (or part of one) closer to the field point than this times its length is
    /// bisected.
    pub near_ratio: f64,
    /// Maximum bisection depth.
    pub max_depth: u32,
}

impl Default for QuadratureOptions {
    fn default() -> Self {
        QuadratureOptions {
            regular_points: 6,
            singular_points: 8,
            near_ratio: 1.0,
            max_depth: 24,
        }
    }
}

/// Whether the liquid is bounded by the rigid wall z = 0 (image method).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Wall {
    /// An unbounded liquid.
    None,
    /// A rigid plane wall at z = 0, the liquid in z > 0.
    PlaneZ0,
}

/// Discrete boundary operators. `h` (n x n, row-major) already includes the free term:
/// `h = H - diag(c)`, so every row sums to -4 pi. `g[p]` is n x (nodes of piece p).
#[derive(Clone, Debug)]
pub struct Operators {
    /// Number of nodes.
    pub n: usize,
    /// Double-layer operator with the free term, n x n, row-major.
    pub h: Vec<f64>,
    /// Single-layer operator per piece, n x (nodes of the piece), row-major, R_max.
    pub g: Vec<Vec<f64>>,
}

/// Moments of one segment: [g_a, g_b, g_Mk, g_Mk1, h_a, h_b, h_Mk, h_Mk1].
type Moments = [f64; 8];

#[inline]
fn add_point(m: &mut Moments, rg: f64, rh: f64, w: f64, shape: &[f64; 4]) {
    for q in 0..4 {
        m[q] += rg * w * shape[q];
        m[4 + q] += rh * w * shape[q];
    }
}

#[inline]
fn transform(src: SourcePoint, mirrored: bool) -> SourcePoint {
    if mirrored {
        src.mirrored()
    } else {
        src
    }
}

/// A placeholder source point (batch buffers are overwritten before use).
const ORIGIN: SourcePoint = SourcePoint {
    r: 0.0,
    z: 0.0,
    nr: 0.0,
    nz: 0.0,
};

/// The precomputed quadrature points of a whole segment, their kernels evaluated
/// [`RING_LANES`] at a time (bitwise the point-by-point sum: same values, same order).
#[inline]
fn add_quad_points(points: &[QuadPoint], mirrored: bool, x0: (f64, f64), m: &mut Moments) {
    let mut src = [ORIGIN; RING_LANES];
    let mut kernels = [(0.0, 0.0); RING_LANES];
    for chunk in points.chunks(RING_LANES) {
        for (s, qp) in src.iter_mut().zip(chunk) {
            *s = transform(qp.src, mirrored);
        }
        ring_batch(&src[..chunk.len()], x0.0, x0.1, &mut kernels);
        for (qp, &(rg, rh)) in chunk.iter().zip(&kernels) {
            add_point(m, rg, rh, qp.w, &qp.shape);
        }
    }
}

/// Regular integration of [t0, t1] of segment k, bisected near the field point.
#[allow(clippy::too_many_arguments)]
fn regular(
    piece: &Piece,
    k: usize,
    t0: f64,
    t1: f64,
    x0: (f64, f64),
    mirrored: bool,
    depth: u32,
    q: &QuadratureOptions,
    m: &mut Moments,
) {
    let sgn = if mirrored { -1.0 } else { 1.0 };
    let pos = |t: f64| {
        let (p, _) = piece.point(k, t);
        (p.r, sgn * p.z)
    };
    let (pa, pm, pb) = if t0 == 0.0 && t1 == 1.0 {
        let [a, m, b] = piece.outline[k];
        ((a.0, sgn * a.1), (m.0, sgn * m.1), (b.0, sgn * b.1))
    } else {
        (pos(t0), pos(0.5 * (t0 + t1)), pos(t1))
    };
    let len = ((pm.0 - pa.0).powi(2) + (pm.1 - pa.1).powi(2)).sqrt()
        + ((pb.0 - pm.0).powi(2) + (pb.1 - pm.1).powi(2)).sqrt();
    let d = point_segment_distance(x0, pa, pm).min(point_segment_distance(x0, pm, pb));
    if d >= q.near_ratio * len || depth >= q.max_depth {
        if t0 == 0.0 && t1 == 1.0 {
            add_quad_points(&piece.quad[k], mirrored, x0, m);
        } else {
            let h = piece.even.h(k);
            let rule = cached_legendre(q.regular_points);
            let mut src = [ORIGIN; RING_LANES];
            let mut t_jac = [(0.0, 0.0); RING_LANES];
            let mut kernels = [(0.0, 0.0); RING_LANES];
            for (nodes, weights) in rule
                .nodes
                .chunks(RING_LANES)
                .zip(rule.weights.chunks(RING_LANES))
            {
                for ((x, s), tj) in nodes.iter().zip(&mut src).zip(&mut t_jac) {
                    let t = t0 + (t1 - t0) * x;
                    let (point, jac) = piece.point(k, t);
                    *s = transform(point, mirrored);
                    *tj = (t, jac);
                }
                ring_batch(&src[..nodes.len()], x0.0, x0.1, &mut kernels);
                for ((w, &(t, jac)), &(rg, rh)) in weights.iter().zip(&t_jac).zip(&kernels) {
                    add_point(
                        m,
                        rg,
                        rh,
                        w * (t1 - t0) * h * jac,
                        &spline::value_weights(t, h),
                    );
                }
            }
        }
    } else {
        let tm = 0.5 * (t0 + t1);
        regular(piece, k, t0, tm, x0, mirrored, depth + 1, q, m);
        regular(piece, k, tm, t1, x0, mirrored, depth + 1, q, m);
    }
}

/// Segment k with the field point at its end `end` (0: t = 0, 1: t = 1), off the axis. The
/// part of the segment within `SINGULAR_FRACTION` of the field point is integrated with the
/// kernels split as smooth + coefficient * ln(m1), the logarithm by the log-weighted Gauss
/// rule; the rest regularly. (The split's coefficients, -K(m1)/pi and -(K(m1) - E(m1))/pi, are
/// themselves log-singular on the axis, m1 -> 1, so the split must not reach a segment's
/// axis end.)
fn singular(
    piece: &Piece,
    k: usize,
    end: usize,
    x0: (f64, f64),
    q: &QuadratureOptions,
    m: &mut Moments,
) {
    const SINGULAR_FRACTION: f64 = 0.5;
    let a = SINGULAR_FRACTION;
    let h = piece.even.h(k);
    // x in [0, a] measured from the field point; u = x / a.
    let to_t = |u: f64| if end == 0 { a * u } else { 1.0 - a * u };
    let reg = cached_legendre(q.singular_points);
    for (u, w) in reg.nodes.iter().zip(&reg.weights) {
        let t = to_t(*u);
        let (src, jac) = piece.point(k, t);
        let ((gs, hs), (gl, hl), ln_m1) = ring_log_split(src, x0.0, x0.1);
        // ln m1 = [ln m1 - 2 ln u] + 2 ln u; the bracket is smooth.
        let lsm = ln_m1 - 2.0 * u.ln();
        add_point(
            m,
            gs + gl * lsm,
            hs + hl * lsm,
            a * w * h * jac,
            &spline::value_weights(t, h),
        );
    }
    let lg = cached_log(q.singular_points);
    for (u, w) in lg.nodes.iter().zip(&lg.weights) {
        let t = to_t(*u);
        let (src, jac) = piece.point(k, t);
        let (_, (gl, hl), _) = ring_log_split(src, x0.0, x0.1);
        // integral_0^1 2 c(u) ln u du = -2 sum w_log c(u_q)
        add_point(
            m,
            -2.0 * gl,
            -2.0 * hl,
            a * w * h * jac,
            &spline::value_weights(t, h),
        );
    }
    let (t0, t1) = if end == 0 { (a, 1.0) } else { (0.0, 1.0 - a) };
    regular(piece, k, t0, t1, x0, false, 1, q, m);
}

/// Field point: a node (collocation) or any point of the liquid.
#[derive(Clone, Copy, Debug)]
enum Field {
    Node(usize),
    Point,
}

/// Piece-local rows (H values, G values) of one piece for the field point `x0`, without the
/// free term.
fn piece_row(
    piece: &Piece,
    field: Field,
    x0: (f64, f64),
    wall: Wall,
    q: &QuadratureOptions,
) -> (Vec<f64>, Vec<f64>) {
    let on_axis = x0.0 <= 1e-12;
    let np = piece.len();
    let mut g_val = vec![0.0; np];
    let mut g_mom = vec![0.0; np];
    let mut h_val = vec![0.0; np];
    let mut h_mom = vec![0.0; np];
    for k in 0..piece.segments() {
        let mut m: Moments = [0.0; 8];
        let end = match field {
            Field::Node(i) if piece.node(k) == i => Some(0),
            Field::Node(i) if piece.node(k + 1) == i => Some(1),
            _ => None,
        };
        match end {
            Some(e) if !on_axis => singular(piece, k, e, x0, q, &mut m),
            Some(_) => {
                // On the axis the kernels are analytic even at the coincident point.
                add_quad_points(&piece.quad[k], false, x0, &mut m);
            }
            None => regular(piece, k, 0.0, 1.0, x0, false, 0, q, &mut m),
        }
        if wall == Wall::PlaneZ0 {
            regular(piece, k, 0.0, 1.0, x0, true, 0, q, &mut m);
        }
        g_val[k] += m[0];
        g_val[k + 1] += m[1];
        g_mom[k] += m[2];
        g_mom[k + 1] += m[3];
        h_val[k] += m[4];
        h_val[k + 1] += m[5];
        h_mom[k] += m[6];
        h_mom[k + 1] += m[7];
    }
    for l in 0..np {
        piece.even.add_moment(l, g_mom[l], &mut g_val);
        piece.even.add_moment(l, h_mom[l], &mut h_val);
    }
    (h_val, g_val)
}

/// Operator blocks between surfaces that never move (fixed bodies), computed once and reused
/// at every assembly: for each node of a static surface, the piece-local rows of each static
/// piece.
#[derive(Clone, Debug, Default)]
pub struct StaticBlocks {
    /// Per node: per piece, the cached (H, G) rows if both are static.
    rows: Vec<Option<Vec<Option<PieceRow>>>>,
}

/// Piece-local (H values, G values) of one collocation row.
type PieceRow = (Vec<f64>, Vec<f64>);

impl StaticBlocks {
    /// Computes the blocks for the pieces flagged in `static_pieces` (their nodes are the
    /// static field points).
    pub fn compute(
        geom: &Geometry,
        wall: Wall,
        q: &QuadratureOptions,
        static_pieces: &[bool],
    ) -> Self {
        let n = geom.n_nodes();
        let mut static_node = vec![false; n];
        for (p, piece) in geom.pieces.iter().enumerate() {
            if static_pieces[p] {
                for j in 0..piece.len() {
                    static_node[piece.node(j)] = true;
                }
            }
        }
        let rows = (0..n)
            .into_par_iter()
            .map(|i| {
                static_node[i].then(|| {
                    geom.pieces
                        .iter()
                        .enumerate()
                        .map(|(p, piece)| {
                            static_pieces[p].then(|| {
                                piece_row(piece, Field::Node(i), (geom.r[i], geom.z[i]), wall, q)
                            })
                        })
                        .collect()
                })
            })
            .collect();
        StaticBlocks { rows }
    }

    fn get(&self, i: usize, p: usize) -> Option<&(Vec<f64>, Vec<f64>)> {
        self.rows.get(i)?.as_ref()?.get(p)?.as_ref()
    }
}

/// One row of the operators for the field point `x0`: (H row over nodes, G rows per piece),
/// without the free term.
fn row(
    geom: &Geometry,
    field: Field,
    x0: (f64, f64),
    wall: Wall,
    q: &QuadratureOptions,
    cache: Option<&StaticBlocks>,
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let mut h_row = vec![0.0; geom.n_nodes()];
    let mut g_rows = Vec::with_capacity(geom.pieces.len());
    for (p, piece) in geom.pieces.iter().enumerate() {
        let cached = match (field, cache) {
            (Field::Node(i), Some(c)) => c.get(i, p),
            _ => None,
        };
        let (h_val, g_val) = match cached {
            Some((h, g)) => (h.clone(), g.clone()),
            None => piece_row(piece, field, x0, wall, q),
        };
        for (j, v) in h_val.iter().enumerate() {
            h_row[piece.node(j)] += v;
        }
        g_rows.push(g_val);
    }
    (h_row, g_rows)
}

/// Assembles the operators collocated at every node (rows in parallel), reusing `cache` for
/// the blocks between static surfaces.
pub fn assemble(
    geom: &Geometry,
    wall: Wall,
    q: &QuadratureOptions,
    cache: Option<&StaticBlocks>,
) -> Operators {
    let n = geom.n_nodes();
    let rows: Vec<(Vec<f64>, Vec<Vec<f64>>)> = (0..n)
        .into_par_iter()
        .map(|i| {
            let (mut h, g) = row(geom, Field::Node(i), (geom.r[i], geom.z[i]), wall, q, cache);
            let c = 4.0 * PI + h.iter().sum::<f64>();
            h[i] -= c;
            (h, g)
        })
        .collect();
    let mut h = Vec::with_capacity(n * n);
    let mut g: Vec<Vec<f64>> = geom
        .pieces
        .iter()
        .map(|p| Vec::with_capacity(n * p.len()))
        .collect();
    for (hr, gr) in rows {
        h.extend_from_slice(&hr);
        for (p, v) in gr.into_iter().enumerate() {
            g[p].extend_from_slice(&v);
        }
    }
    Operators { n, h, g }
}

/// Potential at a point of the liquid from the boundary data (4 pi phi = H phi - G psi).
pub fn potential_at(
    geom: &Geometry,
    wall: Wall,
    q: &QuadratureOptions,
    x0: (f64, f64),
    phi: &[f64],
    psi: &[Vec<f64>],
) -> f64 {
    let (h, g) = row(geom, Field::Point, x0, wall, q, None);
    let mut v: f64 = h.iter().zip(phi).map(|(a, b)| a * b).sum();
    for (gp, sp) in g.iter().zip(psi) {
        v -= gp.iter().zip(sp).map(|(a, b)| a * b).sum::<f64>();
    }
    v / (4.0 * PI)
}

/// Errors of the linear solve.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// The factorisation met a zero or non-finite pivot.
    #[error("the boundary-element system is singular or not finite (a surface may intersect another or itself)")]
    NotFinite,
}

/// The LU-factorised mixed Dirichlet/Neumann system, reusable for any right-hand side (the
/// potential, its time derivative, unit body accelerations for added mass).
pub struct MixedSystem {
    lu: PartialPivLu<f64>,
    kinds: Vec<BoundaryKind>,
    /// Piece index of each Dirichlet node (Dirichlet surfaces are single pieces) and its local
    /// index.
    dirichlet_piece: Vec<Option<(usize, usize)>>,
}

impl MixedSystem {
    /// Unknown j is psi_j on Dirichlet nodes and phi_j on Neumann nodes.
    pub fn new(ops: &Operators, geom: &Geometry, topology: &Topology) -> Self {
        let n = ops.n;
        let kinds = topology.node_kinds();
        let mut dirichlet_piece = vec![None; n];
        for (p, piece) in geom.pieces.iter().enumerate() {
            if topology.surfaces[piece.surface].kind == BoundaryKind::Dirichlet {
                for j in 0..piece.len() {
                    dirichlet_piece[piece.node(j)] = Some((p, j));
                }
            }
        }
        let a = Mat::<f64>::from_fn(n, n, |i, j| match dirichlet_piece[j] {
            Some((p, l)) => ops.g[p][i * geom.pieces[p].len() + l],
            None => -ops.h[i * n + j],
        });
        MixedSystem {
            lu: a.partial_piv_lu(),
            kinds,
            dirichlet_piece,
        }
    }

    /// Solves for the unknown half of the data. `phi` holds the known potential on Dirichlet
    /// nodes (other entries ignored) and receives the potential on Neumann nodes; `psi[p]`
    /// holds the known normal velocity on Neumann pieces and receives it on Dirichlet pieces.
    pub fn solve(
        &self,
        ops: &Operators,
        geom: &Geometry,
        phi: &mut [f64],
        psi: &mut [Vec<f64>],
    ) -> Result<(), SolveError> {
        let n = ops.n;
        let mut rhs = Mat::<f64>::zeros(n, 1);
        for i in 0..n {
            let hrow = &ops.h[i * n..(i + 1) * n];
            let mut v = 0.0;
            for j in 0..n {
                if self.kinds[j] == BoundaryKind::Dirichlet {
                    v += hrow[j] * phi[j];
                }
            }
            for (p, piece) in geom.pieces.iter().enumerate() {
                let np = piece.len();
                if self.kinds[piece.first] == BoundaryKind::Neumann {
                    let grow = &ops.g[p][i * np..(i + 1) * np];
                    v -= grow.iter().zip(&psi[p]).map(|(a, b)| a * b).sum::<f64>();
                }
            }
            rhs[(i, 0)] = v;
        }
        self.lu.solve_in_place(&mut rhs);
        for j in 0..n {
            let x = rhs[(j, 0)];
            if !x.is_finite() {
                return Err(SolveError::NotFinite);
            }
            match self.dirichlet_piece[j] {
                Some((p, l)) => psi[p][l] = x,
                None => phi[j] = x,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{BoundaryKind, Geometry, Topology};
    use approx::assert_relative_eq;

    fn sphere(n_seg: usize, kind: BoundaryKind, zc: f64) -> (Topology, Geometry, Vec<f64>) {
        let mut t = Topology::default();
        t.push_surface("s", kind, n_seg + 1, &[]);
        let th: Vec<f64> = (0..=n_seg).map(|i| PI * i as f64 / n_seg as f64).collect();
        let r: Vec<f64> = th
            .iter()
            .map(|a| if *a == 0.0 || *a == PI { 0.0 } else { a.sin() })
            .collect();
        let z: Vec<f64> = th.iter().map(|a| zc + a.cos()).collect();
        let g = Geometry::new(&t, &r, &z, 6).unwrap();
        (t, g, th)
    }

    #[test]
    fn dirichlet_monopole_and_dipole_on_a_sphere() {
        for n_seg in [16, 32] {
            let (t, g, th) = sphere(n_seg, BoundaryKind::Dirichlet, 0.0);
            let q = QuadratureOptions::default();
            let ops = assemble(&g, Wall::None, &q, None);
            let sys = MixedSystem::new(&ops, &g, &t);
            let mut phi = vec![1.0; n_seg + 1];
            let mut psi = vec![vec![0.0; n_seg + 1]];
            sys.solve(&ops, &g, &mut phi, &mut psi).unwrap();
            // fourth-order discretisation error: 4.2e-6 at 16 segments, 2.6e-7 at 32
            let tol = if n_seg == 16 { 1e-5 } else { 1e-6 };
            for v in &psi[0] {
                assert_relative_eq!(*v, -1.0, epsilon = tol);
            }
            let mut phi: Vec<f64> = th.iter().map(|a| a.cos()).collect();
            sys.solve(&ops, &g, &mut phi, &mut psi).unwrap();
            for (v, a) in psi[0].iter().zip(&th) {
                assert_relative_eq!(*v, -2.0 * a.cos(), epsilon = 4.0 * tol);
            }
        }
    }

    #[test]
    fn neumann_translating_sphere_and_interior_potential() {
        let n_seg = 24;
        let (t, g, th) = sphere(n_seg, BoundaryKind::Neumann, 0.0);
        let q = QuadratureOptions::default();
        let ops = assemble(&g, Wall::None, &q, None);
        let sys = MixedSystem::new(&ops, &g, &t);
        let mut phi = vec![0.0; n_seg + 1];
        let mut psi = vec![th.iter().map(|a| a.cos()).collect::<Vec<f64>>()];
        sys.solve(&ops, &g, &mut phi, &mut psi).unwrap();
        for (v, a) in phi.iter().zip(&th) {
            assert_relative_eq!(*v, -0.5 * a.cos(), epsilon = 2e-6);
        }
        // the field at (r, z) = (1, 1.5): phi = -cos / (2 rho^2)
        let (r0, z0) = (1.0_f64, 1.5_f64);
        let rho = r0.hypot(z0);
        let v = potential_at(&g, Wall::None, &q, (r0, z0), &phi, &psi);
        assert_relative_eq!(v, -0.5 * (z0 / rho) / (rho * rho), max_relative = 1e-5);
    }

    #[test]
    fn image_wall_equals_explicit_mirror_sphere() {
        // Sphere at z = 2 above the wall, monopole data: the image kernel must give the same
        // result as a two-sphere problem without the wall (the mirror sphere carrying the same
        // potential).
        let n_seg = 24;
        let (t1, g1, _) = sphere(n_seg, BoundaryKind::Dirichlet, 2.0);
        let q = QuadratureOptions::default();
        let ops = assemble(&g1, Wall::PlaneZ0, &q, None);
        let sys = MixedSystem::new(&ops, &g1, &t1);
        let mut phi = vec![1.0; n_seg + 1];
        let mut psi = vec![vec![0.0; n_seg + 1]];
        sys.solve(&ops, &g1, &mut phi, &mut psi).unwrap();

        let mut t2 = Topology::default();
        t2.push_surface("a", BoundaryKind::Dirichlet, n_seg + 1, &[]);
        t2.push_surface("b", BoundaryKind::Dirichlet, n_seg + 1, &[]);
        let th: Vec<f64> = (0..=n_seg).map(|i| PI * i as f64 / n_seg as f64).collect();
        let mut r: Vec<f64> = th
            .iter()
            .map(|a| if *a == 0.0 || *a == PI { 0.0 } else { a.sin() })
            .collect();
        let mut z: Vec<f64> = th.iter().map(|a| 2.0 + a.cos()).collect();
        r.extend(r.clone());
        z.extend(th.iter().map(|a| -2.0 + a.cos()));
        let g2 = Geometry::new(&t2, &r, &z, 6).unwrap();
        let ops2 = assemble(&g2, Wall::None, &q, None);
        let sys2 = MixedSystem::new(&ops2, &g2, &t2);
        let mut phi2 = vec![1.0; 2 * (n_seg + 1)];
        let mut psi2 = vec![vec![0.0; n_seg + 1]; 2];
        sys2.solve(&ops2, &g2, &mut phi2, &mut psi2).unwrap();
        for (a, b) in psi[0].iter().zip(&psi2[0]) {
            assert_relative_eq!(*a, *b, max_relative = 1e-9);
        }
    }
}
#[cfg(test)]
mod convergence {
    use super::*;
    use crate::mesh::{BoundaryKind, Geometry, Topology};

    /// Max error of psi for the monopole phi = 1 on the unit sphere (exact psi = -1).
    fn monopole_error(n_seg: usize) -> f64 {
        let mut t = Topology::default();
        t.push_surface("s", BoundaryKind::Dirichlet, n_seg + 1, &[]);
        let th: Vec<f64> = (0..=n_seg).map(|i| PI * i as f64 / n_seg as f64).collect();
        let r: Vec<f64> = th
            .iter()
            .enumerate()
            .map(|(i, a)| if i == 0 || i == n_seg { 0.0 } else { a.sin() })
            .collect();
        let z: Vec<f64> = th.iter().map(|a| a.cos()).collect();
        let g = Geometry::new(&t, &r, &z, 6).unwrap();
        let q = QuadratureOptions::default();
        let ops = assemble(&g, Wall::None, &q, None);
        let sys = MixedSystem::new(&ops, &g, &t);
        let mut phi = vec![1.0; n_seg + 1];
        let mut psi = vec![vec![0.0; n_seg + 1]];
        sys.solve(&ops, &g, &mut phi, &mut psi).unwrap();
        psi[0].iter().map(|v| (v + 1.0).abs()).fold(0.0, f64::max)
    }

    /// Splines of geometry and data with singular quadrature converged: fourth order.
    #[test]
    fn fourth_order_convergence_of_the_sphere_monopole() {
        let e: Vec<f64> = [16, 32, 64].iter().map(|&n| monopole_error(n)).collect();
        for w in e.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(order > 3.7, "errors {e:?}");
        }
        assert!(e[1] < 1e-6, "errors {e:?}");
    }
}
