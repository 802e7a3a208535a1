//! Figures and comparison tables of runs (`bubblefsi plot`, and the end of `bubblefsi run`),
//! made from what a run directory holds: `history.csv`, `contours.csv`, `summary.json` and
//! `case.resolved.toml`. Every figure is written as SVG and as PNG with the same stem.

mod compare;
mod contours;
mod displacements;
mod extrema;
mod inputs;

use crate::plot::{write_plot, Figure, PlotError, Series};
use crate::CommandError;
use compare::{write_comparison, Run};
use contours::{parse_contours, write_contour_figure};
use displacements::displacement_phases;
pub use displacements::{displacement_events, DisplacementEvent};
pub use extrema::{collapse_peak, first_max_index, first_min_after_max, max_of};
use std::path::{Path, PathBuf};

/// Options of the figures.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotOptions {
    /// Factor on the bodies' displacements in the contour figure (1: true scale).
    pub exaggeration: f64,
}

impl Default for PlotOptions {
    fn default() -> Self {
        PlotOptions { exaggeration: 1.0 }
    }
}

/// Why a run's figures or tables could not be made.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// A run's file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// `history.csv` has no header line.
    #[error("{} is empty", path.display())]
    EmptyHistory {
        /// The file.
        path: PathBuf,
    },
    /// `history.csv` has its header but no complete data line.
    #[error("{} has no data rows", path.display())]
    NoDataRows {
        /// The file.
        path: PathBuf,
    },
    /// `history.csv` lacks a column every figure needs.
    #[error("{} has no column {column}", path.display())]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The column.
        column: &'static str,
    },
    /// A table or a directory could not be written.
    #[error("{}: {source}", path.display())]
    Write {
        /// The directory or file.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// A figure could not be drawn or written.
    #[error("{}: {source}", path.display())]
    Plot {
        /// The figure's file.
        path: PathBuf,
        /// Why.
        source: PlotError,
    },
}

/// Contour figures show this many instants (evenly spaced in time, first and last included).
const CONTOUR_FRAMES: usize = 10;

/// Default directory of the comparison of several runs.
pub const DEFAULT_COMPARE_DIR: &str = "results/compare";

/// The numeric columns of a `history.csv`.
struct History {
    names: Vec<String>,
    /// One row per parsed line, `names.len()` values each.
    rows: Vec<Vec<f64>>,
}

impl History {
    /// Parses CSV text: the first non-empty line names the columns; data lines with the wrong
    /// number of fields or a field that is not a number are skipped (a run stopped while
    /// writing leaves a partial last line).
    fn parse(text: &str) -> Option<History> {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let names: Vec<String> = lines
            .next()?
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let rows = lines
            .filter_map(|l| {
                let row: Vec<f64> = l
                    .split(',')
                    .map(|s| s.trim().parse::<f64>())
                    .collect::<Result<_, _>>()
                    .ok()?;
                (row.len() == names.len()).then_some(row)
            })
            .collect();
        Some(History { names, rows })
    }

    fn column(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    fn values(&self, c: usize) -> Vec<f64> {
        self.rows.iter().map(|r| r[c]).collect()
    }

    fn named(&self, name: &str) -> Option<Vec<f64>> {
        self.column(name).map(|c| self.values(c))
    }

    /// (x, y) points of two columns, x scaled by `x_scale`.
    fn points(&self, x: usize, y: usize, x_scale: f64) -> Vec<(f64, f64)> {
        self.rows.iter().map(|r| (r[x] * x_scale, r[y])).collect()
    }

    /// Probe names of the `p_<name>_pa` columns, in column order.
    fn probes(&self) -> Vec<String> {
        self.names
            .iter()
            .filter_map(|n| probe_name(n).map(str::to_string))
            .collect()
    }
}

/// Probe name of a `p_<name>_pa` column.
fn probe_name(column: &str) -> Option<&str> {
    column
        .strip_prefix("p_")?
        .strip_suffix("_pa")
        .filter(|n| !n.is_empty())
}

/// Reads and parses `dir/history.csv`; errors name the file.
fn read_history(dir: &Path) -> Result<History, FigureError> {
    let path = dir.join("history.csv");
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(source) => return Err(FigureError::Read { path, source }),
    };
    let Some(h) = History::parse(&text) else {
        return Err(FigureError::EmptyHistory { path });
    };
    if h.rows.is_empty() {
        return Err(FigureError::NoDataRows { path });
    }
    if h.column("t_s").is_none() {
        return Err(FigureError::MissingColumn {
            path,
            column: "t_s",
        });
    }
    Ok(h)
}

/// Writes `text` to `path` (atomically: a reader never sees half a table).
fn write_table(path: &Path, text: String) -> Result<(), FigureError> {
    crate::io::write_atomically(path, text).map_err(|source| FigureError::Write {
        path: path.to_path_buf(),
        source,
    })
}

const MS: f64 = 1e3;
const T_LABEL: &str = "t (ms)";

/// Writes `dir/<stem>.svg` and `dir/<stem>.png`.
fn write_line_figure(
    dir: &Path,
    stem: &str,
    fig: &Figure,
    written: &mut Vec<PathBuf>,
) -> Result<(), FigureError> {
    for ext in ["svg", "png"] {
        let path = dir.join(format!("{stem}.{ext}"));
        if let Err(source) = write_plot(&path, fig) {
            return Err(FigureError::Plot { path, source });
        }
        written.push(path);
    }
    Ok(())
}

/// Reads `history.csv` (and `contours.csv` when there is one) in a run directory and writes
/// the run's figures next to them with the default options; returns their paths. See
/// [`write_run_figures_with`].
pub fn write_run_figures(dir: &Path) -> Result<Vec<PathBuf>, FigureError> {
    write_run_figures_with(dir, &PlotOptions::default())
}

/// The figures of one run, each as `.svg` and `.png`: `radius` (equivalent_radius_m against
/// t_s), `poles` (z_top_m and z_bottom_m), `energy` (energy_drift), `pressure` (one series per
/// probe column `p_<name>_pa`, if any), `displacement` (the `uz_<body>_m` and
/// `ur_max_<body>_m` columns of structure-driven bodies, if any) and `contours` (bubble and
/// body meridians at [`CONTOUR_FRAMES`] instants from `contours.csv`, if it has any). A figure
/// whose columns are missing is left out. Time axes in ms.
pub fn write_run_figures_with(dir: &Path, opts: &PlotOptions) -> Result<Vec<PathBuf>, FigureError> {
    let h = read_history(dir)?;
    run_figures(dir, &h, opts)
}

fn run_figures(dir: &Path, h: &History, opts: &PlotOptions) -> Result<Vec<PathBuf>, FigureError> {
    let t = h.column("t_s").expect("checked by read_history");
    let line = |name: &str, y: usize| Series {
        name: name.to_string(),
        points: h.points(t, y, MS),
        markers: false,
    };
    let lines = |specs: &[(&str, &str)]| -> Vec<Series> {
        specs
            .iter()
            .filter_map(|(name, col)| h.column(col).map(|c| line(name, c)))
            .collect()
    };
    let mut figures: Vec<(&str, &str, &str, Vec<Series>)> = vec![
        (
            "radius",
            "Equivalent radius",
            "equivalent radius (m)",
            lines(&[("R_eq", "equivalent_radius_m")]),
        ),
        (
            "poles",
            "Bubble poles on the axis",
            "z (m)",
            lines(&[("top pole", "z_top_m"), ("bottom pole", "z_bottom_m")]),
        ),
        (
            "energy",
            "Energy drift",
            "energy drift (relative)",
            lines(&[("energy drift", "energy_drift")]),
        ),
    ];
    let probes: Vec<Series> = h
        .names
        .iter()
        .enumerate()
        .filter_map(|(i, n)| probe_name(n).map(|p| line(p, i)))
        .collect();
    figures.push(("pressure", "Probe pressures", "pressure (Pa)", probes));
    let displacements: Vec<Series> = h
        .names
        .iter()
        .enumerate()
        .filter_map(|(i, n)| {
            if let Some(b) = n.strip_prefix("ur_max_").and_then(|s| s.strip_suffix("_m")) {
                Some(line(&format!("{b}: largest radial"), i))
            } else {
                let b = n.strip_prefix("uz_")?.strip_suffix("_m")?;
                // a probe's node (the probe has its pressure column) or a body's top node
                let probe = h.names.iter().any(|m| probe_name(m) == Some(b));
                let what = if probe { "axial" } else { "axial, top node" };
                Some(line(&format!("{b}: {what}"), i))
            }
        })
        .collect();
    figures.push((
        "displacement",
        "Structure displacements",
        "displacement (m)",
        displacements,
    ));

    let mut written = Vec::new();
    for (stem, title, y_label, series) in figures.iter().filter(|f| !f.3.is_empty()) {
        let fig = Figure {
            title,
            x_label: T_LABEL,
            y_label,
            log_x: false,
            log_y: false,
            series,
        };
        write_line_figure(dir, stem, &fig, &mut written)?;
    }
    if let Some((csv, md)) = displacement_phases(dir, h) {
        for (name, text) in [("displacements.csv", csv), ("displacements.md", md)] {
            let path = dir.join(name);
            write_table(&path, text)?;
            written.push(path);
        }
    }
    let contours = dir.join("contours.csv");
    if let Ok(text) = std::fs::read_to_string(&contours) {
        let frames = parse_contours(&text);
        if !frames.is_empty() {
            for ext in ["svg", "png"] {
                let path = dir.join(format!("contours.{ext}"));
                write_contour_figure(&path, &frames, opts)?;
                written.push(path);
            }
        }
    }
    Ok(written)
}

/// `bubblefsi plot RUN_DIR...`: the figures of every run in its directory and, for several
/// runs (or when `out` is given), the comparison in `out` (default [`DEFAULT_COMPARE_DIR`]).
/// A directory that does not exist or has no readable `history.csv` with data is an input
/// error naming it; nothing is written then. Returns the files written.
pub fn plot(
    dirs: &[PathBuf],
    out: Option<&Path>,
    opts: &PlotOptions,
) -> Result<Vec<PathBuf>, CommandError> {
    if !(opts.exaggeration.is_finite() && opts.exaggeration >= 0.0) {
        return Err(CommandError::Input(format!(
            "--exaggeration {}: must be a finite number >= 0",
            opts.exaggeration
        )));
    }
    if dirs.is_empty() {
        return Err(CommandError::Input("no run directory given".into()));
    }
    let mut histories = Vec::new();
    for dir in dirs {
        if !dir.is_dir() {
            return Err(CommandError::Input(format!(
                "run directory {}: {}",
                dir.display(),
                if dir.exists() {
                    "not a directory"
                } else {
                    "does not exist"
                }
            )));
        }
        if !dir.join("history.csv").is_file() {
            return Err(CommandError::Input(format!(
                "run directory {}: no history.csv",
                dir.display()
            )));
        }
        histories.push(read_history(dir).map_err(|e| CommandError::Input(e.to_string()))?);
    }
    let mut written = Vec::new();
    let mut runs = Vec::new();
    for (dir, h) in dirs.iter().zip(histories) {
        written
            .extend(run_figures(dir, &h, opts).map_err(|e| CommandError::Failed(e.to_string()))?);
        runs.push(Run::load(dir, h));
    }
    if runs.len() > 1 || out.is_some() {
        // two runs of one case: tell them apart by their directories
        let labels: Vec<String> = runs.iter().map(|r| r.label.clone()).collect();
        for r in &mut runs {
            if labels.iter().filter(|l| **l == r.label).count() > 1 {
                r.label = r.dir.display().to_string();
            }
        }
        let out = out
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from(DEFAULT_COMPARE_DIR));
        written.extend(
            write_comparison(&runs, &out).map_err(|e| CommandError::Failed(e.to_string()))?,
        );
    }
    Ok(written)
}

/// Fixtures of the figures' tests: temporary run directories and synthetic outputs.
#[cfg(test)]
pub(super) mod test_support {
    use std::path::PathBuf;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A unique temporary directory, removed on drop.
    pub struct TempDir(pub PathBuf);

    impl TempDir {
        pub fn new(test: &str) -> Self {
            static COUNTER: AtomicUsize = AtomicUsize::new(0);
            let n = COUNTER.fetch_add(1, Ordering::SeqCst);
            let dir = std::env::temp_dir().join(format!(
                "bubblefsi-figures-{}-{test}-{n}",
                std::process::id()
            ));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            TempDir(dir)
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    pub const HEADER: &str = "step,t_s,dt_s,volume_m3,equivalent_radius_m,z_top_m,z_bottom_m,uz_top_m_s,uz_bottom_m_s,phi_top_m2_s,phi_bottom_m2_s,kelvin_impulse_z_n_s,gas_pressure_pa,kinetic_energy_j,energy_j,energy_drift";

    /// A synthetic history of `n` steps with the given probe columns (and one force column).
    pub fn history(n: usize, probes: &[&str]) -> String {
        let mut s = String::from(HEADER);
        for p in probes {
            s += &format!(",p_{p}_pa");
        }
        s += ",force_z_plate_n\n";
        for i in 0..n {
            let t = 1e-3 * i as f64;
            let r = 0.15 + 0.8 * (t * 15.0).sin();
            let mut row = format!(
                "{i},{t},1e-3,{},{r},{},{},0,0,0,0,0,1e5,0,5e5,{}",
                4.19 * r * r * r,
                0.1 + r,
                0.1 - r,
                1e-7 * i as f64
            );
            for (k, _) in probes.iter().enumerate() {
                row += &format!(",{}", 1e5 * (1.0 + k as f64) * (1.0 + t));
            }
            row += ",12.5\n";
            s += &row;
        }
        s
    }

    /// The `.svg` paths among `paths` are `names` (in order), each with its `.png` twin.
    pub fn assert_svgs(paths: &[PathBuf], names: &[&str]) {
        let svgs: Vec<&PathBuf> = paths
            .iter()
            .filter(|p| p.extension().is_some_and(|e| e == "svg"))
            .collect();
        let files: Vec<String> = svgs
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(files, names);
        for p in svgs {
            let svg = std::fs::read_to_string(p).unwrap();
            assert!(svg.starts_with("<svg"), "{}: {}", p.display(), &svg[..80]);
            if !p.ends_with("contours.svg") {
                assert!(svg.contains("t (ms)"), "{}", p.display());
            }
            let png = p.with_extension("png");
            assert!(paths.contains(&png), "{}", png.display());
            assert!(std::fs::read(&png)
                .unwrap()
                .starts_with(b"\x89PNG\r\n\x1a\n"));
        }
    }

    /// contours.csv text: a bubble growing and a two-node body moving up by 1 mm per frame.
    pub fn contours(frames: usize) -> String {
        let mut s = String::from("step,t_s,surface,node,r_m,z_m\n");
        for f in 0..frames {
            let rad = 0.1 + 0.05 * f as f64;
            for j in 0..=8 {
                let a = std::f64::consts::PI * j as f64 / 8.0;
                s += &format!(
                    "{},{},bubble,{j},{},{}\n",
                    10 * f,
                    1e-3 * f as f64,
                    rad * a.sin(),
                    1.0 + rad * a.cos()
                );
            }
            for (j, (r, z)) in [(0.0, 0.5), (0.4, 0.3), (0.0, 0.1)].iter().enumerate() {
                s += &format!(
                    "{},{},plate,{j},{r},{}\n",
                    10 * f,
                    1e-3 * f as f64,
                    z + 1e-3 * f as f64
                );
            }
        }
        s + "30,0.0"
    }
}

#[cfg(test)]
mod tests {
    use super::test_support::*;
    use super::*;

    /// history.csv writes huge and tiny values in exponent form (`fluid_bem::io::output::Num`):
    /// the reader takes them as the numbers they are.
    #[test]
    fn the_history_reader_parses_numbers_in_exponent_form() {
        let h = History::parse("step,t_s,p_pa\n0,2e-12,1.5e200\n1,4e-12,-2.5e15\n").unwrap();
        assert_eq!(
            h.rows,
            vec![vec![0.0, 2e-12, 1.5e200], vec![1.0, 4e-12, -2.5e15]]
        );
    }

    #[test]
    fn three_figures_without_probes() {
        let dir = TempDir::new("no_probes");
        let mut text = history(20, &[]);
        text += "garbage,row\n20,not-a-number,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1\n";
        std::fs::write(dir.0.join("history.csv"), text).unwrap();
        let paths = write_run_figures(&dir.0).unwrap();
        assert_svgs(&paths, &["radius.svg", "poles.svg", "energy.svg"]);
        let poles = std::fs::read_to_string(dir.0.join("poles.svg")).unwrap();
        assert!(poles.contains("top pole") && poles.contains("bottom pole"));
        assert!(!dir.0.join("pressure.svg").exists());
    }

    #[test]
    fn pressure_figure_with_one_series_per_probe() {
        let dir = TempDir::new("probes");
        std::fs::write(
            dir.0.join("history.csv"),
            history(15, &["plate_centre", "far"]),
        )
        .unwrap();
        let paths = write_run_figures(&dir.0).unwrap();
        assert_svgs(
            &paths,
            &["radius.svg", "poles.svg", "energy.svg", "pressure.svg"],
        );
        let p = std::fs::read_to_string(dir.0.join("pressure.svg")).unwrap();
        assert!(p.contains("plate_centre") && p.contains("far"), "legend");
        assert!(p.contains("pressure (Pa)"));
    }

    #[test]
    fn contour_and_displacement_figures() {
        let dir = TempDir::new("contours");
        let mut text = history(12, &["top"]);
        // two displacement columns, appended to every line
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        lines[0] += ",uz_plate_m,ur_max_plate_m";
        for (i, l) in lines.iter_mut().enumerate().skip(1) {
            *l += &format!(",{},{}", 1e-4 * i as f64, -2e-5 * i as f64);
        }
        text = lines.join("\n") + "\n";
        std::fs::write(dir.0.join("history.csv"), text).unwrap();
        std::fs::write(dir.0.join("contours.csv"), contours(14)).unwrap();
        let paths = write_run_figures_with(&dir.0, &PlotOptions { exaggeration: 25.0 }).unwrap();
        assert_svgs(
            &paths,
            &[
                "radius.svg",
                "poles.svg",
                "energy.svg",
                "pressure.svg",
                "displacement.svg",
                "contours.svg",
            ],
        );
        let d = std::fs::read_to_string(dir.0.join("displacement.svg")).unwrap();
        assert!(d.contains("plate: axial, top node") && d.contains("plate: largest radial"));
        let c = std::fs::read_to_string(dir.0.join("contours.svg")).unwrap();
        assert!(
            c.contains("x 25") && c.contains("t = 0 ms") && c.contains("t = 13.00 ms"),
            "{c}"
        );
    }

    #[test]
    fn plot_errors_are_input_errors_naming_the_directory() {
        let missing = std::env::temp_dir().join("bubblefsi-no-such-run-dir");
        let e = plot(
            std::slice::from_ref(&missing),
            None,
            &PlotOptions::default(),
        )
        .unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("bubblefsi-no-such-run-dir"), "{e}");
        let empty = TempDir::new("no_history");
        let e = plot(
            std::slice::from_ref(&empty.0),
            None,
            &PlotOptions::default(),
        )
        .unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("history.csv"), "{e}");
        let e = plot(
            std::slice::from_ref(&empty.0),
            None,
            &PlotOptions {
                exaggeration: f64::NAN,
            },
        )
        .unwrap_err();
        assert_eq!(e.exit_code(), 2);
    }

    #[test]
    fn missing_or_empty_history_is_an_error_naming_the_file() {
        let dir = TempDir::new("errors");
        let e = write_run_figures(&dir.0).unwrap_err().to_string();
        assert!(e.contains("history.csv"), "{e}");
        std::fs::write(dir.0.join("history.csv"), format!("{HEADER}\n")).unwrap();
        let e = write_run_figures(&dir.0).unwrap_err().to_string();
        assert!(
            e.contains("history.csv") && e.contains("no data rows"),
            "{e}"
        );
        std::fs::write(dir.0.join("history.csv"), "").unwrap();
        let e = write_run_figures(&dir.0).unwrap_err().to_string();
        assert!(e.contains("history.csv"), "{e}");
    }

    #[test]
    fn probe_columns() {
        assert_eq!(probe_name("p_wall_pa"), Some("wall"));
        assert_eq!(probe_name("p_a_b_pa"), Some("a_b"));
        assert_eq!(probe_name("gas_pressure_pa"), None);
        assert_eq!(probe_name("p__pa"), None);
        assert_eq!(probe_name("p_pa"), None);
    }
}
