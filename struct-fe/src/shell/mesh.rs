//! Shell meshes (nodes, nodal directors, 3- and 4-node cells, named node groups) and their
//! generators: rectangular and circular plates, cylindrical panels and cylinders (axis in any
//! direction), spherical shells with an optional polar hole, and any parametric surface
//! (`structured_surface`). Quadrilaterals, or triangles by splitting each quadrilateral
//! along its (0, 2) diagonal.

use super::{ShellError, ShellResult};
use std::collections::{BTreeMap, HashMap};
use std::f64::consts::PI;

type V3 = [f64; 3];

/// One shell cell: MITC4 quadrilateral or MITC3 triangle, nodes counter-clockwise about the
/// directors.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ShellCell {
    /// 4-node quadrilateral (MITC4).
    Quad([usize; 4]),
    /// 3-node triangle (MITC3).
    Tri([usize; 3]),
}

impl ShellCell {
    /// The cell's node indices.
    pub fn nodes(&self) -> &[usize] {
        match self {
            ShellCell::Quad(n) => n,
            ShellCell::Tri(n) => n,
        }
    }
}

/// Quadrilaterals, or triangles by splitting.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SplitKind {
    /// Quadrilaterals (MITC4).
    #[default]
    Quads,
    /// Each quadrilateral split along its (0, 2) diagonal into two triangles (MITC3).
    Triangles,
}

/// A shell mesh.
#[derive(Clone, Debug, Default)]
pub struct ShellMesh {
    /// Mid-surface node positions, m.
    pub nodes: Vec<V3>,
    /// Unit nodal directors (the exact surface normal from the generators).
    pub directors: Vec<V3>,
    /// Cells.
    pub cells: Vec<ShellCell>,
    /// Section index of each cell (into the model's sections).
    pub cell_sections: Vec<usize>,
    /// Named node groups (edges, points), node indices ascending.
    pub groups: BTreeMap<String, Vec<usize>>,
}

impl ShellMesh {
    /// A mesh from nodes and cells; `directors: None` averages the cells' normals at each
    /// node (area weighted). Every cell uses section 0.
    pub fn new(
        nodes: Vec<V3>,
        directors: Option<Vec<V3>>,
        cells: Vec<ShellCell>,
    ) -> ShellResult<Self> {
        let n = nodes.len();
        for (e, c) in cells.iter().enumerate() {
            for &k in c.nodes() {
                if k >= n {
                    return Err(ShellError::NodeOutOfRange {
                        element: e,
                        node: k,
                        node_count: n,
                    });
                }
            }
        }
        let directors = match directors {
            Some(d) => {
                if d.len() != n {
                    return Err(ShellError::InvalidGenerator(format!(
                        "{} directors for {n} nodes",
                        d.len()
                    )));
                }
                d
            }
            None => {
                let mut d = vec![[0.0; 3]; n];
                for c in &cells {
                    let ids = c.nodes();
                    let nn = if ids.len() == 4 {
                        cross(
                            sub(nodes[ids[2]], nodes[ids[0]]),
                            sub(nodes[ids[3]], nodes[ids[1]]),
                        )
                    } else {
                        cross(
                            sub(nodes[ids[1]], nodes[ids[0]]),
                            sub(nodes[ids[2]], nodes[ids[0]]),
                        )
                    };
                    for &k in ids {
                        for q in 0..3 {
                            d[k][q] += nn[q];
                        }
                    }
                }
                d
            }
        };
        let mut out = Vec::with_capacity(n);
        for (k, d) in directors.iter().enumerate() {
            let l = norm(*d);
            if !(l.is_finite() && l > 0.0) {
                return Err(ShellError::BadDirector {
                    node: k,
                    director: *d,
                });
            }
            out.push([d[0] / l, d[1] / l, d[2] / l]);
        }
        let cell_sections = vec![0; cells.len()];
        Ok(ShellMesh {
            nodes,
            directors: out,
            cells,
            cell_sections,
            groups: BTreeMap::new(),
        })
    }

    /// Nodes of a named group.
    pub fn group(&self, name: &str) -> ShellResult<&[usize]> {
        self.groups
            .get(name)
            .map(|v| v.as_slice())
            .ok_or_else(|| ShellError::MissingGroup {
                name: name.into(),
                available: self.groups.keys().cloned().collect::<Vec<_>>().join(", "),
            })
    }

    /// The node nearest to a point.
    pub fn nearest_node(&self, point: V3) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (k, x) in self.nodes.iter().enumerate() {
            let d = norm(sub(*x, point));
            if d < best.0 {
                best = (d, k);
            }
        }
        best.1
    }

    /// The nodes whose position satisfies `predicate` (a group built on the fly, e.g. a
    /// symmetry line).
    pub fn nodes_where(&self, predicate: impl Fn(V3) -> bool) -> Vec<usize> {
        (0..self.nodes.len())
            .filter(|&k| predicate(self.nodes[k]))
            .collect()
    }

    /// Mid-surface area (flat facets), m^2.
    pub fn area_m2(&self) -> f64 {
        self.cells
            .iter()
            .map(|c| {
                let ids = c.nodes();
                let x = |i: usize| self.nodes[ids[i]];
                if ids.len() == 4 {
                    0.5 * norm(cross(sub(x(2), x(0)), sub(x(3), x(1))))
                } else {
                    0.5 * norm(cross(sub(x(1), x(0)), sub(x(2), x(0))))
                }
            })
            .sum()
    }
}

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
fn unit(a: V3) -> ShellResult<V3> {
    let l = norm(a);
    if !(l.is_finite() && l > 0.0) {
        return Err(ShellError::InvalidGenerator(format!(
            "direction {a:?} is not a non-zero finite vector"
        )));
    }
    Ok([a[0] / l, a[1] / l, a[2] / l])
}

/// Builds a mesh node by node, merging coincident points (seams, poles).
struct Builder {
    nodes: Vec<V3>,
    directors: Vec<V3>,
    cells: Vec<ShellCell>,
    map: HashMap<[i64; 3], usize>,
    tol: f64,
    split: SplitKind,
}

impl Builder {
    fn new(size: f64, split: SplitKind) -> Self {
        Builder {
            nodes: Vec::new(),
            directors: Vec::new(),
            cells: Vec::new(),
            map: HashMap::new(),
            tol: 1e-9 * size,
            split,
        }
    }

    fn key(&self, p: V3) -> [i64; 3] {
        [
            (p[0] / self.tol).round() as i64,
            (p[1] / self.tol).round() as i64,
            (p[2] / self.tol).round() as i64,
        ]
    }

    fn add_point(&mut self, p: V3, director: V3) -> usize {
        let k = self.key(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(&i) = self.map.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                        return i;
                    }
                }
            }
        }
        let i = self.nodes.len();
        self.nodes.push(p);
        self.directors.push(director);
        self.map.insert(k, i);
        i
    }

    /// Adds a quadrilateral (possibly collapsed to a triangle), oriented about the directors.
    fn add_quad(&mut self, q: [usize; 4]) {
        let x = |i: usize| self.nodes[q[i]];
        let nn = cross(sub(x(2), x(0)), sub(x(3), x(1)));
        let d: V3 = (0..4).fold([0.0; 3], |acc, i| {
            let v = self.directors[q[i]];
            [acc[0] + v[0], acc[1] + v[1], acc[2] + v[2]]
        });
        let q = if dot(nn, d) < 0.0 {
            [q[0], q[3], q[2], q[1]]
        } else {
            q
        };
        let mut ids: Vec<usize> = Vec::with_capacity(4);
        for k in 0..4 {
            if q[k] != q[(k + 1) % 4] && !ids.contains(&q[k]) {
                ids.push(q[k]);
            }
        }
        match (ids.len(), self.split) {
            (4, SplitKind::Quads) => self
                .cells
                .push(ShellCell::Quad([ids[0], ids[1], ids[2], ids[3]])),
            (4, SplitKind::Triangles) => {
                self.cells.push(ShellCell::Tri([ids[0], ids[1], ids[2]]));
                self.cells.push(ShellCell::Tri([ids[0], ids[2], ids[3]]));
            }
            (3, _) => self.cells.push(ShellCell::Tri([ids[0], ids[1], ids[2]])),
            _ => {}
        }
    }

    fn finish(self, groups: BTreeMap<String, Vec<usize>>) -> ShellResult<ShellMesh> {
        let mut m = ShellMesh::new(self.nodes, Some(self.directors), self.cells)?;
        m.groups = groups;
        Ok(m)
    }
}

fn check_divisions(what: &str, n: usize) -> ShellResult<()> {
    if n == 0 {
        return Err(ShellError::InvalidGenerator(format!(
            "{what} must be at least 1"
        )));
    }
    Ok(())
}

fn check_length(what: &str, v: f64) -> ShellResult<()> {
    if !(v.is_finite() && v > 0.0) {
        return Err(ShellError::InvalidGenerator(format!(
            "{what} = {v:e} must be a positive finite number"
        )));
    }
    Ok(())
}

fn sorted(mut v: Vec<usize>) -> Vec<usize> {
    v.sort_unstable();
    v.dedup();
    v
}

/// A structured mesh of a parametric surface `(u, v) in [0, 1]^2 -> (point, director)` with
/// `nu x nv` divisions; coincident points (seams, poles) are merged and quadrilaterals that
/// collapse at a pole become triangles. Groups `u0`, `u1`, `v0`, `v1`: the nodes on the
/// parameter edges. `size_m` sets the merging tolerance (1e-9 of it).
pub fn structured_surface(
    nu: usize,
    nv: usize,
    size_m: f64,
    split: SplitKind,
    surface: impl Fn(f64, f64) -> (V3, V3),
) -> ShellResult<ShellMesh> {
    check_divisions("divisions along u", nu)?;
    check_divisions("divisions along v", nv)?;
    check_length("mesh size", size_m)?;
    let mut b = Builder::new(size_m, split);
    let mut id = vec![0usize; (nu + 1) * (nv + 1)];
    for j in 0..=nv {
        for i in 0..=nu {
            let (p, d) = surface(i as f64 / nu as f64, j as f64 / nv as f64);
            if !(p.iter().chain(d.iter()).all(|x| x.is_finite())) {
                return Err(ShellError::InvalidGenerator(format!(
                    "the surface is not finite at grid point ({i}, {j})"
                )));
            }
            id[j * (nu + 1) + i] = b.add_point(p, unit(d)?);
        }
    }
    for j in 0..nv {
        for i in 0..nu {
            let k = |a: usize, c: usize| id[c * (nu + 1) + a];
            b.add_quad([k(i, j), k(i + 1, j), k(i + 1, j + 1), k(i, j + 1)]);
        }
    }
    let mut groups = BTreeMap::new();
    groups.insert(
        "u0".into(),
        sorted((0..=nv).map(|j| id[j * (nu + 1)]).collect()),
    );
    groups.insert(
        "u1".into(),
        sorted((0..=nv).map(|j| id[j * (nu + 1) + nu]).collect()),
    );
    groups.insert("v0".into(), sorted((0..=nu).map(|i| id[i]).collect()));
    groups.insert(
        "v1".into(),
        sorted((0..=nu).map(|i| id[nv * (nu + 1) + i]).collect()),
    );
    b.finish(groups)
}

fn rename(mut m: ShellMesh, names: &[(&str, &str)]) -> ShellMesh {
    for (from, to) in names {
        if let Some(g) = m.groups.remove(*from) {
            m.groups.insert((*to).into(), g);
        }
    }
    m
}

/// A rectangular plate `[0, lx] x [0, ly]` in the plane z = 0, directors +z, `nx x ny`
/// divisions. Groups: `x0`, `x1` (edges x = 0, x = lx), `y0`, `y1`, `boundary`.
pub fn rectangular_plate(
    lx_m: f64,
    ly_m: f64,
    nx: usize,
    ny: usize,
    split: SplitKind,
) -> ShellResult<ShellMesh> {
    check_length("lx_m", lx_m)?;
    check_length("ly_m", ly_m)?;
    let m = structured_surface(nx, ny, lx_m.max(ly_m), split, |u, v| {
        ([u * lx_m, v * ly_m, 0.0], [0.0, 0.0, 1.0])
    })?;
    let mut m = rename(m, &[("u0", "x0"), ("u1", "x1"), ("v0", "y0"), ("v1", "y1")]);
    let all: Vec<usize> = ["x0", "x1", "y0", "y1"]
        .iter()
        .flat_map(|g| m.groups[*g].clone())
        .collect();
    m.groups.insert("boundary".into(), sorted(all));
    Ok(m)
}

/// A circular plate of radius `radius_m` centred at the origin in z = 0, directors +z: a
/// central square of half-width radius/2 with `2 n_core x 2 n_core` cells and four blocks
/// between the square and the circle with `2 n_core` cells along and `n_ring` across.
/// Groups: `rim` (the nodes on the circle), `centre`.
pub fn circular_plate(
    radius_m: f64,
    n_core: usize,
    n_ring: usize,
    split: SplitKind,
) -> ShellResult<ShellMesh> {
    check_length("radius_m", radius_m)?;
    check_divisions("n_core", n_core)?;
    check_divisions("n_ring", n_ring)?;
    let d = [0.0, 0.0, 1.0];
    let b = 0.5 * radius_m;
    let nc = 2 * n_core;
    let mut bl = Builder::new(radius_m, split);
    let mut core = vec![0usize; (nc + 1) * (nc + 1)];
    for j in 0..=nc {
        for i in 0..=nc {
            let x = -b + 2.0 * b * i as f64 / nc as f64;
            let y = -b + 2.0 * b * j as f64 / nc as f64;
            core[j * (nc + 1) + i] = bl.add_point([x, y, 0.0], d);
        }
    }
    for j in 0..nc {
        for i in 0..nc {
            let k = |a: usize, c: usize| core[c * (nc + 1) + a];
            bl.add_quad([k(i, j), k(i + 1, j), k(i + 1, j + 1), k(i, j + 1)]);
        }
    }
    let mut rim = Vec::new();
    for block in 0..4 {
        let rot = block as f64 * PI / 2.0;
        let (c, s) = (rot.cos(), rot.sin());
        let rotate = |p: [f64; 2]| [c * p[0] - s * p[1], s * p[0] + c * p[1], 0.0];
        let mut id = vec![0usize; (n_ring + 1) * (nc + 1)];
        for j in 0..=nc {
            let f = j as f64 / nc as f64;
            let inner = [b, -b + 2.0 * b * f];
            let phi = -PI / 4.0 + PI / 2.0 * f;
            let outer = [radius_m * phi.cos(), radius_m * phi.sin()];
            for i in 0..=n_ring {
                let g = i as f64 / n_ring as f64;
                let p = [
                    inner[0] + g * (outer[0] - inner[0]),
                    inner[1] + g * (outer[1] - inner[1]),
                ];
                let p = if i == n_ring { [outer[0], outer[1]] } else { p };
                let k = bl.add_point(rotate(p), d);
                id[j * (n_ring + 1) + i] = k;
                if i == n_ring {
                    rim.push(k);
                }
            }
        }
        for j in 0..nc {
            for i in 0..n_ring {
                let k = |a: usize, c: usize| id[c * (n_ring + 1) + a];
                bl.add_quad([k(i, j), k(i + 1, j), k(i + 1, j + 1), k(i, j + 1)]);
            }
        }
    }
    let centre = core[n_core * (nc + 1) + n_core];
    let mut groups = BTreeMap::new();
    groups.insert("rim".into(), sorted(rim));
    groups.insert("centre".into(), vec![centre]);
    bl.finish(groups)
}

/// A cylindrical panel or a closed cylinder.
#[derive(Clone, Debug)]
pub struct CylinderSpec {
    /// Radius, m.
    pub radius_m: f64,
    /// Length along the axis, m.
    pub length_m: f64,
    /// First angle (from `reference`, right-handed about `axis`), rad.
    pub angle_start_rad: f64,
    /// Last angle, rad (start + 2 pi: a closed cylinder).
    pub angle_end_rad: f64,
    /// Divisions along the axis.
    pub n_axial: usize,
    /// Divisions around.
    pub n_around: usize,
    /// A point of the axis at the start of the length, m.
    pub origin_m: V3,
    /// Axis direction (any length).
    pub axis: V3,
    /// Direction of angle 0 (any vector not along the axis; its part normal to the axis is used).
    pub reference: V3,
}

/// A cylindrical panel `origin + s axis + R (cos phi e0 + sin phi (axis x e0))`, s in [0,
/// length], phi in [start, end], directors radially outward. Groups: `axial_start`,
/// `axial_end` (s = 0, s = length), `angle_start`, `angle_end` (equal for a closed cylinder).
pub fn cylinder(spec: &CylinderSpec, split: SplitKind) -> ShellResult<ShellMesh> {
    check_length("radius_m", spec.radius_m)?;
    check_length("length_m", spec.length_m)?;
    let span = spec.angle_end_rad - spec.angle_start_rad;
    if !(span.is_finite() && span > 0.0 && span <= 2.0 * PI + 1e-12) {
        return Err(ShellError::InvalidGenerator(format!(
            "cylinder angle span {span:e} rad must be in (0, 2 pi]"
        )));
    }
    let a = unit(spec.axis)?;
    let r0 = spec.reference;
    let e0 = unit([
        r0[0] - dot(r0, a) * a[0],
        r0[1] - dot(r0, a) * a[1],
        r0[2] - dot(r0, a) * a[2],
    ])?;
    let e1 = cross(a, e0);
    let (rad, len, o, start) = (
        spec.radius_m,
        spec.length_m,
        spec.origin_m,
        spec.angle_start_rad,
    );
    let m = structured_surface(spec.n_axial, spec.n_around, rad.max(len), split, |u, v| {
        let phi = start + v * span;
        let d = [
            phi.cos() * e0[0] + phi.sin() * e1[0],
            phi.cos() * e0[1] + phi.sin() * e1[1],
            phi.cos() * e0[2] + phi.sin() * e1[2],
        ];
        let s = u * len;
        (
            [
                o[0] + s * a[0] + rad * d[0],
                o[1] + s * a[1] + rad * d[1],
                o[2] + s * a[2] + rad * d[2],
            ],
            d,
        )
    })?;
    Ok(rename(
        m,
        &[
            ("u0", "axial_start"),
            ("u1", "axial_end"),
            ("v0", "angle_start"),
            ("v1", "angle_end"),
        ],
    ))
}

/// A spherical shell patch.
#[derive(Clone, Debug)]
pub struct SphereSpec {
    /// Radius, m.
    pub radius_m: f64,
    /// Centre, m.
    pub centre_m: V3,
    /// First polar angle from the pole (+z), rad: 0 for a closed pole, the hole's half-angle
    /// for a polar hole.
    pub polar_start_rad: f64,
    /// Last polar angle, rad (pi/2: the equator of a hemisphere).
    pub polar_end_rad: f64,
    /// First azimuth (from +x about +z), rad.
    pub azimuth_start_rad: f64,
    /// Last azimuth, rad (start + 2 pi: closed around).
    pub azimuth_end_rad: f64,
    /// Divisions along the meridian.
    pub n_polar: usize,
    /// Divisions around.
    pub n_azimuth: usize,
}

/// A spherical patch `centre + R (sin th cos ps, sin th sin ps, cos th)`, directors
/// outward; a closed pole gets a ring of triangles. Groups: `polar_start` (the hole's edge or
/// the pole), `polar_end`, `azimuth_start`, `azimuth_end`.
pub fn spherical_shell(spec: &SphereSpec, split: SplitKind) -> ShellResult<ShellMesh> {
    check_length("radius_m", spec.radius_m)?;
    let tspan = spec.polar_end_rad - spec.polar_start_rad;
    let pspan = spec.azimuth_end_rad - spec.azimuth_start_rad;
    if !(spec.polar_start_rad >= 0.0 && tspan > 0.0 && spec.polar_end_rad <= PI) {
        return Err(ShellError::InvalidGenerator(format!(
            "polar angles [{:e}, {:e}] rad must satisfy 0 <= start < end <= pi",
            spec.polar_start_rad, spec.polar_end_rad
        )));
    }
    if !(pspan > 0.0 && pspan <= 2.0 * PI + 1e-12) {
        return Err(ShellError::InvalidGenerator(format!(
            "azimuth span {pspan:e} rad must be in (0, 2 pi]"
        )));
    }
    let (r, c, t0, p0) = (
        spec.radius_m,
        spec.centre_m,
        spec.polar_start_rad,
        spec.azimuth_start_rad,
    );
    let m = structured_surface(spec.n_polar, spec.n_azimuth, r, split, |u, v| {
        let th = t0 + u * tspan;
        let ps = p0 + v * pspan;
        let d = [th.sin() * ps.cos(), th.sin() * ps.sin(), th.cos()];
        ([c[0] + r * d[0], c[1] + r * d[1], c[2] + r * d[2]], d)
    })?;
    Ok(rename(
        m,
        &[
            ("u0", "polar_start"),
            ("u1", "polar_end"),
            ("v0", "azimuth_start"),
            ("v1", "azimuth_end"),
        ],
    ))
}
