//! Gmsh MSH 4.1 and 2.2 ASCII import for axisymmetric meshes: x = r >= 0, y = z (the Gmsh z
//! coordinate must be 0). Element types 1 (2-node line), 2 (3-node triangle), 3 (4-node
//! quadrangle) and 15 (point). Physical groups become named groups: dimension 0 node groups,
//! dimension 1 edge groups (wetted surface, loads, supports), dimension 2 element groups
//! (materials, rigid regions). Unnamed physical groups are named by their number.
//!
//! [`parse_shell`] reads the same files as three-dimensional shell surface meshes.

use crate::error::{Result, StructError};
use crate::mesh::{Element, Mesh};
use std::collections::{BTreeMap, HashMap};

struct Reader<'a> {
    file: String,
    lines: Vec<(usize, &'a str)>,
    pos: usize,
}

impl<'a> Reader<'a> {
    fn new(file: &str, text: &'a str) -> Self {
        Reader {
            file: file.to_string(),
            lines: text
                .lines()
                .enumerate()
                .map(|(i, l)| (i + 1, l.trim()))
                .filter(|(_, l)| !l.is_empty())
                .collect(),
            pos: 0,
        }
    }
    fn line_no(&self) -> usize {
        self.lines
            .get(self.pos.saturating_sub(1))
            .map_or(self.lines.last().map_or(1, |l| l.0), |l| l.0)
    }
    fn err(&self, message: impl Into<String>) -> StructError {
        StructError::Gmsh {
            file: self.file.clone(),
            line: self.line_no(),
            message: message.into(),
        }
    }
    fn next(&mut self, what: &str) -> Result<&'a str> {
        let l = self
            .lines
            .get(self.pos)
            .map(|l| l.1)
            .ok_or_else(|| self.err(format!("unexpected end of file, expected {what}")))?;
        self.pos += 1;
        Ok(l)
    }
    fn numbers<T: std::str::FromStr>(&mut self, what: &str) -> Result<Vec<T>> {
        let l = self.next(what)?;
        l.split_whitespace()
            .map(|t| {
                t.parse::<T>()
                    .map_err(|_| self.err(format!("cannot read \"{t}\" in {what}")))
            })
            .collect()
    }
    fn expect(&mut self, tag: &str) -> Result<()> {
        let l = self.next(tag)?;
        if l != tag {
            return Err(self.err(format!("expected {tag}, found \"{l}\"")));
        }
        Ok(())
    }
    fn skip_section(&mut self, name: &str) -> Result<()> {
        let end = format!("$End{}", &name[1..]);
        loop {
            if self.next(&end)? == end {
                return Ok(());
            }
        }
    }
}

fn need<T: Copy>(r: &Reader, v: &[T], n: usize, what: &str) -> Result<()> {
    if v.len() < n {
        return Err(r.err(format!(
            "{what}: expected at least {n} numbers, found {}",
            v.len()
        )));
    }
    Ok(())
}

/// Raw element read from either format.
pub(crate) struct RawElement {
    /// Element tag.
    pub tag: usize,
    /// Gmsh element type.
    pub kind: usize,
    /// Physical group tags (2.2: one per element; 4.1: those of the entity).
    pub physicals: Vec<i64>,
    /// Node tags.
    pub nodes: Vec<usize>,
    /// Line of the file.
    pub line: usize,
}

/// What either format holds, before it becomes a mesh: nodes (x, y, z) with their tags,
/// elements with their dimension and physical tags, physical names.
pub(crate) struct RawMesh {
    /// Node coordinates, file order.
    pub nodes: Vec<[f64; 3]>,
    /// Node tags, file order.
    pub node_tags: Vec<usize>,
    /// The line of each node.
    pub node_lines: Vec<usize>,
    /// Node index of each tag.
    pub node_tag_index: HashMap<usize, usize>,
    /// (dimension, element).
    pub elements: Vec<(usize, RawElement)>,
    /// Physical names by (dimension, tag).
    pub names: HashMap<(usize, i64), String>,
}

impl RawMesh {
    /// The name of a physical group (its number when unnamed).
    pub fn group_name(&self, dim: usize, tag: i64) -> String {
        self.names
            .get(&(dim, tag))
            .cloned()
            .unwrap_or_else(|| tag.to_string())
    }
}

/// Parses MSH text. `file` is used in error messages.
pub fn parse(file: &str, text: &str) -> Result<Mesh> {
    let raw_mesh = parse_raw(file, text)?;
    let mut max_abs = 0.0f64;
    let mut z_off: Option<(usize, f64, usize)> = None;
    for (i, x) in raw_mesh.nodes.iter().enumerate() {
        max_abs = max_abs.max(x[0].abs()).max(x[1].abs());
        if x[2] != 0.0 && z_off.is_none() {
            z_off = Some((raw_mesh.node_tags[i], x[2], raw_mesh.node_lines[i]));
        }
    }
    if let Some((tag, z, line)) = z_off {
        if z.abs() > 1e-9 * max_abs.max(1e-300) {
            return Err(StructError::Gmsh {
                file: file.into(),
                line,
                message: format!("node {tag} has z = {z}: axisymmetric meshes lie in the z = 0 plane (x = r, y = z)"),
            });
        }
    }
    let group_name = |dim: usize, tag: i64| raw_mesh.group_name(dim, tag);
    let node_tag_index = &raw_mesh.node_tag_index;
    let mut mesh = Mesh {
        nodes_rz_m: raw_mesh.nodes.iter().map(|x| [x[0], x[1]]).collect(),
        node_tags: raw_mesh.node_tags.clone(),
        ..Default::default()
    };
    let raw = &raw_mesh.elements;
    let mut node_groups: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for (dim, e) in raw {
        let dim = *dim;
        let expected = match e.kind {
            15 => 1,
            1 => 2,
            2 => 3,
            3 => 4,
            k => {
                return Err(StructError::Gmsh {
                    file: file.into(),
                    line: e.line,
                    message: format!("element {} has type {k}: only 1 (line), 2 (triangle), 3 (quadrangle) and 15 (point) are supported (first-order meshes)", e.tag),
                })
            }
        };
        if e.nodes.len() != expected {
            return Err(StructError::Gmsh {
                file: file.into(),
                line: e.line,
                message: format!(
                    "element {} of type {} has {} nodes, expected {expected}",
                    e.tag,
                    e.kind,
                    e.nodes.len()
                ),
            });
        }
        let mut idx = Vec::with_capacity(expected);
        for n in &e.nodes {
            idx.push(*node_tag_index.get(n).ok_or_else(|| StructError::Gmsh {
                file: file.into(),
                line: e.line,
                message: format!(
                    "element {} refers to node {n}, which is not in $Nodes",
                    e.tag
                ),
            })?);
        }
        match e.kind {
            15 => {
                for &p in &e.physicals {
                    node_groups
                        .entry(group_name(dim, p))
                        .or_default()
                        .push(idx[0]);
                }
            }
            1 => {
                for &p in &e.physicals {
                    mesh.edge_groups
                        .entry(group_name(dim, p))
                        .or_default()
                        .push([idx[0], idx[1]]);
                }
            }
            _ => {
                let k = mesh.elements.len();
                let nodes = if e.kind == 2 {
                    [idx[0], idx[1], idx[2], idx[2]]
                } else {
                    [idx[0], idx[1], idx[2], idx[3]]
                };
                mesh.elements.push(Element {
                    nodes,
                    material: 0,
                    tag: e.tag,
                });
                for &p in &e.physicals {
                    mesh.element_groups
                        .entry(group_name(dim, p))
                        .or_default()
                        .push(k);
                }
            }
        }
    }
    mesh.node_groups = node_groups;
    // nodes not used by any 2D element (geometry points, line-only nodes) are dropped
    let mut used = vec![false; mesh.nodes_rz_m.len()];
    for el in &mesh.elements {
        for &n in &el.nodes {
            used[n] = true;
        }
    }
    let mut new_index = vec![usize::MAX; used.len()];
    let mut kept = 0;
    for (i, &u) in used.iter().enumerate() {
        if u {
            new_index[i] = kept;
            kept += 1;
        }
    }
    for (g, edges) in &mesh.edge_groups {
        for e in edges {
            for &n in e {
                if !used[n] {
                    return Err(StructError::Gmsh {
                        file: file.into(),
                        line: 0,
                        message: format!("line of group \"{g}\" uses node {} which belongs to no triangle or quadrangle", mesh.node_tags[n]),
                    });
                }
            }
        }
    }
    mesh.nodes_rz_m = mesh
        .nodes_rz_m
        .iter()
        .zip(&used)
        .filter(|(_, &u)| u)
        .map(|(x, _)| *x)
        .collect();
    mesh.node_tags = mesh
        .node_tags
        .iter()
        .zip(&used)
        .filter(|(_, &u)| u)
        .map(|(x, _)| *x)
        .collect();
    for el in &mut mesh.elements {
        for n in &mut el.nodes {
            *n = new_index[*n];
        }
    }
    for e in mesh.edge_groups.values_mut().flatten() {
        for n in e {
            *n = new_index[*n];
        }
    }
    for g in mesh.node_groups.values_mut() {
        g.retain(|&n| used[n]);
        for n in g.iter_mut() {
            *n = new_index[*n];
        }
    }
    if mesh.elements.is_empty() {
        return Err(StructError::Gmsh {
            file: file.into(),
            line: 0,
            message: "the mesh has no triangles or quadrangles (mesh the surface: gmsh -2)".into(),
        });
    }
    mesh.validate()?;
    Ok(mesh)
}

/// Reads the sections of MSH 4.1 or 2.2 ASCII text (no check of the dimension of the nodes).
pub(crate) fn parse_raw(file: &str, text: &str) -> Result<RawMesh> {
    let mut r = Reader::new(file, text);
    r.expect("$MeshFormat")?;
    let fmt = r.next("format line")?;
    let mut parts = fmt.split_whitespace();
    let version = parts.next().unwrap_or("");
    let binary = parts.next().unwrap_or("0");
    if binary != "0" {
        return Err(r.err("binary MSH files are not supported: export ASCII (Mesh.Binary = 0)"));
    }
    let v4 = match version {
        "4.1" => true,
        "2.2" | "2.1" | "2" => false,
        other => {
            return Err(r.err(format!(
                "MSH version {other} is not supported (use 4.1 or 2.2)"
            )))
        }
    };
    r.expect("$EndMeshFormat")?;
    let mut names: HashMap<(usize, i64), String> = HashMap::new();
    let mut entity_physicals: HashMap<(usize, i64), Vec<i64>> = HashMap::new();
    let mut node_tag_index: HashMap<usize, usize> = HashMap::new();
    let mut nodes: Vec<[f64; 3]> = Vec::new();
    let mut node_lines: Vec<usize> = Vec::new();
    let mut node_tags: Vec<usize> = Vec::new();
    let mut raw: Vec<(usize, RawElement)> = Vec::new(); // (dim, element)
    let mut saw_nodes = false;
    let mut saw_elements = false;
    while r.pos < r.lines.len() {
        let section = r.next("a section")?;
        match section {
            "$PhysicalNames" => {
                let n: Vec<usize> = r.numbers("number of physical names")?;
                need(&r, &n, 1, "$PhysicalNames")?;
                for _ in 0..n[0] {
                    let l = r.next("physical name")?;
                    let mut it = l.splitn(3, char::is_whitespace);
                    let dim = it.next().and_then(|t| t.parse::<usize>().ok());
                    let tag = it.next().and_then(|t| t.trim().parse::<i64>().ok());
                    let name = it.next().map(|t| t.trim().trim_matches('"').to_string());
                    match (dim, tag, name) {
                        (Some(d), Some(t), Some(nm)) => {
                            names.insert((d, t), nm);
                        }
                        _ => return Err(r.err(format!("malformed physical name \"{l}\""))),
                    }
                }
                r.expect("$EndPhysicalNames")?;
            }
            "$Entities" if v4 => {
                let c: Vec<usize> = r.numbers("entity counts")?;
                need(&r, &c, 4, "$Entities")?;
                for (dim, &count) in c.iter().enumerate().take(4) {
                    for _ in 0..count {
                        let v: Vec<f64> = r.numbers("entity")?;
                        let offset = if dim == 0 { 4 } else { 7 };
                        need(&r, &v, offset + 1, "entity")?;
                        let np = v[offset] as usize;
                        need(&r, &v, offset + 1 + np, "entity physical tags")?;
                        let phys = v[offset + 1..offset + 1 + np]
                            .iter()
                            .map(|&x| x as i64)
                            .collect();
                        entity_physicals.insert((dim, v[0] as i64), phys);
                    }
                }
                r.expect("$EndEntities")?;
            }
            "$Nodes" => {
                saw_nodes = true;
                let mut push = |r: &Reader, tag: usize, x: f64, y: f64, z: f64| -> Result<()> {
                    if node_tag_index.insert(tag, nodes.len()).is_some() {
                        return Err(r.err(format!("node tag {tag} appears twice")));
                    }
                    nodes.push([x, y, z]);
                    node_lines.push(r.line_no());
                    node_tags.push(tag);
                    Ok(())
                };
                if v4 {
                    let h: Vec<usize> = r.numbers("$Nodes header")?;
                    need(&r, &h, 4, "$Nodes header")?;
                    for _ in 0..h[0] {
                        let b: Vec<usize> = r.numbers("node block header")?;
                        need(&r, &b, 4, "node block header")?;
                        if b[2] != 0 {
                            return Err(r.err("parametric node coordinates are not supported"));
                        }
                        let mut tags = Vec::with_capacity(b[3]);
                        for _ in 0..b[3] {
                            let t: Vec<usize> = r.numbers("node tag")?;
                            need(&r, &t, 1, "node tag")?;
                            tags.push(t[0]);
                        }
                        for tag in tags {
                            let x: Vec<f64> = r.numbers("node coordinates")?;
                            need(&r, &x, 3, "node coordinates")?;
                            push(&r, tag, x[0], x[1], x[2])?;
                        }
                    }
                } else {
                    let h: Vec<usize> = r.numbers("number of nodes")?;
                    need(&r, &h, 1, "$Nodes")?;
                    for _ in 0..h[0] {
                        let x: Vec<f64> = r.numbers("node")?;
                        need(&r, &x, 4, "node")?;
                        push(&r, x[0] as usize, x[1], x[2], x[3])?;
                    }
                }
                r.expect("$EndNodes")?;
            }
            "$Elements" => {
                saw_elements = true;
                if v4 {
                    let h: Vec<usize> = r.numbers("$Elements header")?;
                    need(&r, &h, 4, "$Elements header")?;
                    for _ in 0..h[0] {
                        let b: Vec<i64> = r.numbers("element block header")?;
                        need(&r, &b, 4, "element block header")?;
                        let (dim, ent, kind) = (b[0] as usize, b[1], b[2] as usize);
                        let phys = entity_physicals
                            .get(&(dim, ent))
                            .cloned()
                            .unwrap_or_default();
                        for _ in 0..b[3] {
                            let v: Vec<usize> = r.numbers("element")?;
                            need(&r, &v, 2, "element")?;
                            raw.push((
                                dim,
                                RawElement {
                                    tag: v[0],
                                    kind,
                                    physicals: phys.clone(),
                                    nodes: v[1..].to_vec(),
                                    line: r.line_no(),
                                },
                            ));
                        }
                    }
                } else {
                    let h: Vec<usize> = r.numbers("number of elements")?;
                    need(&r, &h, 1, "$Elements")?;
                    for _ in 0..h[0] {
                        let v: Vec<i64> = r.numbers("element")?;
                        need(&r, &v, 3, "element")?;
                        let ntags = v[2] as usize;
                        need(&r, &v, 3 + ntags, "element tags")?;
                        let kind = v[1] as usize;
                        let dim = match kind {
                            15 => 0,
                            1 => 1,
                            2 | 3 => 2,
                            _ => 9,
                        };
                        raw.push((
                            dim,
                            RawElement {
                                tag: v[0] as usize,
                                kind,
                                physicals: if ntags > 0 && v[3] != 0 {
                                    vec![v[3]]
                                } else {
                                    vec![]
                                },
                                nodes: v[3 + ntags..].iter().map(|&x| x as usize).collect(),
                                line: r.line_no(),
                            },
                        ));
                    }
                }
                r.expect("$EndElements")?;
            }
            s if s.starts_with('$') && !s.starts_with("$End") => r.skip_section(s)?,
            s => return Err(r.err(format!("unexpected line \"{s}\" outside a section"))),
        }
    }
    if !saw_nodes || !saw_elements {
        return Err(r.err("the file has no $Nodes or no $Elements section"));
    }
    Ok(RawMesh {
        nodes,
        node_tags,
        node_lines,
        node_tag_index,
        elements: raw,
        names,
    })
}

pub use super::gmsh_shell::{parse_shell, read_shell, ShellGmsh};

/// Reads a Gmsh file.
pub fn read(path: &std::path::Path) -> Result<Mesh> {
    let text = std::fs::read_to_string(path).map_err(|source| StructError::Io {
        path: path.display().to_string(),
        source,
    })?;
    parse(&path.display().to_string(), &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two quadrangles [0,2] x [0,1] with a wetted bottom line and a clamped right side, in
    /// MSH 2.2 (written by hand following the Gmsh 2.2 format description).
    pub const MSH22: &str = r#"$MeshFormat
2.2 0 8
$EndMeshFormat
$PhysicalNames
3
1 1 "wetted"
1 2 "clamped"
2 3 "plate"
$EndPhysicalNames
$Nodes
6
1 0 0 0
2 1 0 0
3 2 0 0
4 0 1 0
5 1 1 0
6 2 1 0
$EndNodes
$Elements
5
1 1 2 1 1 1 2
2 1 2 1 1 2 3
3 1 2 2 2 3 6
4 3 2 3 1 1 2 5 4
5 3 2 3 1 2 3 6 5
$EndElements
"#;

    /// The same mesh in MSH 4.1 (entities: curve 1 bottom, curve 2 right, surface 1).
    pub const MSH41: &str = r#"$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
3
1 1 "wetted"
1 2 "clamped"
2 3 "plate"
$EndPhysicalNames
$Entities
0 2 1 0
1 0 0 0 2 0 0 1 1 0
2 2 0 0 2 1 0 1 2 0
1 0 0 0 2 1 0 1 3 0
$EndEntities
$Nodes
1 6 1 6
2 1 0 6
1
2
3
4
5
6
0 0 0
1 0 0
2 0 0
0 1 0
1 1 0
2 1 0
$EndNodes
$Elements
3 5 1 5
1 1 1 2
1 1 2
2 2 3
1 2 1 1
3 3 6
2 1 3 2
4 1 2 5 4
5 2 3 6 5
$EndElements
"#;

    #[test]
    fn both_formats_give_the_same_mesh() {
        let a = parse("a.msh", MSH22).unwrap();
        let b = parse("b.msh", MSH41).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.elements.len(), 2);
        assert_eq!(a.group_edges("wetted").unwrap().len(), 2);
        assert_eq!(a.group_nodes("clamped").unwrap(), vec![2, 5]);
        assert_eq!(a.group_elements("plate").unwrap(), &[0, 1]);
    }

    #[test]
    fn malformed_files_name_the_line() {
        let bad = MSH22.replace("2 1 0 0\n", "2 1 zero 0\n");
        let msg = parse("bad.msh", &bad).unwrap_err().to_string();
        assert!(
            msg.starts_with("bad.msh:13:") && msg.contains("zero"),
            "{msg}"
        );
        let bad = MSH22.replace("5 3 2 3 1 2 3 6 5", "5 9 2 3 1 2 3 6 5 7 8");
        let msg = parse("bad.msh", &bad).unwrap_err().to_string();
        assert!(msg.contains("element 5 has type 9"), "{msg}");
        let bad = MSH22.replace("2.2 0 8", "3.0 0 8");
        assert!(parse("bad.msh", &bad)
            .unwrap_err()
            .to_string()
            .contains("version 3.0"));
        let bad = MSH22.replace("3 2 0 0\n", "3 2 0 0.5\n");
        assert!(parse("bad.msh", &bad)
            .unwrap_err()
            .to_string()
            .contains("node 3 has z = 0.5"));
    }
}
