//! VTK XML output (ASCII): one `.vtu` UnstructuredGrid per step (points (r, z, 0), quads as
//! cell type 9, triangles as 5; point data displacement and velocity, cell data stress) and
//! the `structure.pvd` collection that gives ParaView the time series.

use crate::error::{Result, StructError};
use crate::mesh::Mesh;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> StructError + '_ {
    move |source| StructError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// VTK XML text of one step.
pub fn vtu_string(
    mesh: &Mesh,
    displacement_m: &[[f64; 2]],
    velocity_m_s: &[[f64; 2]],
    stress_pa: &[[f64; 4]],
) -> String {
    let nn = mesh.nodes_rz_m.len();
    let ne = mesh.elements.len();
    let mut s = String::new();
    let _ = writeln!(s, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(
        s,
        r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian">"#
    );
    let _ = writeln!(s, "<UnstructuredGrid>");
    let _ = writeln!(s, r#"<Piece NumberOfPoints="{nn}" NumberOfCells="{ne}">"#);
    let _ = writeln!(
        s,
        r#"<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">"#
    );
    for p in &mesh.nodes_rz_m {
        let _ = writeln!(s, "{:e} {:e} 0", p[0], p[1]);
    }
    let _ = writeln!(s, "</DataArray></Points>");
    let _ = writeln!(s, "<Cells>");
    let _ = writeln!(
        s,
        r#"<DataArray type="Int64" Name="connectivity" format="ascii">"#
    );
    for el in &mesh.elements {
        let k = if el.is_triangle() { 3 } else { 4 };
        let line: Vec<String> = el.nodes[..k].iter().map(|n| n.to_string()).collect();
        let _ = writeln!(s, "{}", line.join(" "));
    }
    let _ = writeln!(s, "</DataArray>");
    let _ = writeln!(
        s,
        r#"<DataArray type="Int64" Name="offsets" format="ascii">"#
    );
    let mut off = 0;
    for el in &mesh.elements {
        off += if el.is_triangle() { 3 } else { 4 };
        let _ = write!(s, "{off} ");
    }
    let _ = writeln!(s, "\n</DataArray>");
    let _ = writeln!(s, r#"<DataArray type="UInt8" Name="types" format="ascii">"#);
    for el in &mesh.elements {
        let _ = write!(s, "{} ", if el.is_triangle() { 5 } else { 9 });
    }
    let _ = writeln!(s, "\n</DataArray>");
    let _ = writeln!(s, "</Cells>");
    let _ = writeln!(s, r#"<PointData Vectors="displacement_m">"#);
    for (name, v) in [
        ("displacement_m", displacement_m),
        ("velocity_m_s", velocity_m_s),
    ] {
        let _ = writeln!(
            s,
            r#"<DataArray type="Float64" Name="{name}" NumberOfComponents="3" format="ascii">"#
        );
        for d in v {
            let _ = writeln!(s, "{:e} {:e} 0", d[0], d[1]);
        }
        let _ = writeln!(s, "</DataArray>");
    }
    let _ = writeln!(s, "</PointData>");
    let _ = writeln!(s, "<CellData>");
    let _ = writeln!(
        s,
        r#"<DataArray type="Float64" Name="stress_rr_zz_tt_rz_pa" NumberOfComponents="4" format="ascii">"#
    );
    for t in stress_pa {
        let _ = writeln!(s, "{:e} {:e} {:e} {:e}", t[0], t[1], t[2], t[3]);
    }
    let _ = writeln!(s, "</DataArray>");
    let _ = writeln!(
        s,
        r#"<DataArray type="Float64" Name="von_mises_pa" format="ascii">"#
    );
    for t in stress_pa {
        let vm = (0.5 * ((t[0] - t[1]).powi(2) + (t[1] - t[2]).powi(2) + (t[2] - t[0]).powi(2))
            + 3.0 * t[3] * t[3])
            .sqrt();
        let _ = writeln!(s, "{vm:e}");
    }
    let _ = writeln!(s, "</DataArray>");
    let _ = writeln!(s, "</CellData>");
    let _ = writeln!(s, "</Piece>\n</UnstructuredGrid>\n</VTKFile>");
    s
}

/// Writes `structure_NNNNN.vtu` files and keeps `structure.pvd` up to date in a directory.
pub struct PvdWriter {
    dir: PathBuf,
    entries: Vec<(f64, String)>,
}

impl PvdWriter {
    /// Creates the directory if needed.
    pub fn new(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        Ok(PvdWriter {
            dir: dir.to_path_buf(),
            entries: Vec::new(),
        })
    }

    /// Writes one step and rewrites the collection (readable after every step).
    pub fn write_step(
        &mut self,
        time_s: f64,
        mesh: &Mesh,
        displacement_m: &[[f64; 2]],
        velocity_m_s: &[[f64; 2]],
        stress_pa: &[[f64; 4]],
    ) -> Result<()> {
        let name = format!("structure_{:05}.vtu", self.entries.len());
        let path = self.dir.join(&name);
        std::fs::write(
            &path,
            vtu_string(mesh, displacement_m, velocity_m_s, stress_pa),
        )
        .map_err(io_err(&path))?;
        self.entries.push((time_s, name));
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
        for (t, f) in &self.entries {
            let _ = writeln!(
                s,
                r#"<DataSet timestep="{t:e}" group="" part="0" file="{f}"/>"#
            );
        }
        s.push_str("</Collection>\n</VTKFile>\n");
        let pvd = self.dir.join("structure.pvd");
        std::fs::write(&pvd, s).map_err(io_err(&pvd))
    }
}
