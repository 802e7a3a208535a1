//! `bubblefsi study`: error against run time over a ladder of resolutions (bubble segments and
//! time-step tolerance refined together). The reference is the Rayleigh-Plesset solution for
//! a free-field scene (computed here by its own ODE integration) and the finest run otherwise.
//!
//! A coupled case (a body with `motion = "structure"`) runs its own ladder, the structures in
//! process: level `i` multiplies the bubble segments and every sphere's or disk's `segments`
//! (for an FE sphere also its circumferential elements) by `sqrt(2)^(i-1)` and divides the DP
//! tolerance and the coupling tolerances (`relative_tolerance`, `structure_tolerance_m`) by
//! `10^(i-1)`: level 1 is the case as it is, level 0 one step coarser. The quantities are the
//! collapse peak pressure at each probe and the bubble period (time of the first minimum
//! volume), with errors relative to the finest level; `study.md` names the coarsest level
//! whose errors are all under 1 %.

use super::load_case;
use crate::case::resolve;
use crate::io::in_process::run_to_dir;
use crate::plot::{Figure, Series};
use crate::CommandError;
use fluid_bem::bem::Wall;
use fluid_bem::driver::{Observer, ObserverError};
use fluid_bem::dynamics::{Diagnostics, Simulation};
use fluid_bem::rayleigh_plesset::{RayleighPlesset, RpSolution};
use fluid_bem::summary::RunStatus;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Largest |R_eq(t) - R_RP(t)| over the run (nondimensional).
struct RadiusError<'a> {
    rp: &'a RpSolution,
    max: f64,
}

impl Observer for RadiusError<'_> {
    fn on_step(&mut self, _: &Simulation, d: &Diagnostics) -> Result<(), ObserverError> {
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

/// `bubblefsi study CASE`: runs `levels` (2 to 6) resolutions of the case, from coarse to the
/// finest (the reference), and writes `study.csv`, `study.md` (naming the coarsest level within
/// 1 %) and the error-against-run-time figure into `out` (default `results/<case>-study`);
/// returns that directory.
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
    if !base.structures.is_empty() {
        return coupled_study(&base, &dir, levels);
    }
    let sc = &base.scene;
    let free_field = sc.wall == Wall::None && sc.bodies.is_empty() && sc.gravity == 0.0;
    let rp_solution =
        free_field.then(|| RayleighPlesset::from(&sc.bubble).solve(sc.end_time, 1e-13));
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
        .map_err(|e| CommandError::Failed(e.to_string()))?;
        let s = report.summary;
        if s.status != RunStatus::Completed {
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
            let e = rel_error(row.values[k], reference[k]);
            let order = if i > 0 {
                let prev = &rows[i - 1];
                match (rel_error(prev.values[k], reference[k]), e) {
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
    crate::io::write_atomically(&csv_path, csv)
        .map_err(|e| CommandError::Failed(format!("{}: {e}", csv_path.display())))?;
    let mut plotted: Vec<Series> = series.into_iter().filter(|s| s.points.len() >= 2).collect();
    if radius_series.points.len() >= 2 {
        plotted.push(radius_series);
    }
    let title = format!(
        "{}: error against run time (reference: {reference_name})",
        base.case.name
    );
    error_vs_time_figure(&dir, &title, &plotted, &["svg"])?;
    Ok(dir)
}

/// `study_error_vs_time.<ext>` for each of `exts`: the relative errors against wall time,
/// both axes logarithmic.
fn error_vs_time_figure(
    dir: &Path,
    title: &str,
    series: &[Series],
    exts: &[&str],
) -> Result<(), CommandError> {
    for ext in exts {
        crate::plot::write_plot(
            &dir.join(format!("study_error_vs_time.{ext}")),
            &Figure {
                title,
                x_label: "wall time (s)",
                y_label: "relative error",
                log_x: true,
                log_y: true,
                series,
            },
        )
        .map_err(|e| CommandError::Failed(format!("plot: {e}")))?;
    }
    Ok(())
}

/// Error threshold of the recommended level (relative, both peak pressure and period).
const RECOMMEND_BELOW: f64 = 0.01;

/// |v - r| / |r| when both are known and r is not zero.
fn rel_error(v: Option<f64>, r: Option<f64>) -> Option<f64> {
    match (v, r) {
        (Some(v), Some(r)) if r != 0.0 => Some(((v - r) / r).abs()),
        _ => None,
    }
}

/// The recommended level of a ladder, from each level's largest error (None: a quantity is
/// missing): the coarsest level from which every finer one is within [`RECOMMEND_BELOW`] too
/// (a level that is within it by chance, below finer ones that are not, is no
/// recommendation).
fn recommended_level(worst: &[Option<f64>]) -> Option<usize> {
    let within = |w: &Option<f64>| w.is_some_and(|w| w < RECOMMEND_BELOW);
    (0..worst.len()).find(|&i| worst[i..].iter().all(within))
}

/// Segments of a body's meridian (sphere) or faces (disk) at a ladder factor; `None` for shapes
/// without a `segments` key (meridian). Even, and at least 8.
fn scaled_body_segments(b: &crate::case::BodyInput, f: f64) -> Option<usize> {
    let n = b.segments_or_default()? as f64 * f;
    Some((((n / 2.0).round() as usize) * 2).max(8))
}

struct CoupledLevel {
    bubble_segments: usize,
    body_segments: Vec<Option<usize>>,
    tolerance: f64,
    relative_tolerance: f64,
    structure_tolerance_m: f64,
    wall_s: f64,
    steps: usize,
    windows: Option<u64>,
    mean_iterations: Option<f64>,
    values: Vec<Option<f64>>,
}

fn coupled_study(
    base: &crate::case::Resolved,
    dir: &Path,
    levels: usize,
) -> Result<PathBuf, CommandError> {
    use super::structure::{open_links, StructureMode};
    use crate::io::in_process::run_coupled_to_dir;
    let mut names: Vec<String> = QUANTITIES.iter().map(|s| s.to_string()).collect();
    for p in &base.case.probes {
        names.push(format!("peak_pressure_pa:{}", p.name));
    }
    let r_max_m = base.scales.length_m;
    let base_segments = base.case.numerics.bubble_segments as f64;
    let base_tol = base.case.numerics.tolerance;
    let base_rel = base.case.coupling.relative_tolerance;
    let base_struct = base
        .case
        .coupling
        .structure_tolerance_m
        .unwrap_or(base.coupling.structure_tolerance * r_max_m);
    let body_names: Vec<String> = base.case.bodies.iter().map(|b| b.name.clone()).collect();
    let mut rows: Vec<CoupledLevel> = Vec::new();
    for i in 0..levels {
        let f = std::f64::consts::SQRT_2.powi(i as i32 - 1);
        let shrink = 10f64.powi(1 - i as i32);
        let mut c = base.case.clone();
        c.numerics.bubble_segments = ((base_segments * f).round() as usize).max(8);
        c.numerics.tolerance = base_tol * shrink;
        c.coupling.relative_tolerance = base_rel * shrink;
        c.coupling.structure_tolerance_m = Some(base_struct * shrink);
        c.output.vtk_interval = 0;
        let mut body_segments = Vec::new();
        for b in &mut c.bodies {
            let n = scaled_body_segments(b, f);
            if let Some(scaled) = n {
                // a plate's flexible centre keeps its share of the face segments
                let base_n = b
                    .segments_or_default()
                    .unwrap_or(crate::case::DISK_SEGMENTS);
                if let Some(nf) = b
                    .structure
                    .as_mut()
                    .and_then(|st| st.flexible_segments.as_mut())
                {
                    *nf = if *nf >= base_n {
                        scaled
                    } else {
                        let share = *nf as f64 / base_n as f64;
                        ((share * scaled as f64).round() as usize).clamp(2, scaled - 1)
                    };
                }
                b.segments = n;
            }
            body_segments.push(n);
        }
        let level = CoupledLevel {
            bubble_segments: c.numerics.bubble_segments,
            body_segments,
            tolerance: c.numerics.tolerance,
            relative_tolerance: c.coupling.relative_tolerance,
            structure_tolerance_m: base_struct * shrink,
            wall_s: 0.0,
            steps: 0,
            windows: None,
            mean_iterations: None,
            values: vec![],
        };
        let resolved = resolve(c).map_err(|e| CommandError::Input(format!("level {i}: {e}")))?;
        let level_dir = dir.join(format!("level_{i}"));
        tracing::info!(
            "level {i}: {} bubble segments, body segments {:?}, tolerance {:e}, coupling relative tolerance {:e}, structure tolerance {:e} m",
            level.bubble_segments,
            level.body_segments,
            level.tolerance,
            level.relative_tolerance,
            level.structure_tolerance_m
        );
        let links = open_links(
            &resolved.structures,
            resolved.scales,
            &StructureMode::InProcess,
            &level_dir,
            resolved.supervision(),
        )
        .map_err(|e| CommandError::Failed(format!("level {i}: structure: {e}")))?;
        let report = run_coupled_to_dir(
            resolved,
            &level_dir,
            &mut fluid_bem::driver::NoObserver,
            links,
        )
        .map_err(|e| CommandError::Failed(format!("level {i}: {e}")))?;
        let s = report.summary;
        if s.status != RunStatus::Completed {
            return Err(CommandError::Failed(format!(
                "level {i} failed: {}",
                s.error.unwrap_or_default()
            )));
        }
        tracing::info!("level {i}: {:.1} s, {} steps", s.run.wall_s, s.run.steps);
        rows.push(CoupledLevel {
            wall_s: s.run.wall_s,
            steps: s.run.steps,
            windows: s.run.coupling_windows,
            mean_iterations: s.run.coupling_iterations.filter(|x| x.is_finite()),
            values: names.iter().map(|q| quantity(&s, q)).collect(),
            ..level
        });
    }
    let reference = rows.last().expect("levels >= 2").values.clone();
    // the quantities the recommendation and the plot look at: the peak pressures and the
    // period, the time of the first volume minimum, or for a case that ends at jet touchdown
    // before its minimum (a bubble collapsing onto a plate) the time of touchdown
    let column = |q: &str| names.iter().position(|n| n == q).expect("quantity column");
    let mut period_k = column("time_of_min_volume_s");
    if reference[period_k].is_none() && reference[column("jet_impact_time_s")].is_some() {
        period_k = column("jet_impact_time_s");
    }
    let key: Vec<usize> = std::iter::once(period_k)
        .chain(QUANTITIES.len()..names.len())
        .collect();
    let fmt = |x: Option<f64>| x.map(|v| format!("{v:e}")).unwrap_or_default();
    // the largest error over peak pressures and period, per level (None: a quantity is missing)
    let worst: Vec<Option<f64>> = rows
        .iter()
        .map(|row| {
            key.iter()
                .map(|&k| rel_error(row.values[k], reference[k]))
                .try_fold(0.0f64, |m, e| e.map(|e| m.max(e)))
        })
        .collect();
    let recommended = recommended_level(&worst);
    // CSV: the fluid-only columns, then the coupled ones
    let mut csv = String::from("level,bubble_segments,tolerance,wall_s,steps,reference");
    for q in &names {
        let _ = write!(csv, ",{q},rel_error_{q},order_{q}");
    }
    csv += ",max_radius_error_m,order_max_radius_error";
    for b in &body_names {
        let _ = write!(csv, ",body_segments:{b}");
    }
    csv += ",relative_tolerance,structure_tolerance_m,coupling_windows,mean_coupling_iterations,max_rel_error_peak_period,recommended\n";
    let mut series: Vec<Series> = key
        .iter()
        .map(|&k| Series {
            name: format!("rel. error {}", names[k]),
            points: vec![],
            markers: true,
        })
        .collect();
    for (i, row) in rows.iter().enumerate() {
        let _ = write!(
            csv,
            "{i},{},{:e},{:.6},{},finest-level",
            row.bubble_segments, row.tolerance, row.wall_s, row.steps
        );
        for (k, (&value, &r)) in row.values.iter().zip(&reference).enumerate() {
            let e = rel_error(value, r);
            let order = i
                .checked_sub(1)
                .and_then(|p| match (rel_error(rows[p].values[k], r), e) {
                    (Some(a), Some(b)) if a > 0.0 && b > 0.0 => Some(
                        (a / b).ln()
                            / (row.bubble_segments as f64 / rows[p].bubble_segments as f64).ln(),
                    ),
                    _ => None,
                });
            let _ = write!(
                csv,
                ",{},{},{}",
                fmt(value),
                fmt(e),
                order.map(|o| format!("{o:.3}")).unwrap_or_default()
            );
            if let Some(j) = key.iter().position(|&q| q == k) {
                if let Some(e) = e.filter(|e| *e > 0.0) {
                    series[j].points.push((row.wall_s, e));
                }
            }
        }
        csv += ",,";
        for n in &row.body_segments {
            let _ = write!(csv, ",{}", n.map(|n| n.to_string()).unwrap_or_default());
        }
        let _ = writeln!(
            csv,
            ",{:e},{:e},{},{},{},{}",
            row.relative_tolerance,
            row.structure_tolerance_m,
            row.windows.map(|w| w.to_string()).unwrap_or_default(),
            row.mean_iterations
                .map(|m| format!("{m:.3}"))
                .unwrap_or_default(),
            fmt(worst[i]),
            recommended == Some(i)
        );
    }
    let csv_path = dir.join("study.csv");
    crate::io::write_atomically(&csv_path, csv)
        .map_err(|e| CommandError::Failed(format!("{}: {e}", csv_path.display())))?;
    let plotted: Vec<Series> = series
        .into_iter()
        .filter(|s| !s.points.is_empty())
        .collect();
    let title = format!(
        "{}: error against run time (reference: finest level)",
        base.case.name
    );
    error_vs_time_figure(dir, &title, &plotted, &["svg", "png"])?;
    let md = coupled_markdown(
        &base.case.name,
        &names,
        &key,
        &body_names,
        &rows,
        &reference,
        recommended,
    );
    let md_path = dir.join("study.md");
    crate::io::write_atomically(&md_path, &md)
        .map_err(|e| CommandError::Failed(format!("{}: {e}", md_path.display())))?;
    println!("{md}");
    Ok(dir.to_path_buf())
}

fn coupled_markdown(
    case_name: &str,
    names: &[String],
    key: &[usize],
    body_names: &[String],
    rows: &[CoupledLevel],
    reference: &[Option<f64>],
    recommended: Option<usize>,
) -> String {
    let n = rows.len();
    let mut out = format!(
        "Resolution study of the coupled case `{case_name}` ({n} levels, structures in process; errors relative to the finest level, {}).\n\n",
        n - 1
    );
    out += "Ladder: level i multiplies the bubble segments and each sphere's or disk's segments (for an FE sphere also its circumferential elements) by sqrt(2)^(i-1), and divides the DP tolerance and the coupling tolerances (relative_tolerance, structure_tolerance_m) by 10^(i-1); level 1 is the case as it is.\n\n";
    let label = |q: &str| match q.strip_prefix("peak_pressure_pa:") {
        Some(p) => format!("peak {p} (Pa)"),
        None if q == "jet_impact_time_s" => "touchdown (s)".to_string(),
        None => "period (s)".to_string(),
    };
    out += "| level | bubble segments | body segments | DP tolerance | coupling rel. tol. | structure tol. (m) | wall (s) | windows |";
    for &k in key {
        let _ = write!(out, " {} | error |", label(&names[k]));
    }
    out += "\n|---|---|---|---|---|---|---|---|";
    for _ in key {
        out += "---|---|";
    }
    out += "\n";
    for (i, r) in rows.iter().enumerate() {
        let segs: Vec<String> = r
            .body_segments
            .iter()
            .zip(body_names)
            .filter_map(|(s, b)| s.map(|s| format!("{b} {s}")))
            .collect();
        let _ = write!(
            out,
            "| {i}{} | {} | {} | {:.0e} | {:.0e} | {:.2e} | {:.1} | {} |",
            if recommended == Some(i) {
                " (recommended)"
            } else {
                ""
            },
            r.bubble_segments,
            segs.join(", "),
            r.tolerance,
            r.relative_tolerance,
            r.structure_tolerance_m,
            r.wall_s,
            r.windows.map(|w| w.to_string()).unwrap_or_default()
        );
        for &k in key {
            let v = r.values[k].map(|v| format!("{v:.5e}")).unwrap_or_default();
            let e = rel_error(r.values[k], reference[k])
                .map(|e| format!("{:.3} %", 100.0 * e))
                .unwrap_or_default();
            let _ = write!(out, " {v} | {e} |");
        }
        out += "\n";
    }
    out += "\n";
    match recommended {
        Some(i) if i + 1 < n => {
            let _ = writeln!(
                out,
                "Recommended resolution: level {i} ({} bubble segments, DP tolerance {:.0e}): the coarsest level whose errors in peak pressure and period, and those of every finer level, are under 1 %.",
                rows[i].bubble_segments, rows[i].tolerance
            );
        }
        Some(i) => {
            let _ = writeln!(
                out,
                "Recommended resolution: level {i}, the finest ({} bubble segments, DP tolerance {:.0e}): no coarser level has its errors in peak pressure and period, and those of every finer level, under 1 %; add levels to show convergence.",
                rows[i].bubble_segments, rows[i].tolerance
            );
        }
        None => {
            out += "Recommended resolution: none: the finest level lacks a peak pressure or the period (the run ended before the collapse).\n";
        }
    }
    // the same rule for each quantity alone: a user who needs only the period (or one probe's
    // peak) can read off a cheaper level
    let alone: Vec<String> = key
        .iter()
        .map(|&k| {
            let errors: Vec<Option<f64>> = rows
                .iter()
                .map(|r| rel_error(r.values[k], reference[k]))
                .collect();
            let level = match recommended_level(&errors) {
                Some(i) if i + 1 < n => format!("level {i} ({:.1} s)", rows[i].wall_s),
                Some(_) => "none coarser than the finest".to_string(),
                None => "none (missing at the finest level)".to_string(),
            };
            format!("{}: {level}", label(&names[k]))
        })
        .collect();
    let _ = writeln!(
        out,
        "\nEach quantity alone, by the same rule: {}.",
        alone.join("; ")
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_markdown_names_a_level_for_each_quantity_alone() {
        // the period converges from level 0, the peak pressure scatters by 2-3 %
        let level = |wall_s: f64, period: f64, peak: f64| CoupledLevel {
            bubble_segments: 16,
            body_segments: vec![Some(40)],
            tolerance: 1e-7,
            relative_tolerance: 1e-6,
            structure_tolerance_m: 1e-6,
            wall_s,
            steps: 100,
            windows: Some(100),
            mean_iterations: Some(3.0),
            values: vec![Some(period), Some(peak)],
        };
        let rows = [
            level(1.0, 1.0001, 2.06),
            level(4.0, 1.0002, 1.98),
            level(16.0, 1.0, 2.03),
        ];
        let names = [
            "time_of_min_volume_s".to_string(),
            "peak_pressure_pa:top".to_string(),
        ];
        let md = coupled_markdown(
            "demo",
            &names,
            &[0, 1],
            &["plate".to_string()],
            &rows,
            &[Some(1.0), Some(2.03)],
            Some(2),
        );
        assert!(
            md.contains("Each quantity alone, by the same rule: period (s): level 0 (1.0 s); peak top (Pa): none coarser than the finest."),
            "{md}"
        );
    }

    #[test]
    fn the_recommended_level_has_every_finer_level_within_the_threshold() {
        // level 1 is within 1 % by chance, level 2 is not: level 3 (the reference)
        assert_eq!(
            recommended_level(&[Some(0.013), Some(0.003), Some(0.019), Some(0.0)]),
            Some(3)
        );
        assert_eq!(
            recommended_level(&[Some(0.009), Some(0.004), Some(0.0)]),
            Some(0)
        );
        assert_eq!(recommended_level(&[None, Some(0.004), Some(0.0)]), Some(1));
        assert_eq!(recommended_level(&[Some(0.004), None]), None);
    }
}
