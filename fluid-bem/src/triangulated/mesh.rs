//! Triangulated surfaces: flat three-node triangles, oriented so that their normals point into
//! the liquid (out of the bubble, out of a body), and the generated sphere.
//!
//! The sphere is the octahedron's eight faces, each split into `level^2` triangles and
//! projected onto the sphere. Its edges lie in the three coordinate planes through the centre,
//! so the half, quarter and eighth of it that a symmetry plane keeps are made of the full
//! mesh's own triangles and nodes (the symmetric model and the full one solve the same
//! discrete problem).

use super::symmetry::Mirror;
use std::collections::HashMap;

/// A 3-vector.
pub type Vec3 = [f64; 3];

#[inline]
pub(crate) fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
pub(crate) fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline]
pub(crate) fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

#[inline]
pub(crate) fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
pub(crate) fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline]
pub(crate) fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}

/// A triangulated surface: nodes and counter-clockwise triangles (seen from the liquid).
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleMesh {
    /// Node positions, R_max.
    pub nodes: Vec<Vec3>,
    /// Node indices of each triangle, counter-clockwise seen from the liquid.
    pub triangles: Vec<[usize; 3]>,
}

/// Area, unit normal (into the liquid) and centroid of a flat triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Facet {
    /// Vertices.
    pub vertices: [Vec3; 3],
    /// Area.
    pub area: f64,
    /// Unit normal into the liquid.
    pub normal: Vec3,
}

impl Facet {
    /// The facet of three vertices (counter-clockwise seen from the liquid).
    pub fn new(vertices: [Vec3; 3]) -> Self {
        let c = cross(sub(vertices[1], vertices[0]), sub(vertices[2], vertices[0]));
        let twice_area = norm(c);
        Facet {
            vertices,
            area: 0.5 * twice_area,
            normal: scale(c, 1.0 / twice_area),
        }
    }

    /// The centroid.
    pub fn centroid(&self) -> Vec3 {
        let [a, b, c] = self.vertices;
        scale(add(add(a, b), c), 1.0 / 3.0)
    }

    /// The longest edge.
    pub fn diameter(&self) -> f64 {
        let [a, b, c] = self.vertices;
        norm(sub(a, b)).max(norm(sub(b, c))).max(norm(sub(c, a)))
    }
}

impl TriangleMesh {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the mesh has no node.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The facet of triangle `t` with the nodes at `positions`.
    pub fn facet(&self, positions: &[Vec3], t: usize) -> Facet {
        let [a, b, c] = self.triangles[t];
        Facet::new([positions[a], positions[b], positions[c]])
    }

    /// For each node, the triangles it belongs to.
    pub fn node_triangles(&self) -> Vec<Vec<usize>> {
        let mut out = vec![Vec::new(); self.nodes.len()];
        for (t, tri) in self.triangles.iter().enumerate() {
            for &v in tri {
                out[v].push(t);
            }
        }
        out
    }

    /// For each node, its neighbours along the edges (sorted).
    pub fn node_neighbours(&self) -> Vec<Vec<usize>> {
        let mut out = vec![Vec::new(); self.nodes.len()];
        for tri in &self.triangles {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                out[a].push(b);
                out[b].push(a);
            }
        }
        for list in &mut out {
            list.sort_unstable();
            list.dedup();
        }
        out
    }

    /// The sphere of radius `radius` about `center` from the octahedron's faces split into
    /// `level^2` triangles each (`4 level^2 + 2` nodes), cut by `mirrors` (planes through the
    /// centre): the part at or above every plane is kept.
    ///
    /// # Panics
    /// If `level` is zero or a mirror does not pass through the centre.
    pub fn octahedral_sphere(level: usize, radius: f64, center: Vec3, mirrors: &[Mirror]) -> Self {
        assert!(level > 0, "an octahedral sphere needs level >= 1");
        for m in mirrors {
            assert!(
                m.offset == center[m.axis.index()],
                "a symmetry plane of the bubble passes through its centre"
            );
        }
        let n = level as i64;
        let mut index: HashMap<[i64; 3], usize> = HashMap::new();
        let mut lattice: Vec<[i64; 3]> = Vec::new();
        let mut triangles = Vec::new();
        let mut node = |p: [i64; 3], lattice: &mut Vec<[i64; 3]>| -> usize {
            *index.entry(p).or_insert_with(|| {
                lattice.push(p);
                lattice.len() - 1
            })
        };
        for sx in [1i64, -1] {
            for sy in [1i64, -1] {
                for sz in [1i64, -1] {
                    // corners a = sx e_x, b = sy e_y, c = sz e_z; (a, b, c) is counter-clockwise
                    // from outside when sx sy sz > 0
                    let ccw = sx * sy * sz > 0;
                    let at = |i: i64, j: i64| -> [i64; 3] { [sx * i, sy * j, sz * (n - i - j)] };
                    for i in 0..n {
                        for j in 0..(n - i) {
                            let mut tris = vec![[at(i, j), at(i + 1, j), at(i, j + 1)]];
                            if i + j + 1 < n {
                                tris.push([at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
                            }
                            for [p, q, r] in tris {
                                let kept = mirrors.iter().all(|m| {
                                    let c = m.axis.index();
                                    p[c] + q[c] + r[c] >= 0
                                });
                                if !kept {
                                    continue;
                                }
                                let (a, b, c) = (
                                    node(p, &mut lattice),
                                    node(q, &mut lattice),
                                    node(r, &mut lattice),
                                );
                                triangles.push(if ccw { [a, b, c] } else { [a, c, b] });
                            }
                        }
                    }
                }
            }
        }
        let nodes = lattice
            .iter()
            .map(|p| {
                let w = |k: i64| {
                    (std::f64::consts::FRAC_PI_2 * k.abs() as f64 / n as f64).sin()
                        * k.signum() as f64
                };
                let v = [w(p[0]), w(p[1]), w(p[2])];
                let s = radius / norm(v);
                // lattice zeros stay exact zeros: the nodes on a symmetry plane lie on it
                add(center, scale(v, s))
            })
            .collect();
        TriangleMesh { nodes, triangles }
    }
}

impl TriangleMesh {
    /// The nodes of a sphere about `center` moved along their meridians toward the top pole:
    /// the polar angle `theta` from the top becomes `pi g(theta / pi)`, `g(s) = s (c + (1 - c)
    /// s)`, so the spacing at the top is `c` times the uniform one and at the bottom `2 - c`
    /// times (0 < c <= 1). The azimuth is kept: nodes on a vertical symmetry plane stay on it.
    ///
    /// # Panics
    /// If `c` is not in (0, 1].
    pub fn graded_toward_top(mut self, center: Vec3, c: f64) -> Self {
        assert!(c > 0.0 && c <= 1.0, "the top spacing ratio is in (0, 1]");
        for p in &mut self.nodes {
            let d = sub(*p, center);
            let r = norm(d);
            let horizontal = d[0].hypot(d[1]);
            let theta = horizontal.atan2(d[2]);
            let s = theta / std::f64::consts::PI;
            let mapped = std::f64::consts::PI * s * (c + (1.0 - c) * s);
            let (sin, cos) = mapped.sin_cos();
            let scale_h = if horizontal > 0.0 {
                r * sin / horizontal
            } else {
                0.0
            };
            // exact zeros stay zeros (a node on a symmetry plane keeps its zero coordinate)
            *p = add(center, [d[0] * scale_h, d[1] * scale_h, r * cos]);
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::super::operators::{flat_patches, volume_and_area};
    use super::super::symmetry::Axis;
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    #[test]
    fn the_octahedral_sphere_is_closed_oriented_and_converges_to_the_sphere_at_second_order() {
        let mut errors = Vec::new();
        for level in [4, 8, 16] {
            let m = TriangleMesh::octahedral_sphere(level, 1.0, [0.0, 0.0, 0.5], &[]);
            assert_eq!(m.len(), 4 * level * level + 2);
            assert_eq!(m.triangles.len(), 8 * level * level);
            // closed and consistently oriented: every directed edge appears once, and its
            // reverse once
            let mut edges = std::collections::HashSet::new();
            for t in &m.triangles {
                for k in 0..3 {
                    assert!(edges.insert((t[k], t[(k + 1) % 3])));
                }
            }
            for &(a, b) in &edges {
                assert!(edges.contains(&(b, a)));
            }
            for t in 0..m.triangles.len() {
                let f = m.facet(&m.nodes, t);
                let out = sub(f.centroid(), [0.0, 0.0, 0.5]);
                assert!(dot(out, f.normal) > 0.0, "normals point out of the sphere");
            }
            let (v, _) = volume_and_area(&flat_patches(&m, &m.nodes), &[]);
            errors.push((4.0 / 3.0 * PI - v) / (4.0 / 3.0 * PI));
        }
        // an inscribed polyhedron: the volume error falls by 4 per halving of the edge
        for w in errors.windows(2) {
            let rate = (w[0] / w[1]).log2();
            assert!((rate - 2.0).abs() < 0.1, "rate {rate}, errors {errors:?}");
        }
    }

    #[test]
    fn a_sphere_graded_toward_its_top_stays_on_the_sphere_and_its_planes() {
        let center = [0.0, 0.0, -2.0];
        let x = Mirror {
            axis: Axis::X,
            offset: 0.0,
        };
        let y = Mirror {
            axis: Axis::Y,
            offset: 0.0,
        };
        let uniform = TriangleMesh::octahedral_sphere(8, 3.0, center, &[x, y]);
        let graded = uniform.clone().graded_toward_top(center, 0.3);
        let polar = |p: Vec3| {
            let d = sub(p, center);
            d[0].hypot(d[1]).atan2(d[2])
        };
        for (u, g) in uniform.nodes.iter().zip(&graded.nodes) {
            assert_relative_eq!(norm(sub(*g, center)), 3.0, max_relative = 1e-12);
            // the azimuth is kept, so the nodes on the planes stay on them, exactly
            for c in 0..2 {
                assert!(u[c] != 0.0 || g[c] == 0.0);
            }
            let s = polar(*u) / PI;
            assert_relative_eq!(polar(*g), PI * s * (0.3 + 0.7 * s), epsilon = 1e-12);
        }
        // so the spacing along a meridian is g'(s) = 0.3 + 1.4 s of the uniform one: 0.3 at
        // the top, 1.7 at the bottom
    }

    #[test]
    fn the_parts_of_the_sphere_are_the_full_spheres_own_triangles_and_give_its_volume() {
        let center = [0.0, 0.0, 0.3];
        let full = TriangleMesh::octahedral_sphere(6, 0.7, center, &[]);
        let (v_full, _) = volume_and_area(&flat_patches(&full, &full.nodes), &[]);
        let x = Mirror {
            axis: Axis::X,
            offset: 0.0,
        };
        let y = Mirror {
            axis: Axis::Y,
            offset: 0.0,
        };
        let z = Mirror {
            axis: Axis::Z,
            offset: 0.3,
        };
        for (mirrors, parts) in [(vec![y], 2), (vec![x, y], 4), (vec![x, y, z], 8)] {
            let part = TriangleMesh::octahedral_sphere(6, 0.7, center, &mirrors);
            assert_eq!(part.triangles.len() * parts, full.triangles.len());
            for p in &part.nodes {
                assert!(
                    full.nodes.contains(p),
                    "a node of the part is a node of the sphere"
                );
            }
            let (v, _) = volume_and_area(&flat_patches(&part, &part.nodes), &mirrors);
            assert_relative_eq!(v, v_full, max_relative = 1e-13);
        }
    }
}
