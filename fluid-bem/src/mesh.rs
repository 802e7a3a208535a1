//! Meridian surfaces: the bubble and the bodies as chains of spline pieces through nodes.
//!
//! Nodes are numbered globally, surface by surface, from the top axis point down to the bottom
//! axis point, so that the liquid lies to the left of the direction of travel in the (r, z)
//! plane and the normal `n = (-z', r') / |x'|` points into the liquid. A surface is one or more
//! pieces; consecutive pieces share their corner node (the potential is continuous there, the
//! normal and the normal velocity are not).

use crate::kernels::SourcePoint;
use crate::quadrature::cached_legendre;
use crate::spline::{self, CardinalSpline, EndCondition};

/// Distance from the point `p` to the segment from `a` to `b` in the (r, z) plane.
pub fn point_segment_distance(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dz) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dz * dz;
    let t = if l2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dz) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a.0 + t * dx - p.0).powi(2) + (a.1 + t * dz - p.1).powi(2)).sqrt()
}

/// What the time stepping cannot go through on a bubble meridian, if it shows: a fold (two
/// neighbouring nodes closer than 2 % of the mean node spacing: a cusp forming) or a pinch
/// (two nodes at least three apart along the meridian, or a node and its mirror image across
/// the axis, closer than 10 % of the mean spacing: the surface about to touch itself, as when
/// the bubble splits). `r`, `z`: the nodes from the top axis point to the bottom one, in R_max.
/// For an error message when the steps have collapsed; `None` when neither shows.
pub fn meridian_defect(r: &[f64], z: &[f64]) -> Option<String> {
    let n = r.len().min(z.len());
    if n < 3 {
        return None;
    }
    let dist = |i: usize, j: usize| (r[i] - r[j]).hypot(z[i] - z[j]);
    let mean = (1..n).map(|i| dist(i - 1, i)).sum::<f64>() / (n - 1) as f64;
    if mean.is_nan() || mean <= 0.0 {
        return None;
    }
    let (fold, k) = (1..n)
        .map(|i| (dist(i - 1, i), i - 1))
        .min_by(|a, b| a.0.total_cmp(&b.0))?;
    if fold < 0.02 * mean {
        return Some(format!(
            "the bubble surface is folding: its nodes {k} and {} are {fold:.2e} R_max apart, against a mean spacing of {mean:.2e} R_max (a cusp forming)",
            k + 1
        ));
    }
    let mut pinch: Option<(f64, usize, usize)> = None;
    let mut closer = |d: f64, i: usize, j: usize| {
        if pinch.is_none_or(|p| d < p.0) {
            pinch = Some((d, i, j));
        }
    };
    for i in 0..n {
        for j in i + 3..n {
            closer(dist(i, j), i, j);
        }
        if i >= 2 && i + 2 < n {
            closer(2.0 * r[i].abs(), i, i);
        }
    }
    let (d, i, j) = pinch?;
    (d < 0.1 * mean).then(|| {
        let across = if i == j {
            format!("its node {i} is {d:.2e} R_max from its mirror image across the axis")
        } else {
            format!("its nodes {i} and {j} are {d:.2e} R_max apart")
        };
        format!(
            "the bubble surface is pinching: {across}, against a mean spacing of {mean:.2e} R_max (the bubble about to split or touch itself)"
        )
    })
}

/// How a piece ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EndType {
    /// On the symmetry axis (r = 0): r is odd and everything else even about it.
    Axis,
    /// A corner of the meridian (a plate edge).
    Corner,
}

/// Which datum the boundary integral equation takes as known on a surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoundaryKind {
    /// Potential known (bubble surface), normal velocity solved for.
    Dirichlet,
    /// Normal velocity known (wetted surface of a body), potential solved for.
    Neumann,
}

/// One spline piece of a surface: its nodes and how its two ends are treated.
#[derive(Clone, Debug, PartialEq)]
pub struct PieceSpec {
    /// First global node id.
    pub first: usize,
    /// Last global node id (inclusive; the ids are contiguous).
    pub last: usize,
    /// How the piece starts and ends (axis point or corner).
    pub ends: [EndType; 2],
}

/// One surface of the meridian (the bubble or a body): its nodes and pieces.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceSpec {
    /// Name for messages ("bubble" or the body's name).
    pub name: String,
    /// Which datum the boundary integral equation takes as known on it.
    pub kind: BoundaryKind,
    /// First global node id.
    pub first: usize,
    /// Last global node id (inclusive).
    pub last: usize,
    /// Its pieces, from the top axis point down, split at the corners.
    pub pieces: Vec<PieceSpec>,
}

/// The node numbering and piece structure; fixed between redistributions.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Topology {
    /// The surfaces, bubble first, in global node order.
    pub surfaces: Vec<SurfaceSpec>,
    /// Nodes of all surfaces.
    pub n_nodes: usize,
}

impl Topology {
    /// Appends a surface of `n_nodes` nodes; `corners` are surface-local node indices that
    /// split it into pieces. The first and last nodes are on the axis.
    pub fn push_surface(
        &mut self,
        name: &str,
        kind: BoundaryKind,
        n_nodes: usize,
        corners: &[usize],
    ) -> usize {
        assert!(n_nodes >= 3, "a surface needs at least three nodes");
        let first = self.n_nodes;
        let last = first + n_nodes - 1;
        let mut cuts: Vec<usize> = vec![0];
        cuts.extend(
            corners
                .iter()
                .copied()
                .filter(|&c| c > 0 && c < n_nodes - 1),
        );
        cuts.push(n_nodes - 1);
        cuts.dedup();
        let pieces = cuts
            .windows(2)
            .map(|w| PieceSpec {
                first: first + w[0],
                last: first + w[1],
                ends: [
                    if w[0] == 0 {
                        EndType::Axis
                    } else {
                        EndType::Corner
                    },
                    if w[1] == n_nodes - 1 {
                        EndType::Axis
                    } else {
                        EndType::Corner
                    },
                ],
            })
            .collect();
        self.surfaces.push(SurfaceSpec {
            name: name.to_string(),
            kind,
            first,
            last,
            pieces,
        });
        self.n_nodes += n_nodes;
        self.surfaces.len() - 1
    }

    /// Boundary kind of every node.
    pub fn node_kinds(&self) -> Vec<BoundaryKind> {
        let mut k = vec![BoundaryKind::Neumann; self.n_nodes];
        for s in &self.surfaces {
            for v in &mut k[s.first..=s.last] {
                *v = s.kind;
            }
        }
        k
    }
}

/// A precomputed regular quadrature point of a segment.
#[derive(Clone, Copy, Debug)]
pub struct QuadPoint {
    /// Position and unit normal at the point, R_max.
    pub src: SourcePoint,
    /// Gauss weight times |dx/dxi| times the segment's parameter length.
    pub w: f64,
    /// Spline shape weights (f_k, f_k+1, M_k, M_k+1) at the point.
    pub shape: [f64; 4],
}

/// One spline piece evaluated for the current node positions.
#[derive(Clone, Debug)]
pub struct Piece {
    /// Index of its surface in the topology.
    pub surface: usize,
    /// Global id of its first node.
    pub first: usize,
    /// How it starts and ends (axis point or corner).
    pub ends: [EndType; 2],
    /// Spline basis for functions odd about an axis end (r).
    pub odd: CardinalSpline,
    /// Spline basis for functions even about an axis end (z, potential, normal velocity).
    pub even: CardinalSpline,
    /// Radial coordinates of its nodes, R_max.
    pub r: Vec<f64>,
    /// Axial coordinates of its nodes, R_max.
    pub z: Vec<f64>,
    /// Spline second derivatives of r at its nodes (odd basis), R_max per unit parameter squared.
    pub mr: Vec<f64>,
    /// Spline second derivatives of z at its nodes (even basis), R_max per unit parameter squared.
    pub mz: Vec<f64>,
    /// Regular quadrature points per segment.
    pub quad: Vec<Vec<QuadPoint>>,
    /// Start, middle and end point of each segment (for the near-field test).
    pub outline: Vec<[(f64, f64); 3]>,
}

fn end_condition(end: EndType, odd: bool) -> EndCondition {
    match (end, odd) {
        (EndType::Axis, true) => EndCondition::Natural,
        (EndType::Axis, false) => EndCondition::ZeroSlope,
        (EndType::Corner, _) => EndCondition::ParabolicRunout,
    }
}

impl Piece {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.r.len()
    }

    /// True if the piece has no nodes.
    pub fn is_empty(&self) -> bool {
        self.r.is_empty()
    }

    /// Number of segments (nodes less one).
    pub fn segments(&self) -> usize {
        self.r.len() - 1
    }

    /// Global node id of local node j.
    #[inline]
    pub fn node(&self, j: usize) -> usize {
        self.first + j
    }

    /// Source point and |dx/dxi| at local coordinate t of segment k.
    #[inline]
    pub fn point(&self, k: usize, t: f64) -> (SourcePoint, f64) {
        let h = self.even.h(k);
        let (r, dr, _) = spline::eval(&self.r, &self.mr, k, t, h);
        let (z, dz, _) = spline::eval(&self.z, &self.mz, k, t, h);
        let j = (dr * dr + dz * dz).sqrt();
        (
            SourcePoint {
                r,
                z,
                nr: -dz / j,
                nz: dr / j,
            },
            j,
        )
    }

    /// Position, unit tangent (direction of travel), unit normal and meridional curvature at
    /// local node j (one-sided at the piece ends).
    pub fn node_frame(&self, j: usize) -> NodeFrame {
        let (k, t) = if j + 1 < self.len() {
            (j, 0.0)
        } else {
            (j - 1, 1.0)
        };
        let h = self.even.h(k);
        let (_, dr, ddr) = spline::eval(&self.r, &self.mr, k, t, h);
        let (_, dz, ddz) = spline::eval(&self.z, &self.mz, k, t, h);
        let jac = (dr * dr + dz * dz).sqrt();
        let kappa = (dz * ddr - dr * ddz) / jac.powi(3);
        NodeFrame {
            r: self.r[j],
            z: self.z[j],
            tr: dr / jac,
            tz: dz / jac,
            nr: -dz / jac,
            nz: dr / jac,
            jacobian: jac,
            meridional_curvature: kappa,
        }
    }

    /// Derivative along the arc length of a nodal function `f` (even about axis ends) at
    /// local node j, and its second arc-length derivative.
    pub fn arc_derivatives(&self, f: &[f64], m: &[f64], j: usize) -> (f64, f64) {
        let (k, t) = if j + 1 < self.len() {
            (j, 0.0)
        } else {
            (j - 1, 1.0)
        };
        let h = self.even.h(k);
        let (_, df, ddf) = spline::eval(f, m, k, t, h);
        let (_, dr, ddr) = spline::eval(&self.r, &self.mr, k, t, h);
        let (_, dz, ddz) = spline::eval(&self.z, &self.mz, k, t, h);
        let jac = (dr * dr + dz * dz).sqrt();
        let djac = (dr * ddr + dz * ddz) / jac;
        // d/ds = (1/J) d/dxi;  d2/ds2 = (f'' J - f' J') / J^3
        (df / jac, (ddf * jac - df * djac) / jac.powi(3))
    }

    /// Meridional curvature at local coordinate t of segment k (positive for a sphere seen
    /// from outside, 1/R).
    pub fn curvature_at(&self, k: usize, t: f64) -> f64 {
        let h = self.even.h(k);
        let (_, dr, ddr) = spline::eval(&self.r, &self.mr, k, t, h);
        let (_, dz, ddz) = spline::eval(&self.z, &self.mz, k, t, h);
        (dz * ddr - dr * ddz) / (dr * dr + dz * dz).powf(1.5)
    }

    /// Integral over the piece of `f(point, |dx/dxi|) dxi` by Gauss-Legendre with `n` points
    /// per segment.
    pub fn integrate<F: FnMut(SourcePoint, f64, usize, f64) -> f64>(
        &self,
        n: usize,
        mut f: F,
    ) -> f64 {
        let rule = cached_legendre(n);
        let mut sum = 0.0;
        for k in 0..self.segments() {
            let h = self.even.h(k);
            for (t, w) in rule.nodes.iter().zip(&rule.weights) {
                let (p, jac) = self.point(k, *t);
                sum += w * h * f(p, jac, k, *t);
            }
        }
        sum
    }
}

/// Local geometry at a node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeFrame {
    /// Radial coordinate, R_max.
    pub r: f64,
    /// Axial coordinate, R_max.
    pub z: f64,
    /// Radial component of the unit tangent (direction of travel).
    pub tr: f64,
    /// Axial component of the unit tangent.
    pub tz: f64,
    /// Radial component of the unit normal (into the liquid).
    pub nr: f64,
    /// Axial component of the unit normal.
    pub nz: f64,
    /// |dx/dxi|: arc length per unit spline parameter, R_max.
    pub jacobian: f64,
    /// Curvature of the meridian, positive for a sphere seen from outside (1/R).
    pub meridional_curvature: f64,
}

/// All pieces for the current node positions.
#[derive(Clone, Debug)]
pub struct Geometry {
    /// The pieces of every surface, in global node order.
    pub pieces: Vec<Piece>,
    /// Radial coordinates of all nodes, R_max.
    pub r: Vec<f64>,
    /// Axial coordinates of all nodes, R_max.
    pub z: Vec<f64>,
}

/// Error from an impossible meridian (coincident nodes, NaN coordinates).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// Two consecutive nodes of a surface coincide, or one is not finite.
    #[error(
        "surface '{surface}': nodes {a} and {b} coincide or are not finite (r = {r}, z = {z})"
    )]
    DegenerateSegment {
        /// The surface's name.
        surface: String,
        /// Global id of the first node.
        a: usize,
        /// Global id of the second node.
        b: usize,
        /// Radial coordinate of node `b`, R_max.
        r: f64,
        /// Axial coordinate of node `b`, R_max.
        z: f64,
    },
}

impl Geometry {
    /// Builds splines and regular quadrature points (`regular_points` per segment).
    pub fn new(
        topology: &Topology,
        r: &[f64],
        z: &[f64],
        regular_points: usize,
    ) -> Result<Self, GeometryError> {
        assert_eq!(r.len(), topology.n_nodes);
        assert_eq!(z.len(), topology.n_nodes);
        let rule = cached_legendre(regular_points);
        let mut pieces = Vec::new();
        for (si, s) in topology.surfaces.iter().enumerate() {
            for p in &s.pieces {
                let pr = r[p.first..=p.last].to_vec();
                let pz = z[p.first..=p.last].to_vec();
                let mut knots = Vec::with_capacity(pr.len());
                knots.push(0.0);
                for j in 1..pr.len() {
                    let d = ((pr[j] - pr[j - 1]).powi(2) + (pz[j] - pz[j - 1]).powi(2)).sqrt();
                    if !(d > 0.0 && d.is_finite()) {
                        return Err(GeometryError::DegenerateSegment {
                            surface: s.name.clone(),
                            a: p.first + j - 1,
                            b: p.first + j,
                            r: pr[j],
                            z: pz[j],
                        });
                    }
                    knots.push(knots[j - 1] + d);
                }
                let odd = CardinalSpline::new(
                    &knots,
                    end_condition(p.ends[0], true),
                    end_condition(p.ends[1], true),
                );
                let even = CardinalSpline::new(
                    &knots,
                    end_condition(p.ends[0], false),
                    end_condition(p.ends[1], false),
                );
                let mr = odd.second_derivatives(&pr);
                let mz = even.second_derivatives(&pz);
                let mut piece = Piece {
                    surface: si,
                    first: p.first,
                    ends: p.ends,
                    odd,
                    even,
                    r: pr,
                    z: pz,
                    mr,
                    mz,
                    quad: Vec::new(),
                    outline: Vec::new(),
                };
                piece.outline = (0..piece.segments())
                    .map(|k| {
                        let at = |t: f64| {
                            let (p, _) = piece.point(k, t);
                            (p.r, p.z)
                        };
                        [at(0.0), at(0.5), at(1.0)]
                    })
                    .collect();
                piece.quad = (0..piece.segments())
                    .map(|k| {
                        let h = piece.even.h(k);
                        rule.nodes
                            .iter()
                            .zip(&rule.weights)
                            .map(|(&t, &w)| {
                                let (src, jac) = piece.point(k, t);
                                QuadPoint {
                                    src,
                                    w: w * jac * h,
                                    shape: spline::value_weights(t, h),
                                }
                            })
                            .collect()
                    })
                    .collect();
                pieces.push(piece);
            }
        }
        Ok(Geometry {
            pieces,
            r: r.to_vec(),
            z: z.to_vec(),
        })
    }

    /// Number of nodes of all surfaces.
    pub fn n_nodes(&self) -> usize {
        self.r.len()
    }

    /// Pieces of surface `s`.
    pub fn surface_pieces(&self, s: usize) -> impl Iterator<Item = &Piece> {
        self.pieces.iter().filter(move |p| p.surface == s)
    }
}

#[cfg(test)]
mod tests {
    use super::meridian_defect;
    use std::f64::consts::PI;

    /// A meridian of `n` nodes from the top axis point down, at polar angles k pi / (n - 1),
    /// radius `radius(theta)`.
    fn meridian(n: usize, radius: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
        (0..n)
            .map(|k| {
                let theta = PI * k as f64 / (n - 1) as f64;
                let rho = radius(theta);
                (rho * theta.sin(), rho * theta.cos())
            })
            .unzip()
    }

    #[test]
    fn a_sphere_has_no_defect() {
        let (r, z) = meridian(25, |_| 1.0);
        assert_eq!(meridian_defect(&r, &z), None);
        assert_eq!(meridian_defect(&r[..2], &z[..2]), None);
    }

    #[test]
    fn neighbouring_nodes_on_top_of_each_other_are_a_fold() {
        let (mut r, mut z) = meridian(25, |_| 1.0);
        r[17] = r[16] + 1e-4;
        z[17] = z[16];
        let message = meridian_defect(&r, &z).expect("a fold");
        assert!(
            message.contains("folding") && message.contains("nodes 16 and 17"),
            "{message}"
        );
    }

    #[test]
    fn a_neck_near_the_axis_is_a_pinch() {
        // an hourglass: the waist at z = 0 (node 12) shrunk to r = 0.005 against a mean node
        // spacing of about 0.13
        let (r, z) = meridian(25, |theta| {
            1.0 - 0.995 * (-(theta.cos() / 0.15).powi(2)).exp()
        });
        let message = meridian_defect(&r, &z).expect("a pinch");
        assert!(
            message.contains("pinching") && message.contains("node 12 is"),
            "{message}"
        );
        // two far parts of the surface nearly touching: the bottom pole pushed up to the top
        let (r, mut z) = meridian(25, |_| 1.0);
        z[24] = z[0] - 1e-3;
        let message = meridian_defect(&r, &z).expect("a pinch");
        assert!(message.contains("nodes 0 and 24"), "{message}");
    }
}
