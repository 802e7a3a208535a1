//! ParaView output: VTK XML PolyData (`.vtp`) snapshots and a `.pvd` collection tying them to
//! simulation times.
//!
//! Both formats are plain XML written by hand (no external crates):
//!
//! * `.vtp` — `<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">` holding one
//!   `<PolyData><Piece NumberOfPoints=.. NumberOfVerts=.. NumberOfLines=.. NumberOfStrips=..
//!   NumberOfPolys=..>`. A piece has `<PointData>` (one `<DataArray>` per field),
//!   `<Points>` (one 3-component `Float64` `<DataArray>`), and the cell sections `<Lines>` /
//!   `<Polys>`, each a pair of `Int64` arrays named `connectivity` (point indices of all cells,
//!   concatenated) and `offsets` (index one past the last point of each cell in `connectivity`).
//!   All arrays use `format="ascii"`: values separated by whitespace.
//! * `.pvd` — `<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">` with a
//!   `<Collection>` of `<DataSet timestep=".." group="" part="0" file=".."/>` entries; `file` is
//!   relative to the directory of the `.pvd`.
//!
//! Floats are written with `{:e}` (Rust's shortest representation that round-trips exactly, in
//! scientific notation, e.g. `1.5e-3`), which VTK's ASCII reader parses. Non-finite values
//! (NaN, ±inf) cannot be read back by VTK, so they are written as `0`.

use std::fmt::Write as _;
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// One axisymmetric surface given by its meridian (r >= 0, z), from the top axis point to the
/// bottom one.
pub struct MeridianSurface<'a> {
    /// Surface name; written into an XML comment of the `.vtp` that maps `surface_id` to names.
    pub name: &'a str,
    /// Radial coordinates of the meridian nodes.
    pub r: &'a [f64],
    /// Axial coordinates of the meridian nodes (same length as `r`).
    pub z: &'a [f64],
    /// Per-node scalar fields (each slice has r.len() entries).
    pub point_data: Vec<(&'a str, &'a [f64])>,
}

/// Writes a VTK XML PolyData file (.vtp, ASCII, version 0.1, byte_order LittleEndian).
///
/// * `revolve_segments > 0`: each surface is revolved about the z axis into quads. Point
///   `i * revolve_segments + j` (plus the surface's point offset) is meridian node `i` at azimuth
///   `phi_j = j * 2 pi / revolve_segments`, at `(r cos phi_j, r sin phi_j, z)`. Nodes with
///   `r == 0` are still repeated per azimuth (the quads touching the axis are then degenerate,
///   which ParaView renders fine). The quad between nodes `i, i+1` and azimuths `j, j+1` is
///   `(i,j) (i+1,j) (i+1,j+1) (i,j+1)`; for a meridian running from top to bottom its normal
///   points away from the axis side enclosed by the meridian (outward for a bubble). A meridian
///   with `n` nodes gives `n * revolve_segments` points and `(n-1) * revolve_segments` quads,
///   written in `<Polys>`.
/// * `revolve_segments == 0`: each meridian is one polyline in the x-z plane (`x = r`, `y = 0`)
///   written in `<Lines>` (surfaces with fewer than two nodes get points but no line).
///
/// All surfaces go into one `<Piece>`. `<PointData>` carries every field name present in ANY
/// surface, in order of first appearance (a surface lacking a field writes 0.0 for it; if a
/// surface lists a name twice the first entry is used), plus an `Int32` field `surface_id`
/// (index of the surface in `surfaces`). Non-finite values are written as 0 (never as `NaN`).
///
/// Errors: `InvalidInput` if `z` or a field does not have `r.len()` entries; any I/O error.
pub fn write_vtp(
    path: &Path,
    surfaces: &[MeridianSurface],
    revolve_segments: usize,
) -> io::Result<()> {
    for (k, s) in surfaces.iter().enumerate() {
        if s.z.len() != s.r.len() {
            return Err(invalid(format!(
                "surface {k} ({}): r has {} entries but z has {}",
                s.name,
                s.r.len(),
                s.z.len()
            )));
        }
        for (name, values) in &s.point_data {
            if values.len() != s.r.len() {
                return Err(invalid(format!(
                    "surface {k} ({}): field {name} has {} entries, expected {}",
                    s.name,
                    values.len(),
                    s.r.len()
                )));
            }
        }
    }

    let revolved = revolve_segments > 0;
    // Points written per meridian node.
    let copies = revolve_segments.max(1);

    // Field names in order of first appearance over all surfaces.
    let mut field_names: Vec<&str> = Vec::new();
    for s in surfaces {
        for (name, _) in &s.point_data {
            if !field_names.contains(name) {
                field_names.push(name);
            }
        }
    }

    // Cells: connectivity (global point indices) and offsets (running end index).
    let mut connectivity: Vec<usize> = Vec::new();
    let mut offsets: Vec<usize> = Vec::new();
    let mut point_offset = 0usize;
    for s in surfaces {
        let n = s.r.len();
        if revolved {
            let m = revolve_segments;
            let p = |i: usize, j: usize| point_offset + i * m + j % m;
            for i in 0..n.saturating_sub(1) {
                for j in 0..m {
                    connectivity.extend_from_slice(&[
                        p(i, j),
                        p(i + 1, j),
                        p(i + 1, j + 1),
                        p(i, j + 1),
                    ]);
                    offsets.push(connectivity.len());
                }
            }
        } else if n >= 2 {
            connectivity.extend(point_offset..point_offset + n);
            offsets.push(connectivity.len());
        }
        point_offset += n * copies;
    }
    let n_points = point_offset;
    let n_cells = offsets.len();
    let (n_lines, n_polys) = if revolved { (0, n_cells) } else { (n_cells, 0) };

    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\"?>\n");
    out.push_str("<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    // Surface names, for the reader of the file (VTK ignores comments).
    out.push_str("<!-- surface_id:");
    for (k, s) in surfaces.iter().enumerate() {
        // "--" is not allowed inside an XML comment.
        let _ = write!(out, " {k}={}", s.name.replace("--", "- -"));
    }
    out.push_str(" -->\n");
    out.push_str("  <PolyData>\n");
    let _ = writeln!(
        out,
        "    <Piece NumberOfPoints=\"{n_points}\" NumberOfVerts=\"0\" NumberOfLines=\"{n_lines}\" \
         NumberOfStrips=\"0\" NumberOfPolys=\"{n_polys}\">"
    );

    // PointData: one Float64 array per field, then surface_id.
    out.push_str("      <PointData>\n");
    for name in &field_names {
        open_array(&mut out, "Float64", name, 1);
        for s in surfaces {
            let values = s
                .point_data
                .iter()
                .find(|(f, _)| f == name)
                .map(|(_, v)| *v);
            for i in 0..s.r.len() {
                let v = values.map_or(0.0, |v| v[i]);
                for _ in 0..copies {
                    push_f64(&mut out, v);
                }
            }
        }
        close_array(&mut out);
    }
    open_array(&mut out, "Int32", "surface_id", 1);
    for (k, s) in surfaces.iter().enumerate() {
        for _ in 0..s.r.len() * copies {
            let _ = write!(out, "{k} ");
        }
    }
    close_array(&mut out);
    out.push_str("      </PointData>\n");

    // Points.
    out.push_str("      <Points>\n");
    open_array(&mut out, "Float64", "Points", 3);
    for s in surfaces {
        for (&r, &z) in s.r.iter().zip(s.z) {
            for j in 0..copies {
                let phi = j as f64 * std::f64::consts::TAU / copies as f64;
                let (x, y) = if revolved {
                    (r * phi.cos(), r * phi.sin())
                } else {
                    (r, 0.0)
                };
                push_f64(&mut out, x);
                push_f64(&mut out, y);
                push_f64(&mut out, z);
            }
        }
    }
    close_array(&mut out);
    out.push_str("      </Points>\n");

    // Cells: Lines or Polys (the other section is left out; its count is 0).
    let section = if revolved { "Polys" } else { "Lines" };
    let _ = writeln!(out, "      <{section}>");
    open_array(&mut out, "Int64", "connectivity", 1);
    for c in &connectivity {
        let _ = write!(out, "{c} ");
    }
    close_array(&mut out);
    open_array(&mut out, "Int64", "offsets", 1);
    for o in &offsets {
        let _ = write!(out, "{o} ");
    }
    close_array(&mut out);
    let _ = writeln!(out, "      </{section}>");

    out.push_str("    </Piece>\n");
    out.push_str("  </PolyData>\n");
    out.push_str("</VTKFile>\n");

    let mut file = io::BufWriter::new(fs::File::create(path)?);
    file.write_all(out.as_bytes())?;
    file.flush()
}

/// A ParaView collection (.pvd) that is rewritten completely (to a temp file then renamed) after
/// every `add`, so it is always valid XML even if the run dies mid-way.
pub struct PvdWriter {
    path: PathBuf,
    /// (time, file relative to the .pvd's directory), in the order added.
    entries: Vec<(f64, String)>,
}

impl PvdWriter {
    /// Creates (or truncates) the collection at `path` and writes an empty valid collection.
    pub fn new(path: &Path) -> io::Result<Self> {
        let writer = PvdWriter {
            path: path.to_path_buf(),
            entries: Vec::new(),
        };
        writer.rewrite()?;
        Ok(writer)
    }

    /// Adds a `<DataSet timestep=time file=file/>` entry and rewrites the collection.
    /// `file` is relative to the .pvd's directory.
    pub fn add(&mut self, time: f64, file: &str) -> io::Result<()> {
        self.entries.push((time, file.to_string()));
        self.rewrite()
    }

    /// Path of the `.pvd` file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes the whole collection to `<path>.tmp` in the same directory, then renames it over
    /// `path` (atomic on POSIX file systems).
    fn rewrite(&self) -> io::Result<()> {
        let mut out = String::new();
        out.push_str("<?xml version=\"1.0\"?>\n");
        out.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
        out.push_str("  <Collection>\n");
        for (time, file) in &self.entries {
            let _ = writeln!(
                out,
                "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
                fmt_f64(*time),
                xml_escape(file)
            );
        }
        out.push_str("  </Collection>\n");
        out.push_str("</VTKFile>\n");

        let mut tmp_name = self.path.file_name().unwrap_or_default().to_os_string();
        tmp_name.push(".tmp");
        let tmp = self.path.with_file_name(tmp_name);
        {
            let mut file = io::BufWriter::new(fs::File::create(&tmp)?);
            file.write_all(out.as_bytes())?;
            file.flush()?;
        }
        fs::rename(&tmp, &self.path)
    }
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

/// Appends `<DataArray type=.. Name=.. NumberOfComponents=.. format="ascii">` and the start of
/// its value line.
fn open_array(out: &mut String, ty: &str, name: &str, components: usize) {
    let _ = write!(
        out,
        "        <DataArray type=\"{ty}\" Name=\"{}\" NumberOfComponents=\"{components}\" \
         format=\"ascii\">\n          ",
        xml_escape(name)
    );
}

fn close_array(out: &mut String) {
    out.push_str("\n        </DataArray>\n");
}

/// Appends a float (see [`fmt_f64`]) and a separating space.
fn push_f64(out: &mut String, v: f64) {
    out.push_str(&fmt_f64(v));
    out.push(' ');
}

/// Shortest round-trip representation in scientific notation (`1.25e-3`); non-finite -> `0`.
fn fmt_f64(v: f64) -> String {
    if v.is_finite() {
        format!("{v:e}")
    } else {
        "0".to_string()
    }
}

/// Escapes the five XML special characters for use in attribute values.
fn xml_escape(s: &str) -> String {
    let mut e = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => e.push_str("&amp;"),
            '<' => e.push_str("&lt;"),
            '>' => e.push_str("&gt;"),
            '"' => e.push_str("&quot;"),
            '\'' => e.push_str("&apos;"),
            _ => e.push(c),
        }
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A unique temporary directory removed on drop.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new() -> Self {
            static COUNTER: AtomicUsize = AtomicUsize::new(0);
            let n = COUNTER.fetch_add(1, Ordering::SeqCst);
            let dir =
                std::env::temp_dir().join(format!("bubblefsi-vtk-test-{}-{n}", std::process::id()));
            let _ = fs::remove_dir_all(&dir);
            fs::create_dir_all(&dir).unwrap();
            TempDir(dir)
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    /// Value of attribute `name` in the first tag starting with `tag`.
    fn attr(xml: &str, tag: &str, name: &str) -> String {
        let start = xml.find(tag).unwrap_or_else(|| panic!("no {tag}"));
        let end = start + xml[start..].find('>').unwrap();
        let t = &xml[start..end];
        let key = format!(" {name}=\"");
        let a = t.find(&key).unwrap_or_else(|| panic!("no {name} in {t}")) + key.len();
        t[a..a + t[a..].find('"').unwrap()].to_string()
    }

    /// (Name, NumberOfComponents, values) of every DataArray, in file order.
    fn data_arrays(xml: &str) -> Vec<(String, usize, Vec<String>)> {
        let mut arrays = Vec::new();
        let mut rest = xml;
        while let Some(start) = rest.find("<DataArray") {
            let tag_end = start + rest[start..].find('>').unwrap();
            let tag = &rest[start..=tag_end];
            let name = attr(tag, "<DataArray", "Name");
            let comps: usize = attr(tag, "<DataArray", "NumberOfComponents")
                .parse()
                .unwrap();
            let close = tag_end + rest[tag_end..].find("</DataArray>").unwrap();
            let values = rest[tag_end + 1..close]
                .split_whitespace()
                .map(String::from)
                .collect();
            arrays.push((name, comps, values));
            rest = &rest[close..];
        }
        arrays
    }

    /// Half a unit sphere meridian with 5 nodes, top to bottom.
    fn sphere_meridian() -> (Vec<f64>, Vec<f64>) {
        let theta: Vec<f64> = (0..5)
            .map(|i| i as f64 * std::f64::consts::PI / 4.0)
            .collect();
        let mut r: Vec<f64> = theta.iter().map(|t| t.sin().abs()).collect();
        r[0] = 0.0;
        r[4] = 0.0;
        let z = theta.iter().map(|t| t.cos()).collect();
        (r, z)
    }

    fn check_arrays(xml: &str, n_points: usize, n_cells: usize, n_conn: usize) {
        let arrays = data_arrays(xml);
        assert!(!arrays.is_empty());
        for (name, comps, values) in &arrays {
            let expected = match name.as_str() {
                "connectivity" => n_conn,
                "offsets" => n_cells,
                _ => n_points * comps,
            };
            assert_eq!(values.len(), expected, "array {name}");
            for v in values {
                assert!(
                    v.parse::<f64>().unwrap().is_finite(),
                    "array {name}: value {v}"
                );
            }
        }
        assert!(!xml.to_lowercase().contains("nan"));
    }

    #[test]
    fn revolved_sphere_has_quads() {
        let dir = TempDir::new();
        let (r, z) = sphere_meridian();
        let phi = [0.0, 1.0, f64::NAN, 3.0, 4.0];
        let surfaces = [MeridianSurface {
            name: "bubble",
            r: &r,
            z: &z,
            point_data: vec![("phi", &phi)],
        }];
        let path = dir.0.join("s.vtp");
        write_vtp(&path, &surfaces, 8).unwrap();
        let xml = fs::read_to_string(&path).unwrap();
        assert!(xml.starts_with("<?xml"));
        assert!(
            xml.contains("<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">")
        );
        assert!(xml.trim_end().ends_with("</VTKFile>"));
        assert_eq!(attr(&xml, "<Piece", "NumberOfPoints"), "40");
        assert_eq!(attr(&xml, "<Piece", "NumberOfPolys"), "32");
        assert_eq!(attr(&xml, "<Piece", "NumberOfLines"), "0");
        assert!(xml.contains("<Polys>") && !xml.contains("<Lines>"));
        check_arrays(&xml, 40, 32, 4 * 32);

        // Offsets end at the connectivity length; indices are in range.
        let arrays = data_arrays(&xml);
        let conn = &arrays.iter().find(|a| a.0 == "connectivity").unwrap().2;
        let offs = &arrays.iter().find(|a| a.0 == "offsets").unwrap().2;
        assert_eq!(offs.last().unwrap().parse::<usize>().unwrap(), conn.len());
        assert!(conn.iter().all(|c| c.parse::<usize>().unwrap() < 40));

        // Revolved points lie on the unit sphere; the equator node at azimuth 2 pi / 8.
        let pts: Vec<f64> = arrays
            .iter()
            .find(|a| a.0 == "Points")
            .unwrap()
            .2
            .iter()
            .map(|v| v.parse().unwrap())
            .collect();
        for p in pts.chunks(3) {
            let norm = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            assert!((norm - 1.0).abs() < 1e-12);
        }
        let eq = &pts[3 * (2 * 8 + 1)..3 * (2 * 8 + 1) + 3];
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((eq[0] - h).abs() < 1e-12 && (eq[1] - h).abs() < 1e-12 && eq[2].abs() < 1e-12);
    }

    #[test]
    fn unrevolved_meridian_is_one_line() {
        let dir = TempDir::new();
        let (r, z) = sphere_meridian();
        let phi = [0.5; 5];
        let surfaces = [MeridianSurface {
            name: "bubble",
            r: &r,
            z: &z,
            point_data: vec![("phi", &phi)],
        }];
        let path = dir.0.join("l.vtp");
        write_vtp(&path, &surfaces, 0).unwrap();
        let xml = fs::read_to_string(&path).unwrap();
        assert_eq!(attr(&xml, "<Piece", "NumberOfPoints"), "5");
        assert_eq!(attr(&xml, "<Piece", "NumberOfLines"), "1");
        assert_eq!(attr(&xml, "<Piece", "NumberOfPolys"), "0");
        assert!(xml.contains("<Lines>") && !xml.contains("<Polys>"));
        check_arrays(&xml, 5, 1, 5);
        // y = 0 for every point.
        let arrays = data_arrays(&xml);
        let pts = &arrays.iter().find(|a| a.0 == "Points").unwrap().2;
        assert!(pts.chunks(3).all(|p| p[1].parse::<f64>().unwrap() == 0.0));
    }

    #[test]
    fn fields_are_merged_over_surfaces() {
        let dir = TempDir::new();
        let (r, z) = sphere_meridian();
        let (r2, z2) = (vec![1.0, 2.0, 3.0], vec![-1.0, -1.0, -1.0]);
        let phi = [1.0, 2.0, 3.0, 4.0, 5.0];
        let p = [7.0, 8.0, 9.0];
        let surfaces = [
            MeridianSurface {
                name: "bubble",
                r: &r,
                z: &z,
                point_data: vec![("phi", &phi)],
            },
            MeridianSurface {
                name: "wall",
                r: &r2,
                z: &z2,
                point_data: vec![("pressure", &p)],
            },
        ];
        let path = dir.0.join("m.vtp");
        write_vtp(&path, &surfaces, 4).unwrap();
        let xml = fs::read_to_string(&path).unwrap();
        // 8 * 4 points, (4 + 2) * 4 quads.
        assert_eq!(attr(&xml, "<Piece", "NumberOfPoints"), "32");
        assert_eq!(attr(&xml, "<Piece", "NumberOfPolys"), "24");
        check_arrays(&xml, 32, 24, 96);
        let arrays = data_arrays(&xml);
        let get = |n: &str| -> Vec<f64> {
            arrays
                .iter()
                .find(|a| a.0 == n)
                .unwrap()
                .2
                .iter()
                .map(|v| v.parse().unwrap())
                .collect()
        };
        let phi_out = get("phi");
        assert_eq!(&phi_out[..4], &[1.0; 4]);
        assert!(phi_out[20..].iter().all(|&v| v == 0.0));
        let p_out = get("pressure");
        assert!(p_out[..20].iter().all(|&v| v == 0.0));
        assert_eq!(&p_out[20..24], &[7.0; 4]);
        let ids = get("surface_id");
        assert!(ids[..20].iter().all(|&v| v == 0.0) && ids[20..].iter().all(|&v| v == 1.0));
        assert!(xml.contains("Name=\"surface_id\"") && xml.contains("type=\"Int32\""));

        // Mismatched field length is rejected.
        let bad = [MeridianSurface {
            name: "b",
            r: &r2,
            z: &z2,
            point_data: vec![("phi", &phi)],
        }];
        let err = write_vtp(&dir.0.join("bad.vtp"), &bad, 0).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
    }

    #[test]
    fn pvd_lists_datasets() {
        let dir = TempDir::new();
        let path = dir.0.join("run.pvd");
        let mut pvd = PvdWriter::new(&path).unwrap();
        let empty = fs::read_to_string(&path).unwrap();
        assert!(empty.starts_with("<?xml"));
        assert!(empty.contains("<VTKFile type=\"Collection\""));
        assert!(empty.contains("<Collection>") && empty.contains("</Collection>"));
        assert!(!empty.contains("<DataSet"));

        pvd.add(0.0, "snap_0000.vtp").unwrap();
        pvd.add(1.25e-3, "snap_0001.vtp").unwrap();
        let xml = fs::read_to_string(&path).unwrap();
        assert!(xml.starts_with("<?xml"));
        let open = xml.find("<VTKFile type=\"Collection\"").unwrap();
        let close = xml.rfind("</VTKFile>").unwrap();
        assert!(open < close && xml.trim_end().ends_with("</VTKFile>"));
        assert_eq!(xml.matches("<VTKFile").count(), 1);
        assert_eq!(xml.matches("<DataSet").count(), 2);
        let sets: Vec<&str> = xml.lines().filter(|l| l.contains("<DataSet")).collect();
        assert_eq!(attr(sets[0], "<DataSet", "file"), "snap_0000.vtp");
        assert_eq!(attr(sets[1], "<DataSet", "file"), "snap_0001.vtp");
        assert_eq!(
            attr(sets[0], "<DataSet", "timestep")
                .parse::<f64>()
                .unwrap(),
            0.0
        );
        assert_eq!(
            attr(sets[1], "<DataSet", "timestep")
                .parse::<f64>()
                .unwrap(),
            1.25e-3
        );
        assert!(sets.iter().all(|l| l.trim_end().ends_with("/>")));
        // No temp file left behind.
        assert_eq!(fs::read_dir(&dir.0).unwrap().count(), 1);
    }
}
