//! Axisymmetric meshes in the (r, z) half plane (r >= 0) and the generators of the seed paper's
//! structures. Elements are 4-node quadrilaterals; a triangle is a quadrilateral whose last
//! two nodes coincide (`nodes[3] == nodes[2]`).

use crate::error::{Result, StructError};
use std::collections::BTreeMap;

/// One 4-node element (a triangle repeats its third node).
#[derive(Clone, Debug, PartialEq)]
pub struct Element {
    /// Node indices, counter-clockwise in (r, z) after `Mesh::validate`.
    pub nodes: [usize; 4],
    /// Index into the model's material list.
    pub material: usize,
    /// Tag shown in error messages (Gmsh element tag, or index + 1 for generated meshes).
    pub tag: usize,
}

impl Element {
    /// Whether the element is a degenerate quadrilateral (triangle).
    pub fn is_triangle(&self) -> bool {
        self.nodes[3] == self.nodes[2]
    }
}

/// Nodes, elements and named groups.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Node coordinates `(r, z)` in metres.
    pub nodes_rz_m: Vec<[f64; 2]>,
    /// Node tags shown in messages (Gmsh node tags, or index + 1).
    pub node_tags: Vec<usize>,
    /// The elements.
    pub elements: Vec<Element>,
    /// Named node sets (supports, probes).
    pub node_groups: BTreeMap<String, Vec<usize>>,
    /// Named edge sets (wetted surface, pressure preloads); also present as node groups.
    pub edge_groups: BTreeMap<String, Vec<[usize; 2]>>,
    /// Named element sets (materials, rigid regions).
    pub element_groups: BTreeMap<String, Vec<usize>>,
}

/// The four corners of the reference square, counter-clockwise.
pub const CORNERS: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

impl Mesh {
    /// Coordinates of an element's four nodes.
    pub fn element_coordinates(&self, e: usize) -> [[f64; 2]; 4] {
        let n = self.elements[e].nodes;
        [
            self.nodes_rz_m[n[0]],
            self.nodes_rz_m[n[1]],
            self.nodes_rz_m[n[2]],
            self.nodes_rz_m[n[3]],
        ]
    }

    /// A typical length of the mesh (largest extent), for tolerances.
    pub fn length_scale_m(&self) -> f64 {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &self.nodes_rz_m {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (hi[0] - lo[0]).max(hi[1] - lo[1]).max(f64::MIN_POSITIVE)
    }

    /// All group names, for error messages.
    pub fn group_names(&self) -> String {
        let mut names: Vec<&str> = self
            .node_groups
            .keys()
            .chain(self.edge_groups.keys())
            .chain(self.element_groups.keys())
            .map(String::as_str)
            .collect();
        names.sort();
        names.dedup();
        if names.is_empty() {
            "none".into()
        } else {
            names.join(", ")
        }
    }

    fn missing(&self, name: &str) -> StructError {
        StructError::MissingGroup {
            name: name.to_string(),
            available: self.group_names(),
        }
    }

    /// Nodes of a named group: a node group, or the nodes of an edge or element group.
    pub fn group_nodes(&self, name: &str) -> Result<Vec<usize>> {
        let mut nodes: Vec<usize> = if let Some(n) = self.node_groups.get(name) {
            n.clone()
        } else if let Some(e) = self.edge_groups.get(name) {
            e.iter().flatten().copied().collect()
        } else if let Some(el) = self.element_groups.get(name) {
            el.iter().flat_map(|&e| self.elements[e].nodes).collect()
        } else {
            return Err(self.missing(name));
        };
        nodes.sort_unstable();
        nodes.dedup();
        Ok(nodes)
    }

    /// Edges of a named edge group.
    pub fn group_edges(&self, name: &str) -> Result<&[[usize; 2]]> {
        self.edge_groups
            .get(name)
            .map(Vec::as_slice)
            .ok_or_else(|| self.missing(name))
    }

    /// Elements of a named element group.
    pub fn group_elements(&self, name: &str) -> Result<&[usize]> {
        self.element_groups
            .get(name)
            .map(Vec::as_slice)
            .ok_or_else(|| self.missing(name))
    }

    /// Checks the mesh and orients every element counter-clockwise in (r, z).
    ///
    /// Rejects nodes with r < 0, node indices out of range, nodes in no element and elements
    /// whose corner Jacobians vanish or change sign (inverted, folded or bow-tie elements).
    /// An element that is clockwise as a whole (Gmsh orients by the surface normal) is
    /// renumbered, not rejected.
    pub fn validate(&mut self) -> Result<()> {
        let nn = self.nodes_rz_m.len();
        if self.node_tags.len() != nn {
            self.node_tags = (1..=nn).collect();
        }
        let tol = 1e-12 * self.length_scale_m();
        for (i, p) in self.nodes_rz_m.iter().enumerate() {
            if p[0] < -tol || !p[0].is_finite() || !p[1].is_finite() {
                return Err(StructError::NegativeRadius {
                    node: i,
                    tag: self.node_tags[i],
                    r_m: p[0],
                });
            }
        }
        let mut used = vec![false; nn];
        for (e, el) in self.elements.iter().enumerate() {
            for &n in &el.nodes {
                if n >= nn {
                    return Err(StructError::NodeOutOfRange {
                        element: e,
                        node: n,
                        node_count: nn,
                    });
                }
                used[n] = true;
            }
        }
        if let Some(i) = used.iter().position(|u| !u) {
            return Err(StructError::OrphanNode {
                node: i,
                tag: self.node_tags[i],
            });
        }
        let area_tol = 1e-10 * self.length_scale_m().powi(2);
        for e in 0..self.elements.len() {
            let x = self.element_coordinates(e);
            let el = &mut self.elements[e];
            let dets = corner_determinants(&x, el.is_triangle());
            let all_pos = dets.iter().all(|&(_, d)| d > area_tol);
            let all_neg = dets.iter().all(|&(_, d)| d < -area_tol);
            if all_neg {
                if el.is_triangle() {
                    el.nodes.swap(0, 1);
                } else {
                    el.nodes.swap(1, 3);
                }
            } else if !all_pos {
                let &(corner, det) = dets
                    .iter()
                    .min_by(|a, b| {
                        (a.1 * dets[0].1.signum()).total_cmp(&(b.1 * dets[0].1.signum()))
                    })
                    .expect("four corners");
                return Err(StructError::InvertedElement {
                    element: e,
                    tag: el.tag,
                    corner,
                    det_jacobian: det,
                });
            }
        }
        Ok(())
    }
}

/// Jacobian determinant (of the map from the reference square, i.e. a quarter of the local
/// parallelogram area) at each corner; for a triangle, the single value 2 A / 4 with the signed
/// area A.
fn corner_determinants(x: &[[f64; 2]; 4], triangle: bool) -> Vec<(usize, f64)> {
    if triangle {
        let a =
            (x[1][0] - x[0][0]) * (x[2][1] - x[0][1]) - (x[2][0] - x[0][0]) * (x[1][1] - x[0][1]);
        return vec![(0, a / 4.0)];
    }
    (0..4)
        .map(|a| {
            let next = x[(a + 1) % 4];
            let prev = x[(a + 3) % 4];
            let c = x[a];
            let cross = (next[0] - c[0]) * (prev[1] - c[1]) - (prev[0] - c[0]) * (next[1] - c[1]);
            (a, cross / 4.0)
        })
        .collect()
}

/// Circular plate lying between `z_bottom_m` and `z_bottom_m + thickness_m`: a flexible part
/// `0 <= r <= flexible_radius_m` and an optional rigid rim out to `rigid_outer_radius_m`.
#[derive(Clone, Debug, PartialEq)]
pub struct PlateMesh {
    /// Radius of the flexible part, m.
    pub flexible_radius_m: f64,
    /// Thickness, m.
    pub thickness_m: f64,
    /// Elements along the radius of the flexible part.
    pub radial_elements: usize,
    /// Elements through the thickness.
    pub thickness_elements: usize,
    /// Outer radius of the rigid rim (`None`: no rim).
    pub rigid_outer_radius_m: Option<f64>,
    /// Elements along the radius of the rim.
    pub rigid_radial_elements: usize,
    /// Height of the bottom face, m.
    pub z_bottom_m: f64,
}

impl PlateMesh {
    /// A plate without a rigid rim.
    pub fn simple(
        radius_m: f64,
        thickness_m: f64,
        radial_elements: usize,
        thickness_elements: usize,
    ) -> Self {
        PlateMesh {
            flexible_radius_m: radius_m,
            thickness_m,
            radial_elements,
            thickness_elements,
            rigid_outer_radius_m: None,
            rigid_radial_elements: 0,
            z_bottom_m: 0.0,
        }
    }

    /// Generates the mesh. Groups: edges `bottom`, `top`, `faces` (top, then bottom); nodes `edge` (all nodes at
    /// `r = flexible_radius_m`), `edge_mid` (the mid-thickness node there, when the number of
    /// thickness elements is even), `centre` (nodes on the axis), `centre_bottom`;
    /// elements `flexible` and, with a rim, `rigid`. All elements use material 0 (flexible) and
    /// 1 (rigid rim).
    pub fn generate(&self) -> Result<Mesh> {
        let bad = |m: &str| Err(StructError::InvalidGenerator(m.to_string()));
        if !(self.flexible_radius_m > 0.0 && self.thickness_m > 0.0) {
            return bad("plate radius and thickness must be > 0");
        }
        if self.radial_elements == 0 || self.thickness_elements == 0 {
            return bad("plate needs at least one element in each direction");
        }
        let mut radii: Vec<f64> = (0..=self.radial_elements)
            .map(|i| self.flexible_radius_m * i as f64 / self.radial_elements as f64)
            .collect();
        let n_flex = self.radial_elements;
        if let Some(rout) = self.rigid_outer_radius_m {
            if rout.partial_cmp(&self.flexible_radius_m) != Some(std::cmp::Ordering::Greater)
                || self.rigid_radial_elements == 0
            {
                return bad(
                    "rigid rim needs an outer radius > flexible radius and at least one element",
                );
            }
            for i in 1..=self.rigid_radial_elements {
                radii.push(
                    self.flexible_radius_m
                        + (rout - self.flexible_radius_m) * i as f64
                            / self.rigid_radial_elements as f64,
                );
            }
        }
        let nt = self.thickness_elements;
        let nr = radii.len() - 1;
        let id = |i: usize, j: usize| i * (nt + 1) + j;
        let mut mesh = Mesh::default();
        for &r in &radii {
            for j in 0..=nt {
                mesh.nodes_rz_m
                    .push([r, self.z_bottom_m + self.thickness_m * j as f64 / nt as f64]);
            }
        }
        let (mut flex, mut rigid) = (Vec::new(), Vec::new());
        for i in 0..nr {
            for j in 0..nt {
                let e = mesh.elements.len();
                let material = usize::from(i >= n_flex);
                mesh.elements.push(Element {
                    nodes: [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)],
                    material,
                    tag: e + 1,
                });
                if i < n_flex {
                    flex.push(e)
                } else {
                    rigid.push(e)
                }
            }
        }
        mesh.edge_groups.insert(
            "bottom".into(),
            (0..nr).map(|i| [id(i, 0), id(i + 1, 0)]).collect(),
        );
        mesh.edge_groups.insert(
            "top".into(),
            (0..nr).rev().map(|i| [id(i + 1, nt), id(i, nt)]).collect(),
        );
        // both faces, top then bottom: as one meridian runs, top axis point to bottom one
        let mut faces: Vec<[usize; 2]> = (0..nr).map(|i| [id(i, nt), id(i + 1, nt)]).collect();
        faces.extend((0..nr).rev().map(|i| [id(i + 1, 0), id(i, 0)]));
        mesh.edge_groups.insert("faces".into(), faces);
        mesh.node_groups
            .insert("edge".into(), (0..=nt).map(|j| id(n_flex, j)).collect());
        if nt.is_multiple_of(2) {
            mesh.node_groups
                .insert("edge_mid".into(), vec![id(n_flex, nt / 2)]);
        }
        mesh.node_groups
            .insert("centre".into(), (0..=nt).map(|j| id(0, j)).collect());
        mesh.node_groups
            .insert("centre_bottom".into(), vec![id(0, 0)]);
        mesh.element_groups.insert("flexible".into(), flex);
        if !rigid.is_empty() {
            mesh.element_groups.insert("rigid".into(), rigid);
        }
        mesh.validate()?;
        Ok(mesh)
    }
}

/// Hollow sphere centred on the axis at `centre_z_m`, meshed from the top pole (polar angle 0)
/// to the bottom pole (pi) with `circumferential_elements` along the meridian and
/// `thickness_elements` through the thickness.
#[derive(Clone, Debug, PartialEq)]
pub struct SphereMesh {
    /// Inner radius, m.
    pub inner_radius_m: f64,
    /// Outer radius, m.
    pub outer_radius_m: f64,
    /// Elements along the meridian, pole to pole.
    pub circumferential_elements: usize,
    /// Elements through the thickness.
    pub thickness_elements: usize,
    /// Height of the centre on the axis, m.
    pub centre_z_m: f64,
}

impl SphereMesh {
    /// Generates the mesh. Groups: edges `outer` (ordered top pole to bottom pole, as the fluid
    /// orders its meridians) and `inner`; nodes `poles` (on the axis), `top_pole_outer`, `bottom_pole` (through the wall);
    /// elements `shell` (material 0).
    pub fn generate(&self) -> Result<Mesh> {
        if !(self.inner_radius_m > 0.0 && self.outer_radius_m > self.inner_radius_m) {
            return Err(StructError::InvalidGenerator(
                "sphere needs 0 < inner radius < outer radius".into(),
            ));
        }
        if self.circumferential_elements < 2 || self.thickness_elements == 0 {
            return Err(StructError::InvalidGenerator(
                "sphere needs at least 2 elements along the meridian and 1 through the thickness"
                    .into(),
            ));
        }
        let (nc, nt) = (self.circumferential_elements, self.thickness_elements);
        let id = |i: usize, j: usize| i * (nt + 1) + j;
        let mut mesh = Mesh::default();
        for i in 0..=nc {
            let theta = std::f64::consts::PI * i as f64 / nc as f64;
            let (s, c) = if i == 0 {
                (0.0, 1.0)
            } else if i == nc {
                (0.0, -1.0)
            } else {
                theta.sin_cos()
            };
            for j in 0..=nt {
                let rad = self.inner_radius_m
                    + (self.outer_radius_m - self.inner_radius_m) * j as f64 / nt as f64;
                mesh.nodes_rz_m.push([rad * s, self.centre_z_m + rad * c]);
            }
        }
        let mut shell = Vec::new();
        for i in 0..nc {
            for j in 0..nt {
                let e = mesh.elements.len();
                mesh.elements.push(Element {
                    nodes: [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)],
                    material: 0,
                    tag: e + 1,
                });
                shell.push(e);
            }
        }
        mesh.edge_groups.insert(
            "outer".into(),
            (0..nc).map(|i| [id(i, nt), id(i + 1, nt)]).collect(),
        );
        mesh.edge_groups.insert(
            "inner".into(),
            (0..nc).map(|i| [id(i, 0), id(i + 1, 0)]).collect(),
        );
        let mut poles: Vec<usize> = (0..=nt).map(|j| id(0, j)).collect();
        poles.extend((0..=nt).map(|j| id(nc, j)));
        mesh.node_groups.insert("poles".into(), poles);
        mesh.node_groups
            .insert("top_pole_outer".into(), vec![id(0, nt)]);
        mesh.node_groups
            .insert("bottom_pole".into(), (0..=nt).map(|j| id(nc, j)).collect());
        mesh.element_groups.insert("shell".into(), shell);
        mesh.validate()?;
        Ok(mesh)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clockwise_elements_are_renumbered_and_bow_ties_rejected() {
        let mut m = Mesh {
            nodes_rz_m: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
            elements: vec![Element {
                nodes: [0, 3, 2, 1],
                material: 0,
                tag: 7,
            }],
            ..Default::default()
        };
        m.validate().unwrap();
        assert_eq!(m.elements[0].nodes, [0, 1, 2, 3]);
        // Bow tie: nodes 2 and 3 swapped.
        m.elements[0].nodes = [0, 1, 3, 2];
        let msg = m.validate().unwrap_err().to_string();
        assert!(msg.contains("element 0 (mesh tag 7) is inverted"), "{msg}");
    }

    #[test]
    fn generated_meshes_are_counter_clockwise_with_expected_counts() {
        let p = PlateMesh {
            rigid_outer_radius_m: Some(2.0),
            rigid_radial_elements: 3,
            ..PlateMesh::simple(1.0, 0.1, 20, 2)
        }
        .generate()
        .unwrap();
        assert_eq!(p.nodes_rz_m.len(), 24 * 3);
        assert_eq!(p.elements.len(), 46);
        assert_eq!(p.group_elements("rigid").unwrap().len(), 6);
        let s = SphereMesh {
            inner_radius_m: 1.0,
            outer_radius_m: 1.1,
            circumferential_elements: 16,
            thickness_elements: 1,
            centre_z_m: 0.0,
        }
        .generate()
        .unwrap();
        assert_eq!(s.nodes_rz_m.len(), 34);
        // the bottom pole through the wall: on the axis at z = -1.0 and -1.1
        let bottom = s.group_nodes("bottom_pole").unwrap();
        let mut z: Vec<f64> = bottom.iter().map(|&n| s.nodes_rz_m[n][1]).collect();
        z.sort_by(f64::total_cmp);
        assert_eq!(bottom.len(), 2);
        assert!(bottom.iter().all(|&n| s.nodes_rz_m[n][0].abs() < 1e-12));
        assert!(
            (z[0] + 1.1).abs() < 1e-12 && (z[1] + 1.0).abs() < 1e-12,
            "{z:?}"
        );
        for e in 0..s.elements.len() {
            let d = corner_determinants(&s.element_coordinates(e), false);
            assert!(d.iter().all(|x| x.1 > 0.0));
        }
    }
}
