//! `bubblefsi study`: error against run time over a ladder of resolutions (bubble segments and
//! time-step tolerance refined together). The reference is the Rayleigh-Plesset solution for
//! a free-field scene (computed here by its own ODE integration) and the finest run otherwise.

use super::load_case;
use crate::plot::{write_svg, Figure, Series};
use crate::CommandError;
use fluid_bem::bem::Wall;
use fluid_bem::case::resolve;
use fluid_bem::driver::Observer;
use fluid_bem::dynamics::{Diagnostics, Simulation};
use fluid_bem::io::run::run_to_dir;
use fluid_bem::rayleigh_plesset::{RayleighPlesset, RpSolution};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Largest |R_eq(t) - R_RP(t)| over the run (nondimensional).
struct RadiusError<'a> {
    rp: &'a RpSolution,
    max: f64,
}

impl Observer for RadiusError<'_> {
    fn on_step(&mut self, _: &Simulation, d: &Diagnostics) -> Result<(), String> {
        self.max = self
            .max
            .max((d.equivalent_radius - self.rp.radius_at(d.t)).abs());
        Ok(())
    }
}

const QUANTITIES: [&str; 6] = [
    "max_equivalent_radius_m",
    "time_of_max_volume_s",
    "min_equivalent_radius_m",
    "time_of_min_volume_s",
    "jet_impact_time_s",
    "jet_velocity_m_s",
];

fn quantity(s: &fluid_bem::summary::Summary, q: &str) -> Option<f64> {
    let b = &s.bubble;
    match q {
        "max_equivalent_radius_m" => b.max_equivalent_radius_m,
        "time_of_max_volume_s" => b.time_of_max_volume_s,
        "min_equivalent_radius_m" => b.min_equivalent_radius_m,
        "time_of_min_volume_s" => b.time_of_min_volume_s,
        "jet_impact_time_s" => b.jet_impact_time_s,
        "jet_velocity_m_s" => b.jet_velocity_m_s,
        _ => s
            .probes
            .get(q.trim_start_matches("peak_pressure_pa:"))
            .and_then(|p| p.peak_pressure_pa),
    }
}

struct Level {
    segments: usize,
    tolerance: f64,
    wall_s: f64,
    steps: usize,
    values: Vec<Option<f64>>,
    radius_error: Option<f64>,
}

pub fn study(case: &Path, out: Option<&Path>, levels: usize) -> Result<PathBuf, CommandError> {
    if !(2..=6).contains(&levels) {
        return Err(CommandError::Input(
            "--levels must lie between 2 and 6".into(),
        ));
    }
    let base = load_case(case)?;
    let dir = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{}-study", base.case.name)));
    std::fs::create_dir_all(&dir)
        .map_err(|e| CommandError::Failed(format!("{}: {e}", dir.display())))?;
    let sc = &base.scene;
    let free_field = sc.wall == Wall::None && sc.bodies.is_empty() && sc.gravity == 0.0;
    let rp_solution = free_field.then(|| {
        let b = &sc.bubble;
        RayleighPlesset {
            strength: b.strength,
            polytropic_index: b.polytropic_index,
            initial_radius: b.initial_radius,
            vapour_pressure: b.vapour_pressure,
            surface_tension: b.surface_tension,
        }
        .solve(sc.end_time, 1e-13)
    });
    let mut names: Vec<String> = QUANTITIES.iter().map(|s| s.to_string()).collect();
    for p in &base.case.probes {
        names.push(format!("peak_pressure_pa:{}", p.name));
    }
    let base_segments = base.case.numerics.bubble_segments as f64;
    let base_tol = base.case.numerics.tolerance;
    let factors = [
        0.5,
        std::f64::consts::FRAC_1_SQRT_2,
        1.0,
        std::f64::consts::SQRT_2,
        2.0,
        2.0 * std::f64::consts::SQRT_2,
    ];
    let mut rows: Vec<Level> = Vec::new();
    for (i, f) in factors.iter().take(levels).enumerate() {
        let mut c = base.case.clone();
        c.numerics.bubble_segments = ((base_segments * f).round() as usize).max(8);
        c.numerics.tolerance = base_tol * 10f64.powi(2 - i as i32);
        c.output.vtk_interval = 0;
        let segments = c.numerics.bubble_segments;
        let tolerance = c.numerics.tolerance;
        let resolved = resolve(c).map_err(|e| CommandError::Input(e.to_string()))?;
        let level_dir = dir.join(format!("level_{i}"));
        tracing::info!("level {i}: {segments} bubble segments, tolerance {tolerance:e}");
        let mut err = rp_solution.as_ref().map(|rp| RadiusError { rp, max: 0.0 });
        let report = match err.as_mut() {
            Some(e) => run_to_dir(resolved, &level_dir, e),
            None => run_to_dir(resolved, &level_dir, &mut fluid_bem::driver::NoObserver),
        }
        .map_err(CommandError::Failed)?;
        let s = report.summary;
        if s.status != "completed" {
            return Err(CommandError::Failed(format!(
                "level {i} failed: {}",
                s.error.unwrap_or_default()
            )));
        }
        rows.push(Level {
            segments,
            tolerance,
            wall_s: s.run.wall_s,
            steps: s.run.steps,
            values: names.iter().map(|q| quantity(&s, q)).collect(),
            radius_error: err.map(|e| e.max * base.scales.length_m),
        });
    }
    // references
    let s = base.scales;
    let reference: Vec<Option<f64>> = match &rp_solution {
        Some(rp) => names
            .iter()
            .map(|q| match q.as_str() {
                "max_equivalent_radius_m" => rp.max.map(|m| m.1 * s.length_m),
                "time_of_max_volume_s" => rp.max.map(|m| m.0 * s.time_s),
                "min_equivalent_radius_m" => rp.min.map(|m| m.1 * s.length_m),
                "time_of_min_volume_s" => rp.min.map(|m| m.0 * s.time_s),
                _ => None,
            })
            .collect(),
        None => rows.last().expect("levels >= 2").values.clone(),
    };
    let reference_name = if rp_solution.is_some() {
        "rayleigh-plesset"
    } else {
        "finest-level"
    };
    let rel = |v: Option<f64>, r: Option<f64>| match (v, r) {
        (Some(v), Some(r)) if r != 0.0 => Some(((v - r) / r).abs()),
        _ => None,
    };
    let mut csv = String::from("level,bubble_segments,tolerance,wall_s,steps,reference");
    for q in &names {
        let _ = write!(csv, ",{q},rel_error_{q},order_{q}");
    }
    csv += ",max_radius_error_m,order_max_radius_error\n";
    let mut series: Vec<Series> = names
        .iter()
        .map(|q| Series {
            name: format!("rel. error {q}"),
            points: vec![],
            markers: true,
        })
        .collect();
    let mut radius_series = Series {
        name: "max |R_eq - R_RP| / R_max".into(),
        points: vec![],
        markers: true,
    };
    for (i, row) in rows.iter().enumerate() {
        let _ = write!(
            csv,
            "{i},{},{:e},{:.6},{},{reference_name}",
            row.segments, row.tolerance, row.wall_s, row.steps
        );
        for k in 0..names.len() {
            let e = rel(row.values[k], reference[k]);
            let order = if i > 0 {
                let prev = &rows[i - 1];
                match (rel(prev.values[k], reference[k]), e) {
                    (Some(a), Some(b)) if a > 0.0 && b > 0.0 => {
                        Some((a / b).ln() / (row.segments as f64 / prev.segments as f64).ln())
                    }
                    _ => None,
                }
            } else {
                None
            };
            let f = |x: Option<f64>| x.map(|v| format!("{v:e}")).unwrap_or_default();
            let _ = write!(
                csv,
                ",{},{},{}",
                f(row.values[k]),
                f(e),
                order.map(|o| format!("{o:.3}")).unwrap_or_default()
            );
            if let Some(e) = e.filter(|e| *e > 0.0) {
                series[k].points.push((row.wall_s, e));
            }
        }
        let radius_order = match (
            i.checked_sub(1).and_then(|p| rows[p].radius_error),
            row.radius_error,
        ) {
            (Some(a), Some(b)) if a > 0.0 && b > 0.0 => {
                Some((a / b).ln() / (row.segments as f64 / rows[i - 1].segments as f64).ln())
            }
            _ => None,
        };
        if let Some(o) = radius_order {
            tracing::info!(
                "level {i}: max |R_eq - R_RP| falls at order {o:.2} in the bubble segments"
            );
        }
        let _ = writeln!(
            csv,
            ",{},{}",
            row.radius_error
                .map(|v| format!("{v:e}"))
                .unwrap_or_default(),
            radius_order.map(|o| format!("{o:.3}")).unwrap_or_default()
        );
        if let Some(e) = row.radius_error {
            radius_series.points.push((row.wall_s, e / s.length_m));
        }
    }
    let csv_path = dir.join("study.csv");
    std::fs::write(&csv_path, csv)
        .map_err(|e| CommandError::Failed(format!("{}: {e}", csv_path.display())))?;
    let mut plotted: Vec<Series> = series.into_iter().filter(|s| s.points.len() >= 2).collect();
    if radius_series.points.len() >= 2 {
        plotted.push(radius_series);
    }
    let title = format!(
        "{}: error against run time (reference: {reference_name})",
        base.case.name
    );
    write_svg(
        &dir.join("study_error_vs_time.svg"),
        &Figure {
            title: &title,
            x_label: "wall time (s)",
            y_label: "relative error",
            log_x: true,
            log_y: true,
            series: &plotted,
        },
    )
    .map_err(|e| CommandError::Failed(format!("plot: {e}")))?;
    Ok(dir)
}
