//! The run directory: `history.csv` (one row per step, flushed as it goes), `bubble.pvd` with
//! `.vtp` surfaces and `contours.csv` (the same meridians as plain rows, for plots) and
//! `summary.json` (written atomically, also on failure). Whatever was
//! written before a failure stays readable.

use super::vtk::{write_vtp, MeridianSurface, PvdWriter};
use crate::driver::{Observer, ObserverError};
use crate::dynamics::{Diagnostics, Simulation};
use crate::input::FluidInput;
use crate::scales::Scales;
use crate::scene::ProbeLocation;
use crate::summary::Summary;
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes the per-step outputs of a run.
pub struct RunWriter {
    dir: PathBuf,
    scales: Scales,
    /// `history.csv`, written only in whole lines (a reader never sees half a row).
    history: File,
    /// Rows not yet written (flushed every 20 steps and at the end).
    history_rows: String,
    pvd: Option<PvdWriter>,
    vtk_interval: usize,
    revolve: usize,
    steps_seen: usize,
    last_vtk_step: Option<usize>,
    body_names: Vec<String>,
    /// `contours.csv`: step, time, surface, node, r, z of every meridian node at the `.vtp`
    /// steps (none when `vtk_interval` is 0).
    contours: Option<BufWriter<File>>,
    /// Structure-driven bodies (indices into the scene's bodies) whose displacements from
    /// step 0 go into `history.csv`: `uz_<body>_m` of the body's first (top axis) node and
    /// `ur_max_<body>_m`, the largest radial displacement (outward positive) of its off-axis
    /// nodes (then `uz_<probe>_m` of the probes on those bodies).
    displaced: Vec<usize>,
    /// Probes on nodes of structure-driven bodies (body, node): `uz_<probe>_m`, the axial
    /// displacement of the probe's node.
    displaced_probes: Vec<(usize, usize)>,
    /// Node positions (r, z, nondimensional) of every body at step 0: the reference of the
    /// displacements.
    body_reference: Option<Vec<(Vec<f64>, Vec<f64>)>>,
    /// `history.csv`'s column names (a non-finite value is named by its column).
    columns: Vec<String>,
}

/// Why a run's outputs could not be written (or its case file read).
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A file or directory of the run could not be created or written.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// `summary.json` could not be encoded.
    #[error("{0}")]
    SummaryJson(#[from] serde_json::Error),
    /// The case file could not be read.
    #[error("cannot read case file {}: {source}", .path.display())]
    ReadCase {
        /// The case file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
}

/// An output error stops the run; the run's error names it.
impl From<OutputError> for ObserverError {
    fn from(e: OutputError) -> Self {
        ObserverError::from(e.to_string())
    }
}

fn io_err(path: &Path, source: std::io::Error) -> OutputError {
    OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

impl RunWriter {
    /// Creates the directory and the files that exist from the start.
    pub fn create(dir: &Path, input: &FluidInput) -> Result<Self, OutputError> {
        fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
        let s = input.scales;
        let body_names = input.body_names();
        let hp = dir.join("history.csv");
        let mut history = File::create(&hp).map_err(|e| io_err(&hp, e))?;
        let mut header = String::from(
            "step,t_s,dt_s,volume_m3,equivalent_radius_m,z_top_m,z_bottom_m,uz_top_m_s,uz_bottom_m_s,phi_top_m2_s,phi_bottom_m2_s,kelvin_impulse_z_n_s,gas_pressure_pa,kinetic_energy_j,energy_j,energy_drift",
        );
        for pr in &input.scene.probes {
            header += &format!(",p_{}_pa", pr.name);
        }
        for b in &body_names {
            header += &format!(",force_z_{}_n", b);
        }
        let displaced: Vec<usize> = input.structures.iter().map(|s| s.body).collect();
        for &b in &displaced {
            let name = &body_names[b];
            header += &format!(",uz_{name}_m,ur_max_{name}_m");
        }
        let mut displaced_probes = Vec::new();
        for pr in &input.scene.probes {
            if let ProbeLocation::BodyNode { body, node } = pr.location {
                if displaced.contains(&body) {
                    header += &format!(",uz_{}_m", pr.name);
                    displaced_probes.push((body, node));
                }
            }
        }
        let columns = header.split(',').map(String::from).collect();
        history
            .write_all(format!("{header}\n").as_bytes())
            .map_err(|e| io_err(&hp, e))?;
        let vtk_interval = input.output.vtk_interval;
        let (pvd, contours) = if vtk_interval > 0 {
            let cp = dir.join("contours.csv");
            let mut contours = BufWriter::new(File::create(&cp).map_err(|e| io_err(&cp, e))?);
            writeln!(contours, "step,t_s,surface,node,r_m,z_m").map_err(|e| io_err(&cp, e))?;
            (
                Some(PvdWriter::new(&dir.join("bubble.pvd")).map_err(|e| io_err(dir, e))?),
                Some(contours),
            )
        } else {
            (None, None)
        };
        Ok(RunWriter {
            dir: dir.to_path_buf(),
            scales: s,
            history,
            history_rows: String::new(),
            pvd,
            vtk_interval,
            revolve: input.output.revolve_segments,
            steps_seen: 0,
            last_vtk_step: None,
            columns,
            body_names,
            contours,
            displaced,
            displaced_probes,
            body_reference: None,
        })
    }

    fn write_surfaces(&mut self, sim: &Simulation, step: usize) -> Result<(), OutputError> {
        let Some(pvd) = self.pvd.as_mut() else {
            return Ok(());
        };
        let s = self.scales;
        let snap = sim.snapshot();
        let (r, z, phi) = sim.bubble_state();
        let rs: Vec<f64> = r.iter().map(|v| v * s.length_m).collect();
        let zs: Vec<f64> = z.iter().map(|v| v * s.length_m).collect();
        let pot: Vec<f64> = phi
            .iter()
            .map(|v| v * s.length_m * s.velocity_m_s())
            .collect();
        let vn: Vec<f64> = snap.solution.psi[0]
            .iter()
            .map(|v| v * s.velocity_m_s())
            .collect();
        // per body: r, z, potential, pressure
        type BodyFields = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);
        let mut body_data: Vec<BodyFields> = Vec::new();
        for (bi, kin) in snap.bodies.iter().enumerate() {
            let pot_b: Vec<f64> = (0..kin.len())
                .map(|j| snap.solution.phi[sim.body_node(bi, j)] * s.length_m * s.velocity_m_s())
                .collect();
            let pres: Vec<f64> = match sim.pressures() {
                Some(p) => p.bodies[bi].iter().map(|v| v * s.pressure_pa).collect(),
                None => vec![0.0; kin.len()],
            };
            body_data.push((
                kin.component(0).iter().map(|v| v * s.length_m).collect(),
                kin.component(1).iter().map(|v| v * s.length_m).collect(),
                pot_b,
                pres,
            ));
        }
        let mut surfaces = vec![MeridianSurface {
            name: "bubble",
            r: &rs,
            z: &zs,
            point_data: vec![
                ("potential_m2_s", &pot[..]),
                ("normal_velocity_m_s", &vn[..]),
            ],
        }];
        for (bi, d) in body_data.iter().enumerate() {
            surfaces.push(MeridianSurface {
                name: &self.body_names[bi],
                r: &d.0,
                z: &d.1,
                point_data: vec![("potential_m2_s", &d.2[..]), ("pressure_pa", &d.3[..])],
            });
        }
        if let Some(out) = self.contours.as_mut() {
            let path = self.dir.join("contours.csv");
            append_contours(out, &path, step, snap.t * s.time_s, &surfaces)?;
        }
        let file = format!("bubble_{step:06}.vtp");
        let path = self.dir.join(&file);
        write_vtp(&path, &surfaces, self.revolve).map_err(|e| io_err(&path, e))?;
        pvd.add(snap.t * s.time_s, &file)
            .map_err(|e| io_err(&path, e))?;
        self.last_vtk_step = Some(step);
        Ok(())
    }

    /// Writes the final surface (if not already written) and flushes everything.
    pub fn finish(&mut self, sim: Option<&Simulation>) -> Result<(), OutputError> {
        if let Some(sim) = sim {
            let step = self.steps_seen.saturating_sub(1);
            if self.last_vtk_step != Some(step) {
                self.write_surfaces(sim, step)?;
            }
        }
        self.flush_history()
    }

    /// Appends the rows held back to `history.csv` in one write.
    fn flush_history(&mut self) -> Result<(), OutputError> {
        if self.history_rows.is_empty() {
            return Ok(());
        }
        let written = self.history.write_all(self.history_rows.as_bytes());
        self.history_rows.clear();
        written.map_err(|e| io_err(&self.dir.join("history.csv"), e))
    }

    /// The run directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

impl Observer for RunWriter {
    fn on_step(&mut self, sim: &Simulation, d: &Diagnostics) -> Result<(), ObserverError> {
        let s = self.scales;
        let step = self.steps_seen;
        self.steps_seen += 1;
        let e_scale = crate::driver::energy_scale(sim.scene().bubble.vapour_pressure);
        let e0 = sim.initial_energy();
        let mut line = format!(
            "{step},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            Num(d.t * s.time_s),
            Num(d.dt * s.time_s),
            Num(d.volume * s.volume_m3()),
            Num(d.equivalent_radius * s.length_m),
            Num(d.z_top * s.length_m),
            Num(d.z_bottom * s.length_m),
            Num(d.uz_top * s.velocity_m_s()),
            Num(d.uz_bottom * s.velocity_m_s()),
            Num(d.phi_top * s.length_m * s.velocity_m_s()),
            Num(d.phi_bottom * s.length_m * s.velocity_m_s()),
            Num(d.kelvin_impulse_z * s.impulse_n_s()),
            Num(d.gas_pressure * s.pressure_pa),
            Num(d.kinetic_energy * s.energy_j()),
            Num(d.total_energy * s.energy_j()),
            Num((d.total_energy - e0) / e_scale),
        );
        for p in &d.probe_pressures {
            line += &format!(",{}", Num(p * s.pressure_pa));
        }
        if let Some(p) = sim.pressures() {
            for f in &p.forces_z {
                line += &format!(",{}", Num(f * s.force_n()));
            }
        }
        if !self.displaced.is_empty() {
            let bodies = &sim.snapshot().bodies;
            let reference = self.body_reference.get_or_insert_with(|| {
                bodies
                    .iter()
                    .map(|k| (k.component(0), k.component(1)))
                    .collect()
            });
            for &b in &self.displaced {
                let (r0, z0) = &reference[b];
                let (r, z) = (bodies[b].component(0), bodies[b].component(1));
                let uz = z.first().zip(z0.first()).map_or(0.0, |(z, z0)| z - z0);
                // the largest radial displacement (outward positive) of the off-axis nodes
                let ur = r
                    .iter()
                    .zip(r0)
                    .filter(|(_, r0)| **r0 > 0.0)
                    .map(|(r, r0)| r - r0)
                    .fold(None, |m: Option<f64>, u| Some(m.map_or(u, |m| m.max(u))))
                    .unwrap_or(0.0);
                line += &format!(",{},{}", Num(uz * s.length_m), Num(ur * s.length_m));
            }
            for &(b, j) in &self.displaced_probes {
                let uz = bodies[b].point(j)[1] - reference[b].1[j];
                line += &format!(",{}", Num(uz * s.length_m));
            }
        }
        if let Some((column, v)) = first_non_finite(&line, &self.columns) {
            // no NaN or infinity reaches an output file: the run stops at this step
            let message = format!(
                "non-finite value {v} of {column} at step {step} (t = {:.6} T = {:.6e} s): the run stops before writing it",
                d.t,
                d.t * s.time_s
            );
            self.flush_history()?;
            return Err(ObserverError::from(message));
        }
        self.history_rows += &line;
        self.history_rows.push('\n');
        if self.steps_seen.is_multiple_of(20) {
            self.flush_history()?;
        }
        if self.vtk_interval > 0 && step.is_multiple_of(self.vtk_interval) {
            self.write_surfaces(sim, step)?;
        }
        Ok(())
    }
}

/// The first field of a `history.csv` row that is not a finite number, with its column's name
/// (from `columns`, the header's).
fn first_non_finite<'a>(row: &'a str, columns: &'a [String]) -> Option<(&'a str, &'a str)> {
    row.split(',')
        .enumerate()
        .find(|(_, v)| !v.parse::<f64>().is_ok_and(f64::is_finite))
        .map(|(c, v)| (columns.get(c).map_or("?", String::as_str), v))
}

/// Appends the meridians of one `.vtp` step to `contours.csv` (flushed, so that a run that
/// stops later keeps them).
fn append_contours(
    out: &mut BufWriter<File>,
    path: &Path,
    step: usize,
    t_s: f64,
    surfaces: &[MeridianSurface],
) -> Result<(), OutputError> {
    let mut text = String::new();
    for s in surfaces {
        for (j, (r, z)) in s.r.iter().zip(s.z).enumerate() {
            text += &format!(
                "{step},{},{},{j},{},{}\n",
                Num(t_s),
                s.name,
                Num(*r),
                Num(*z)
            );
        }
    }
    out.write_all(text.as_bytes())
        .and_then(|_| out.flush())
        .map_err(|e| io_err(path, e))
}

/// A number as `history.csv` and `contours.csv` write it: the shortest decimal that reads back
/// to the same value, in exponent form (`1.5e200`, `2e-12`) where the plain one would run to
/// long strings of zeros (|x| >= 1e15 or 0 < |x| < 1e-9).
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if a.is_finite() && a != 0.0 && !(1e-9..1e15).contains(&a) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

/// Writes `summary.json` atomically (temporary file, then rename).
pub fn write_summary(dir: &Path, summary: &Summary) -> Result<(), OutputError> {
    let text = serde_json::to_string_pretty(summary)?;
    let tmp = dir.join(".summary.json.tmp");
    let path = dir.join("summary.json");
    fs::write(&tmp, text + "\n").map_err(|e| io_err(&tmp, e))?;
    fs::rename(&tmp, &path).map_err(|e| io_err(&path, e))
}

/// Reads a case file.
pub fn read_case(path: &Path) -> Result<String, OutputError> {
    fs::read_to_string(path).map_err(|source| OutputError::ReadCase {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::{first_non_finite, Num};

    /// A history row with a NaN or an infinity is named by its column and value (the run stops
    /// there instead of writing it); finite rows pass.
    #[test]
    fn a_non_finite_history_value_is_named_by_its_column() {
        let columns: Vec<String> = ["step", "t_s", "volume_m3", "kinetic_energy_j"]
            .map(String::from)
            .to_vec();
        let row = |v: f64| format!("3,{},{},{}", Num(0.1), Num(v), Num(2.0));
        assert_eq!(first_non_finite(&row(1.0), &columns), None);
        assert_eq!(first_non_finite(&row(1e300), &columns), None);
        let inf = row(f64::INFINITY);
        assert_eq!(first_non_finite(&inf, &columns), Some(("volume_m3", "inf")));
        let nan = format!("3,0.1,1.0,{}", Num(f64::NAN));
        assert_eq!(
            first_non_finite(&nan, &columns),
            Some(("kinetic_energy_j", "NaN"))
        );
    }

    /// Huge and tiny values are written compactly (they were 200-digit decimals), ordinary ones
    /// as before, and every one reads back to the same f64 (as the figures' readers parse it).
    #[test]
    fn history_numbers_are_compact_and_read_back_exactly() {
        let cases = [
            (1.5e200, "1.5e200"),
            (-2.5e15, "-2.5e15"),
            (1e-300, "1e-300"),
            (0.0, "0"),
            (0.99, "0.99"),
            (-123456.75, "-123456.75"),
            (3.2e-7, "0.00000032"),
        ];
        for (x, text) in cases {
            let written = Num(x).to_string();
            assert_eq!(written, text);
            assert_eq!(written.parse::<f64>().unwrap(), x);
        }
        assert!(Num(1e200).to_string().len() < 10);
    }
}
