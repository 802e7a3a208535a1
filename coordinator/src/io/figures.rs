//! Figures of a run: SVG line plots made from the run directory's `history.csv`.

use crate::plot::{write_svg, Figure, Series};
use std::path::{Path, PathBuf};

/// The numeric columns of a `history.csv`.
struct History {
    names: Vec<String>,
    /// One row per parsed line, `names.len()` values each.
    rows: Vec<Vec<f64>>,
}

impl History {
    /// Parses CSV text: the first non-empty line names the columns; data lines with the wrong
    /// number of fields or a field that is not a number are skipped.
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

    /// (x, y) points of two columns, x scaled by `x_scale`.
    fn points(&self, x: usize, y: usize, x_scale: f64) -> Vec<(f64, f64)> {
        self.rows.iter().map(|r| (r[x] * x_scale, r[y])).collect()
    }
}

/// Probe name of a `p_<name>_pa` column.
fn probe_name(column: &str) -> Option<&str> {
    column
        .strip_prefix("p_")?
        .strip_suffix("_pa")
        .filter(|n| !n.is_empty())
}

/// Reads `history.csv` in a run directory and writes SVG figures next to it; returns their paths.
/// Figures: `radius.svg` (equivalent_radius_m against t_s), `poles.svg` (z_top_m and z_bottom_m against t_s),
/// `energy.svg` (energy_drift against t_s), and, if the history has probe columns `p_<name>_pa`,
/// `pressure.svg` with one series per probe (pressure in Pa against t_s). Time axes in ms (label "t (ms)").
pub fn write_run_figures(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let csv = dir.join("history.csv");
    let text =
        std::fs::read_to_string(&csv).map_err(|e| format!("cannot read {}: {e}", csv.display()))?;
    let h = History::parse(&text).ok_or_else(|| format!("{} is empty", csv.display()))?;
    if h.rows.is_empty() {
        return Err(format!("{} has no data rows", csv.display()));
    }
    let col = |name: &str| {
        h.column(name)
            .ok_or_else(|| format!("{} has no column {name}", csv.display()))
    };
    let t = col("t_s")?;
    const MS: f64 = 1e3;
    let x_label = "t (ms)";

    let line = |name: &str, y: usize| Series {
        name: name.to_string(),
        points: h.points(t, y, MS),
        markers: false,
    };
    let mut figures: Vec<(&str, &str, &str, Vec<Series>)> = vec![
        (
            "radius.svg",
            "Equivalent radius",
            "equivalent radius (m)",
            vec![line("R_eq", col("equivalent_radius_m")?)],
        ),
        (
            "poles.svg",
            "Bubble poles on the axis",
            "z (m)",
            vec![
                line("top pole", col("z_top_m")?),
                line("bottom pole", col("z_bottom_m")?),
            ],
        ),
        (
            "energy.svg",
            "Energy drift",
            "energy drift (relative)",
            vec![line("energy drift", col("energy_drift")?)],
        ),
    ];
    let probes: Vec<Series> = h
        .names
        .iter()
        .enumerate()
        .filter_map(|(i, n)| probe_name(n).map(|p| line(p, i)))
        .collect();
    if !probes.is_empty() {
        figures.push(("pressure.svg", "Probe pressures", "pressure (Pa)", probes));
    }

    let mut written = Vec::new();
    for (file, title, y_label, series) in &figures {
        let path = dir.join(file);
        let fig = Figure {
            title,
            x_label,
            y_label,
            log_x: false,
            log_y: false,
            series,
        };
        write_svg(&path, &fig).map_err(|e| format!("{}: {e:#}", path.display()))?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A unique temporary directory, removed on drop.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(test: &str) -> Self {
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

    const HEADER: &str = "step,t_s,dt_s,volume_m3,equivalent_radius_m,z_top_m,z_bottom_m,uz_top_m_s,uz_bottom_m_s,phi_top_m2_s,phi_bottom_m2_s,kelvin_impulse_z_n_s,gas_pressure_pa,kinetic_energy_j,energy_j,energy_drift";

    /// A synthetic history of `n` steps with the given probe columns (and one force column).
    fn history(n: usize, probes: &[&str]) -> String {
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

    fn assert_svgs(paths: &[PathBuf], names: &[&str]) {
        let files: Vec<String> = paths
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(files, names);
        for p in paths {
            let svg = std::fs::read_to_string(p).unwrap();
            assert!(svg.starts_with("<svg"), "{}: {}", p.display(), &svg[..80]);
            assert!(svg.contains("t (ms)"), "{}", p.display());
        }
    }

    #[test]
    fn three_figures_without_probes() {
        let dir = TempDir::new("no_probes");
        let mut text = history(20, &[]);
        text += "garbage,row\n20,not-a-number,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1\n";
        std::fs::write(dir.0.join("history.csv"), text).unwrap();
        let paths = write_run_figures(&dir.0).unwrap();
        assert_svgs(&paths, &["radius.svg", "poles.svg", "energy.svg"]);
        let poles = std::fs::read_to_string(&paths[1]).unwrap();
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
        let p = std::fs::read_to_string(&paths[3]).unwrap();
        assert!(p.contains("plate_centre") && p.contains("far"), "legend");
        assert!(p.contains("pressure (Pa)"));
    }

    #[test]
    fn missing_or_empty_history_is_an_error_naming_the_file() {
        let dir = TempDir::new("errors");
        let e = write_run_figures(&dir.0).unwrap_err();
        assert!(e.contains("history.csv"), "{e}");
        std::fs::write(dir.0.join("history.csv"), format!("{HEADER}\n")).unwrap();
        let e = write_run_figures(&dir.0).unwrap_err();
        assert!(
            e.contains("history.csv") && e.contains("no data rows"),
            "{e}"
        );
        std::fs::write(dir.0.join("history.csv"), "").unwrap();
        let e = write_run_figures(&dir.0).unwrap_err();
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
