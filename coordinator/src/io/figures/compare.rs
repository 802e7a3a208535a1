//! Several runs side by side: comparison figures and tables (`bubblefsi plot A B ...`).

use super::contours::sig;
use super::extrema::{collapse_peak, first_min_after_max, max_of};
use super::inputs::{ProbeSummary, RunCase, RunSummary};
use super::{write_line_figure, write_table, FigureError, History, MS, T_LABEL};
use crate::plot::{Figure, Series};
use std::path::{Path, PathBuf};

/// One run of a comparison.
/// A probe's collapse-phase peak in one run.
pub(super) struct ProbePeak {
    name: String,
    /// (peak pressure Pa, time s): from `summary.json`, else from the history.
    pressure: Option<(f64, f64)>,
    /// Peak overpressure, Pa, from `summary.json` (absent without one).
    overpressure: Option<f64>,
}

pub(super) struct Run {
    pub(super) dir: PathBuf,
    /// Legend label: the case name (the directory when two runs share a case name).
    pub(super) label: String,
    pub(super) case: String,
    pub(super) history: History,
    /// The probe nearest the initial bubble centre (from `case.resolved.toml`), else the
    /// first probe column.
    pub(super) nearest_probe: Option<String>,
    /// Per probe, in the history's column order.
    pub(super) peaks: Vec<ProbePeak>,
    pub(super) period_s: Option<f64>,
    pub(super) r_max_m: Option<f64>,
}

impl Run {
    pub(super) fn load(dir: &Path, history: History) -> Run {
        let summary = RunSummary::read(dir);
        let case_file = RunCase::read(dir);
        let case = summary
            .as_ref()
            .and_then(|s| s.case.clone())
            .or_else(|| case_file.as_ref().and_then(|c| c.name.clone()))
            .unwrap_or_else(|| {
                dir.file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_else(|| dir.display().to_string())
            });
        let probes = history.probes();
        let nearest_probe = case_file
            .as_ref()
            .and_then(|c| c.nearest_probe(&probes))
            .or_else(|| probes.first().cloned());
        let t = history.named("t_s").unwrap_or_default();
        let r = history.named("equivalent_radius_m").unwrap_or_default();
        let peaks = probes
            .iter()
            .map(|name| {
                let from_summary = |key: fn(&ProbeSummary) -> Option<f64>| {
                    summary.as_ref().and_then(|s| s.probe(name, key))
                };
                let pressure = from_summary(|p| p.peak_pressure_pa)
                    .zip(from_summary(|p| p.time_of_peak_pressure_s))
                    .or_else(|| {
                        let p = history.named(&format!("p_{name}_pa"))?;
                        collapse_peak(&t, &r, &p).map(|(tp, v)| (v, tp))
                    });
                ProbePeak {
                    name: name.clone(),
                    pressure,
                    overpressure: from_summary(|p| p.peak_overpressure_pa),
                }
            })
            .collect();
        let period_s = summary
            .as_ref()
            .and_then(|s| s.bubble.time_of_min_volume_s)
            .filter(|v| v.is_finite())
            .or_else(|| first_min_after_max(&t, &r).map(|m| m.0));
        let r_max_m = summary
            .as_ref()
            .and_then(|s| s.bubble.max_equivalent_radius_m)
            .filter(|v| v.is_finite())
            .or_else(|| max_of(&t, &r).map(|m| m.1));
        Run {
            dir: dir.to_path_buf(),
            label: case.clone(),
            case,
            history,
            nearest_probe,
            peaks,
            period_s,
            r_max_m,
        }
    }

    fn probe(&self, probe: &str) -> Option<&ProbePeak> {
        self.peaks.iter().find(|p| p.name == probe)
    }

    fn peak(&self, probe: &str) -> Option<(f64, f64)> {
        self.probe(probe)?.pressure
    }

    fn peak_overpressure(&self, probe: &str) -> Option<f64> {
        self.probe(probe)?.overpressure
    }
}

/// (value - reference) / reference.
pub(super) fn relative(v: Option<f64>, reference: Option<f64>) -> Option<f64> {
    let (v, r) = (v?, reference?);
    (r != 0.0).then(|| (v - r) / r)
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn opt_num(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite())
        .map(|x| format!("{x}"))
        .unwrap_or_default()
}

/// `comparison.csv` and `comparison.md` text. Columns: `run` (legend label), `case`,
/// `run_dir`, per probe `peak_<probe>_pa` and `time_of_peak_<probe>_s`, `period_s`, `r_max_m`,
/// then the relative differences against the first run: `rel_peak_<probe>`, `rel_period`,
/// `rel_r_max` (fractions; empty where a value is missing), then per probe
/// `peak_overpressure_<probe>_pa` and `rel_peak_overpressure_<probe>` (the peak less the
/// hydrostatic pressure at the probe, from `summary.json`).
fn comparison_tables(runs: &[Run]) -> (String, String) {
    let mut probes: Vec<String> = Vec::new();
    for r in runs {
        for p in &r.peaks {
            if !probes.contains(&p.name) {
                probes.push(p.name.clone());
            }
        }
    }
    let first = &runs[0];
    let mut csv = String::from("run,case,run_dir");
    for p in &probes {
        csv += &format!(",peak_{p}_pa,time_of_peak_{p}_s");
    }
    csv += ",period_s,r_max_m";
    for p in &probes {
        csv += &format!(",rel_peak_{p}");
    }
    csv += ",rel_period,rel_r_max";
    for p in &probes {
        csv += &format!(",peak_overpressure_{p}_pa,rel_peak_overpressure_{p}");
    }
    csv += "\n";

    let mut md = String::from("| run | case |");
    let mut rule = String::from("|---|---|");
    for p in &probes {
        md += &format!(" peak p `{p}` (Pa) | t of peak `{p}` (ms) |");
        rule += "---:|---:|";
    }
    md += " period (ms) | R_max (m) |";
    rule += "---:|---:|";
    for p in &probes {
        md += &format!(" Δ peak `{p}` |");
        rule += "---:|";
    }
    md += " Δ period | Δ R_max |";
    rule += "---:|---:|";
    for p in &probes {
        md += &format!(" Δ peak overpressure `{p}` |");
        rule += "---:|";
    }
    md += "\n";
    rule += "\n";
    md += &rule;

    let pct = |v: Option<f64>| {
        v.filter(|x| x.is_finite())
            .map(|x| format!("{:+.1} %", 100.0 * x))
            .unwrap_or_else(|| "–".into())
    };
    let num = |v: Option<f64>, scale: f64| {
        v.filter(|x| x.is_finite())
            .map(|x| sig(x * scale, 4))
            .unwrap_or_else(|| "–".into())
    };
    for r in runs {
        csv += &format!(
            "{},{},{}",
            csv_field(&r.label),
            csv_field(&r.case),
            csv_field(&r.dir.display().to_string())
        );
        md += &format!("| {} | {} |", r.label, r.case);
        for p in &probes {
            let pk = r.peak(p);
            csv += &format!(",{},{}", opt_num(pk.map(|x| x.0)), opt_num(pk.map(|x| x.1)));
            md += &format!(
                " {} | {} |",
                num(pk.map(|x| x.0), 1.0),
                num(pk.map(|x| x.1), MS)
            );
        }
        csv += &format!(",{},{}", opt_num(r.period_s), opt_num(r.r_max_m));
        md += &format!(" {} | {} |", num(r.period_s, MS), num(r.r_max_m, 1.0));
        for p in &probes {
            let d = relative(r.peak(p).map(|x| x.0), first.peak(p).map(|x| x.0));
            csv += &format!(",{}", opt_num(d));
            md += &format!(" {} |", pct(d));
        }
        let (dp, dr) = (
            relative(r.period_s, first.period_s),
            relative(r.r_max_m, first.r_max_m),
        );
        csv += &format!(",{},{}", opt_num(dp), opt_num(dr));
        md += &format!(" {} | {} |", pct(dp), pct(dr));
        for p in &probes {
            let (v, v0) = (r.peak_overpressure(p), first.peak_overpressure(p));
            let d = relative(v, v0);
            csv += &format!(",{},{}", opt_num(v), opt_num(d));
            md += &format!(" {} |", pct(d));
        }
        csv += "\n";
        md += "\n";
    }
    md = format!(
        "# Comparison of runs\n\nPeak pressure: the largest probe pressure after the first \
         maximum of the bubble volume (collapse and jet loading). Period: the time of the first \
         minimum of the bubble volume. Peak overpressure: that peak less the hydrostatic pressure \
         of the liquid at rest at the probe (what an underwater-explosion gauge records). \
         Differences (Δ) are relative to the first run, `{}`.\n\n{md}",
        first.label
    );
    (csv, md)
}

/// Comparison figures (`compare_pressure` at each run's probe nearest the bubble,
/// `compare_radius`, `compare_poles`, and `compare_displacement`, the axial displacement at
/// that probe, where a run has a probe on a moving body; SVG and PNG) and `comparison.csv` /
/// `comparison.md` in `out`.
pub(super) fn write_comparison(runs: &[Run], out: &Path) -> Result<Vec<PathBuf>, FigureError> {
    std::fs::create_dir_all(out).map_err(|source| FigureError::Write {
        path: out.to_path_buf(),
        source,
    })?;
    let mut written = Vec::new();
    let series = |r: &Run, col: &str, name: String| -> Option<Series> {
        let t = r.history.column("t_s")?;
        let c = r.history.column(col)?;
        Some(Series {
            name,
            points: r.history.points(t, c, MS),
            markers: false,
        })
    };
    let pressure: Vec<Series> = runs
        .iter()
        .filter_map(|r| {
            let p = r.nearest_probe.as_ref()?;
            series(r, &format!("p_{p}_pa"), format!("{} ({p})", r.label))
        })
        .collect();
    let radius: Vec<Series> = runs
        .iter()
        .filter_map(|r| series(r, "equivalent_radius_m", r.label.clone()))
        .collect();
    let poles: Vec<Series> = runs
        .iter()
        .flat_map(|r| {
            [
                series(r, "z_top_m", format!("{} top", r.label)),
                series(r, "z_bottom_m", format!("{} bottom", r.label)),
            ]
        })
        .flatten()
        .collect();
    // the displacement of the body under the probe nearest the bubble (a plate's centre)
    let displacement: Vec<Series> = runs
        .iter()
        .filter_map(|r| {
            let p = r.nearest_probe.as_ref()?;
            series(r, &format!("uz_{p}_m"), format!("{} ({p})", r.label))
        })
        .collect();
    for (stem, title, y_label, s) in [
        (
            "compare_pressure",
            "Pressure at the probe nearest the bubble",
            "pressure (Pa)",
            &pressure,
        ),
        (
            "compare_radius",
            "Equivalent radius",
            "equivalent radius (m)",
            &radius,
        ),
        ("compare_poles", "Bubble poles on the axis", "z (m)", &poles),
        (
            "compare_displacement",
            "Axial displacement at the probe nearest the bubble",
            "u_z (m)",
            &displacement,
        ),
    ] {
        if s.is_empty() {
            continue;
        }
        let fig = Figure {
            title,
            x_label: T_LABEL,
            y_label,
            log_x: false,
            log_y: false,
            series: s,
        };
        write_line_figure(out, stem, &fig, &mut written)?;
    }
    let (csv, md) = comparison_tables(runs);
    for (name, text) in [("comparison.csv", csv), ("comparison.md", md)] {
        let path = out.join(name);
        write_table(&path, text)?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::super::{plot, PlotOptions};
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn comparison_of_two_runs() {
        let dirs = [TempDir::new("cmp_a"), TempDir::new("cmp_b")];
        for (k, d) in dirs.iter().enumerate() {
            std::fs::write(d.0.join("history.csv"), history(200, &["near", "far"])).unwrap();
            let summary = serde_json::json!({
                "case": format!("case-{k}"),
                "bubble": {"max_equivalent_radius_m": 1.0 + k as f64, "time_of_min_volume_s": 0.02},
                "probes": {"near": {"peak_pressure_pa": 4e5 * (1.0 - 0.25 * k as f64),
                                    "peak_overpressure_pa": 3e5 - 1e5 * k as f64,
                                    "time_of_peak_pressure_s": 0.019}}
            });
            std::fs::write(d.0.join("summary.json"), summary.to_string()).unwrap();
            std::fs::write(
                d.0.join("case.resolved.toml"),
                "# comment\nname = \"x\"\n[bubble]\ncenter_m = [0.0, 0.0, 1.0]\n[[probe]]\nname = \"far\"\nat_m = [0.0, 5.0]\n[[probe]]\nname = \"near\"\nat_m = [0.0, 0.0, 0.5]\n",
            )
            .unwrap();
        }
        let out = TempDir::new("cmp_out");
        let dir_list: Vec<PathBuf> = dirs.iter().map(|d| d.0.clone()).collect();
        let written = plot(&dir_list, Some(&out.0), &PlotOptions::default()).unwrap();
        assert!(written.contains(&out.0.join("compare_pressure.png")));
        assert!(
            !out.0.join("compare_displacement.svg").exists(),
            "no displacement columns, no displacement figure"
        );
        let p = std::fs::read_to_string(out.0.join("compare_pressure.svg")).unwrap();
        assert!(
            p.contains("case-0 (near)") && p.contains("case-1 (near)"),
            "nearest probe"
        );
        let csv = std::fs::read_to_string(out.0.join("comparison.csv")).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 3, "{csv}");
        let header: Vec<&str> = lines[0].split(',').collect();
        let row: Vec<&str> = lines[2].split(',').collect();
        assert_eq!(header.len(), row.len());
        let get = |name: &str| row[header.iter().position(|h| *h == name).unwrap()];
        assert_eq!(get("case"), "case-1");
        assert_eq!(get("rel_peak_near").parse::<f64>().unwrap(), -0.25);
        assert_eq!(get("rel_r_max").parse::<f64>().unwrap(), 1.0);
        assert_eq!(get("rel_period").parse::<f64>().unwrap(), 0.0);
        assert_eq!(get("period_s").parse::<f64>().unwrap(), 0.02);
        // "far" has no summary peak: computed from the history (after the first maximum)
        assert!(get("peak_far_pa").parse::<f64>().unwrap() > 0.0);
        // the overpressures come from the summary only: 2e5 against 3e5, "far" has none
        assert_eq!(
            get("peak_overpressure_near_pa").parse::<f64>().unwrap(),
            2e5
        );
        assert_relative_eq!(
            get("rel_peak_overpressure_near").parse::<f64>().unwrap(),
            -1.0 / 3.0,
            max_relative = 1e-12
        );
        assert_eq!(get("rel_peak_overpressure_far"), "");
        let md = std::fs::read_to_string(out.0.join("comparison.md")).unwrap();
        assert!(
            md.contains("| case-1 | case-1 |") && md.contains("-25.0 %") && md.contains("-33.3 %"),
            "{md}"
        );
    }

    #[test]
    fn comparison_of_displacements_at_the_nearest_probe() {
        let dirs = [
            TempDir::new("cmpd_a"),
            TempDir::new("cmpd_b"),
            TempDir::new("cmpd_c"),
        ];
        for (k, d) in dirs.iter().enumerate() {
            // runs a and b have their probe on a moving body (a uz column), run c has not
            let text = history(50, &["near"]);
            let text: String = if k < 2 {
                text.lines()
                    .enumerate()
                    .map(|(i, l)| match i {
                        0 => format!("{l},uz_near_m\n"),
                        _ => format!("{l},{}\n", 1e-3 * (k + 1) as f64 * i as f64),
                    })
                    .collect()
            } else {
                text
            };
            std::fs::write(d.0.join("history.csv"), text).unwrap();
            let summary = serde_json::json!({ "case": format!("plate-{k}") });
            std::fs::write(d.0.join("summary.json"), summary.to_string()).unwrap();
        }
        let out = TempDir::new("cmpd_out");
        let dir_list: Vec<PathBuf> = dirs.iter().map(|d| d.0.clone()).collect();
        let written = plot(&dir_list, Some(&out.0), &PlotOptions::default()).unwrap();
        assert!(written.contains(&out.0.join("compare_displacement.png")));
        let svg = std::fs::read_to_string(out.0.join("compare_displacement.svg")).unwrap();
        assert!(
            svg.contains("plate-0 (near)") && svg.contains("plate-1 (near)"),
            "both runs with a displacement"
        );
        assert!(!svg.contains("plate-2"), "the run without one is left out");
    }
}
