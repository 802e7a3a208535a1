//! Gmsh MSH 4.1 and 2.2 ASCII surface meshes as shell meshes: 3-node triangles (type 2) and
//! 4-node quadrangles (type 3) in space become MITC3 / MITC4 cells (node order as in the
//! file, so the cell normal `g_r x g_s` follows Gmsh's orientation of each surface), the
//! nodal directors the area-weighted average of the cells' normals; lines (type 1) and
//! points (type 15) only carry physical groups. Physical groups of every dimension become
//! node groups (the nodes of their elements: supports, symmetry edges, wetted regions);
//! physical groups of dimension 2 are also cell groups (the wetted face). Nodes that belong to
//! no triangle or quadrangle are dropped; a group that uses one is an error.

use super::gmsh::parse_raw;
use crate::error::{Result, StructError};
use crate::shell::{ShellCell, ShellMesh};
use std::collections::BTreeMap;

/// A shell mesh read from Gmsh, with its cell groups and the node tags.
#[derive(Clone, Debug)]
pub struct ShellGmsh {
    /// The mesh (node groups in `mesh.groups`).
    pub mesh: ShellMesh,
    /// Cells of each dimension-2 physical group.
    pub cell_groups: BTreeMap<String, Vec<usize>>,
    /// The Gmsh tag of each node.
    pub node_tags: Vec<usize>,
}

/// Parses MSH text as a shell surface mesh. `file` is used in error messages.
pub fn parse_shell(file: &str, text: &str) -> Result<ShellGmsh> {
    let raw = parse_raw(file, text)?;
    let fail = |line: usize, message: String| StructError::Gmsh {
        file: file.into(),
        line,
        message,
    };
    let mut cells = Vec::new();
    let mut cell_groups: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    let mut node_groups: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for (dim, e) in &raw.elements {
        let expected = match e.kind {
            15 => 1,
            1 => 2,
            2 => 3,
            3 => 4,
            k => {
                return Err(fail(
                    e.line,
                    format!("element {} has type {k}: a shell mesh has only 2 (triangle), 3 (quadrangle), 1 (line) and 15 (point) (first-order meshes)", e.tag),
                ))
            }
        };
        if e.nodes.len() != expected {
            return Err(fail(
                e.line,
                format!(
                    "element {} of type {} has {} nodes, expected {expected}",
                    e.tag,
                    e.kind,
                    e.nodes.len()
                ),
            ));
        }
        let mut idx = Vec::with_capacity(expected);
        for n in &e.nodes {
            idx.push(*raw.node_tag_index.get(n).ok_or_else(|| {
                fail(
                    e.line,
                    format!(
                        "element {} refers to node {n}, which is not in $Nodes",
                        e.tag
                    ),
                )
            })?);
        }
        for &p in &e.physicals {
            node_groups
                .entry(raw.group_name(*dim, p))
                .or_default()
                .extend(&idx);
        }
        if e.kind == 2 || e.kind == 3 {
            let k = cells.len();
            cells.push(if e.kind == 2 {
                ShellCell::Tri([idx[0], idx[1], idx[2]])
            } else {
                ShellCell::Quad([idx[0], idx[1], idx[2], idx[3]])
            });
            for &p in &e.physicals {
                cell_groups
                    .entry(raw.group_name(*dim, p))
                    .or_default()
                    .push(k);
            }
        }
    }
    if cells.is_empty() {
        return Err(fail(
            0,
            "the mesh has no triangles or quadrangles (mesh the surfaces: gmsh -2)".into(),
        ));
    }
    // keep the nodes of the cells only, in file order
    let mut used = vec![false; raw.nodes.len()];
    for c in &cells {
        for &n in c.nodes() {
            used[n] = true;
        }
    }
    let mut new_index = vec![usize::MAX; raw.nodes.len()];
    let mut nodes = Vec::new();
    let mut node_tags = Vec::new();
    for (i, _) in used.iter().enumerate().filter(|(_, &u)| u) {
        new_index[i] = nodes.len();
        nodes.push(raw.nodes[i]);
        node_tags.push(raw.node_tags[i]);
    }
    for c in &mut cells {
        let ids: &mut [usize] = match c {
            ShellCell::Tri(n) => n,
            ShellCell::Quad(n) => n,
        };
        for n in ids.iter_mut() {
            *n = new_index[*n];
        }
    }
    let mut groups = BTreeMap::new();
    for (g, members) in node_groups {
        let mut v = Vec::with_capacity(members.len());
        for n in members {
            if new_index[n] == usize::MAX {
                return Err(fail(
                    raw.node_lines[n],
                    format!(
                        "group \"{g}\" uses node {}, which belongs to no triangle or quadrangle",
                        raw.node_tags[n]
                    ),
                ));
            }
            v.push(new_index[n]);
        }
        v.sort_unstable();
        v.dedup();
        groups.insert(g, v);
    }
    let mut mesh = ShellMesh::new(nodes, None, cells).map_err(|e| fail(0, e.to_string()))?;
    mesh.groups = groups;
    Ok(ShellGmsh {
        mesh,
        cell_groups,
        node_tags,
    })
}

/// Reads a Gmsh file as a shell surface mesh.
pub fn read_shell(path: &std::path::Path) -> Result<ShellGmsh> {
    let text = std::fs::read_to_string(path).map_err(|source| StructError::Io {
        path: path.display().to_string(),
        source,
    })?;
    parse_shell(&path.display().to_string(), &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1 x 0.5 rectangle in the plane x = 1 (normal +x) as two quadrangles; physical
    /// groups: the surface "wet", the edge "fixed"; node 7 is unreferenced.
    const SQUARE: &str = r#"$MeshFormat
2.2 0 8
$EndMeshFormat
$PhysicalNames
2
1 1 "fixed"
2 2 "wet"
$EndPhysicalNames
$Nodes
7
1 1 0 0
2 1 0.5 0
3 1 1 0
4 1 0 1
5 1 0.5 1
6 1 1 1
7 5 5 5
$EndNodes
$Elements
4
1 1 2 1 1 1 2
2 1 2 1 1 2 3
3 3 2 2 1 1 2 5 4
4 3 2 2 1 2 3 6 5
$EndElements
"#;

    #[test]
    fn a_surface_in_space_becomes_shell_cells_with_groups() {
        let g = parse_shell("square.msh", SQUARE).unwrap();
        assert_eq!(g.mesh.nodes.len(), 6, "the unreferenced node 7 is dropped");
        assert_eq!(g.mesh.cells.len(), 2);
        assert_eq!(g.cell_groups["wet"], vec![0, 1]);
        assert_eq!(g.mesh.group("fixed").unwrap(), &[0, 1, 2]);
        for d in &g.mesh.directors {
            assert!((d[0] - 1.0).abs() < 1e-12, "{d:?}");
        }
        assert_eq!(g.node_tags, vec![1, 2, 3, 4, 5, 6]);
    }

    #[test]
    fn bad_shell_meshes_name_the_cause() {
        let bad = SQUARE.replace("3 3 2 2 1 1 2 5 4", "3 9 2 2 1 1 2 5 4 8 9 1");
        let e = parse_shell("b.msh", &bad).unwrap_err().to_string();
        assert!(e.contains("element 3 has type 9"), "{e}");
        let bad = SQUARE.replace("2 1 2 1 1 2 3", "2 1 2 1 1 2 7");
        let e = parse_shell("b.msh", &bad).unwrap_err().to_string();
        assert!(e.contains("group \"fixed\" uses node 7"), "{e}");
        let bad = SQUARE.replace("1 1 2 1 1 1 2", "1 1 2 1 1 1 99");
        let e = parse_shell("b.msh", &bad).unwrap_err().to_string();
        assert!(e.contains("node 99"), "{e}");
    }
}
