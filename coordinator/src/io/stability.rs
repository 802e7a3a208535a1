//! `bubblefsi stability`: the stability table of the coupling schemes. A coupled case and four
//! hard variants of it (a stiffer structure, a lighter one, a stronger bubble, a smaller
//! standoff), each run with every coupling scheme on a shortened time span; each run is
//! classified as stable (completed), unstable (the coupling diverged, did not converge or its
//! window fell to nothing) or failed (any other error), with its coupling iterations, windows,
//! wall time and the time it reached. Writes `stability.csv` and `stability.md`.

use super::load_case;
use super::structure::{open_links, StructureMode};
use crate::case::{
    resolve, AccelerationKind, CaseFile, CouplingSchemeKind, MotionKind, StructureModel,
};
use crate::io::in_process::run_coupled_to_dir;
use crate::CommandError;
use fluid_bem::coupling::CouplingError;
use fluid_bem::driver::{Observer, ObserverError, RunError};
use fluid_bem::summary::RunStatus;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The variants of the case, in table order.
pub const VARIANTS: [&str; 5] = ["base", "stiff", "light", "strong-bubble", "small-standoff"];

/// The coupling schemes, in table order.
pub const SCHEMES: [&str; 6] = [
    "explicit",
    "explicit-am",
    "constant",
    "aitken",
    "iqn-ils",
    "iqn-ils-am",
];

/// What a scheme key means, for the table.
pub fn scheme_label(key: &str) -> &'static str {
    match key {
        "explicit" => "explicit",
        "explicit-am" => "explicit + added mass",
        "constant" => "implicit, constant relaxation 0.5",
        "aitken" => "implicit, Aitken",
        "iqn-ils" => "implicit, IQN-ILS",
        "iqn-ils-am" => "implicit, IQN-ILS + added mass",
        _ => "?",
    }
}

/// Options of the command.
#[derive(Clone, Debug)]
pub struct StabilityOptions {
    /// Fraction of the case's end time each run covers, in (0, 1].
    pub end_fraction: f64,
    /// Where the structures run (in process, struct-fe processes, the user's program).
    pub mode: StructureMode,
    /// Variant keys to run (all of [`VARIANTS`] by default).
    pub variants: Vec<String>,
    /// Scheme keys to run (all of [`SCHEMES`] by default).
    pub schemes: Vec<String>,
}

impl Default for StabilityOptions {
    fn default() -> Self {
        StabilityOptions {
            end_fraction: 0.3,
            mode: StructureMode::InProcess,
            variants: VARIANTS.iter().map(|s| s.to_string()).collect(),
            schemes: SCHEMES.iter().map(|s| s.to_string()).collect(),
        }
    }
}

/// Parses a comma-separated list of keys, each one of `allowed`.
pub fn parse_keys(list: &str, allowed: &[&str], what: &str) -> Result<Vec<String>, CommandError> {
    let keys: Vec<String> = list
        .split(',')
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect();
    if keys.is_empty() {
        return Err(CommandError::Input(format!("--{what}: empty list")));
    }
    for k in &keys {
        if !allowed.contains(&k.as_str()) {
            return Err(CommandError::Input(format!(
                "--{what}: unknown \"{k}\" (use {})",
                allowed.join(", ")
            )));
        }
    }
    Ok(keys)
}

/// The first body driven by a structure (the one the variants change).
fn structure_body(case: &CaseFile) -> Option<usize> {
    case.bodies
        .iter()
        .position(|b| b.motion == MotionKind::Structure && b.structure.is_some())
}

/// Lowest and highest z of a body (m).
fn body_extent_z(body: &crate::case::BodyInput) -> Option<(f64, f64)> {
    let cz = body.center_m.as_ref().and_then(|c| c.last().copied());
    match body.shape.as_str() {
        "sphere" => Some((cz? - body.radius_m?, cz? + body.radius_m?)),
        "disk" => Some((cz? - 0.5 * body.thickness_m?, cz? + 0.5 * body.thickness_m?)),
        "meridian" => {
            let z = body.points_m.as_ref()?.iter().map(|q| q[1]);
            Some((z.clone().reduce(f64::min)?, z.reduce(f64::max)?))
        }
        _ => None,
    }
}

/// The case of a variant: `Ok(None)` with a note when the variant does not apply to this case.
/// `r_max_m` is the base case's R_max.
pub fn variant_case(
    base: &CaseFile,
    variant: &str,
    r_max_m: f64,
) -> Result<(Option<CaseFile>, String), String> {
    let mut c = base.clone();
    let ib = structure_body(&c).ok_or("the case has no structure-driven body")?;
    let body_name = c.bodies[ib].name.clone();
    let note = match variant {
        "base" => "the case as it is".to_string(),
        "stiff" => {
            let s = c.bodies[ib].structure.as_mut().expect("structure");
            match (s.kind, s.youngs_modulus_pa.as_mut()) {
                (StructureModel::Fe, Some(e)) => {
                    *e *= 100.0;
                    format!("Young's modulus of '{body_name}' x 100 ({:.4e} Pa)", *e)
                }
                _ => {
                    return Ok((
                        None,
                        format!("skipped: '{body_name}' has no Young's modulus (a rigid body)"),
                    ))
                }
            }
        }
        "light" => {
            let s = c.bodies[ib].structure.as_mut().expect("structure");
            if let Some(m) = s.mass_kg.as_mut() {
                *m /= 100.0;
                format!("mass of '{body_name}' / 100 ({:.4e} kg)", *m)
            } else if let Some(d) = s.density_kg_m3.as_mut() {
                *d /= 100.0;
                format!("density of '{body_name}' / 100 ({:.4e} kg/m3)", *d)
            } else if let Some(m) = s.mass_per_area_kg_m2.as_mut() {
                *m /= 100.0;
                format!("mass per area of '{body_name}' / 100 ({:.4e} kg/m2)", *m)
            } else {
                return Ok((
                    None,
                    format!("skipped: '{body_name}' has neither mass_kg, density_kg_m3 nor mass_per_area_kg_m2"),
                ));
            }
        }
        "strong-bubble" => {
            let p = 1000.0 * c.liquid.ambient_pressure_pa;
            if c.bubble.charge.take().is_some() {
                // keep the charge's initial radius
                let r0 = crate::case::resolve(base.clone())
                    .map_err(|e| e.to_string())?
                    .charge
                    .map(|ch| ch.initial_radius_m)
                    .ok_or("charge without resolution")?;
                c.bubble.initial_radius_m = Some(r0);
            }
            c.bubble.initial_gas_pressure_pa = Some(p);
            format!(
                "P_g0 / P_o = 1000 ({p:.4e} Pa), R_0 kept (R_max and the nondimensional scales change)"
            )
        }
        "small-standoff" => {
            let (bottom, top) = body_extent_z(&c.bodies[ib])
                .ok_or_else(|| format!("body '{body_name}': no extent along the axis"))?;
            let z = c.bubble.center_m.last().copied().ok_or("bubble centre")?;
            let (old, new_z) = if z > top {
                ((z - top) / r_max_m, top + 0.5 * r_max_m)
            } else if z < bottom {
                ((bottom - z) / r_max_m, bottom - 0.5 * r_max_m)
            } else {
                return Ok((
                    None,
                    format!("skipped: the bubble is neither above nor below '{body_name}'"),
                ));
            };
            *c.bubble.center_m.last_mut().expect("bubble centre") = new_z;
            format!("standoff {old:.3} -> 0.5 R_max (bubble centre at z = {new_z:.6} m)")
        }
        other => return Err(format!("unknown variant \"{other}\"")),
    };
    Ok((Some(c), note))
}

/// Sets the coupling scheme of a case.
pub fn apply_scheme(case: &mut CaseFile, scheme: &str) -> Result<(), String> {
    let c = &mut case.coupling;
    use AccelerationKind::{Aitken, Constant, IqnIls};
    use CouplingSchemeKind::{Explicit, Implicit};
    let (s, acc, am) = match scheme {
        "explicit" => (Explicit, None, false),
        "explicit-am" => (Explicit, None, true),
        "constant" => (Implicit, Some(Constant), false),
        "aitken" => (Implicit, Some(Aitken), false),
        "iqn-ils" => (Implicit, Some(IqnIls), false),
        "iqn-ils-am" => (Implicit, Some(IqnIls), true),
        other => return Err(format!("unknown scheme \"{other}\"")),
    };
    c.scheme = s;
    if let Some(a) = acc {
        c.acceleration = a;
    }
    if scheme == "constant" {
        c.relaxation = 0.5;
    }
    c.added_mass = am;
    Ok(())
}

/// One (variant, scheme) run.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The variant's key ("stiff", "light", ...).
    pub variant: String,
    /// The coupling scheme's key ("explicit", "iqn-ils", ...).
    pub scheme: String,
    /// "stable", "unstable", "failed", "n/a" or "skipped".
    pub status: String,
    /// For "unstable": "diverged", "not-converged" or "window-underflow".
    pub reason: String,
    /// Coupling windows run.
    pub windows: Option<u64>,
    /// Coupling iterations per window, on average.
    pub mean_iterations: Option<f64>,
    /// Most coupling iterations in one window.
    pub max_iterations: Option<u32>,
    /// Wall-clock time of the run, s.
    pub wall_s: Option<f64>,
    /// Simulated time reached, s.
    pub time_reached_s: Option<f64>,
    /// The shortened end time the run aimed at, s.
    pub end_time_s: f64,
    /// What ended the run, as the run reported it.
    pub message: String,
}

impl Row {
    /// A row without run figures (yet): `status`, the shortened end time and a message.
    fn without_run(
        variant: &str,
        scheme: &str,
        status: &str,
        end_time_s: f64,
        message: &str,
    ) -> Row {
        Row {
            variant: variant.into(),
            scheme: scheme.into(),
            status: status.into(),
            reason: String::new(),
            windows: None,
            mean_iterations: None,
            max_iterations: None,
            wall_s: None,
            time_reached_s: None,
            end_time_s,
            message: message.into(),
        }
    }
}

/// Stops every run at once on Ctrl-C.
struct Interrupt;

impl Observer for Interrupt {
    fn on_step(
        &mut self,
        _: &fluid_bem::dynamics::Simulation,
        _: &fluid_bem::dynamics::Diagnostics,
    ) -> Result<(), ObserverError> {
        Ok(())
    }

    fn stop_requested(&self) -> Option<String> {
        super::run::INTERRUPTED
            .load(std::sync::atomic::Ordering::Relaxed)
            .then(|| "interrupted (SIGINT or SIGTERM)".to_string())
    }
}

fn classify(outcome: &Result<fluid_bem::driver::Stop, RunError>, completed: bool) -> (&str, &str) {
    match outcome {
        Ok(_) if completed => ("stable", ""),
        Ok(_) => ("failed", ""),
        Err(RunError::Coupling(CouplingError::Diverged { .. })) => ("unstable", "diverged"),
        Err(RunError::Coupling(CouplingError::NotConverged { .. })) => {
            ("unstable", "not-converged")
        }
        Err(RunError::Coupling(CouplingError::WindowUnderflow { .. })) => {
            ("unstable", "window-underflow")
        }
        Err(RunError::Coupling(CouplingError::AddedMassRefused { .. })) => ("n/a", ""),
        Err(_) => ("failed", ""),
    }
}

fn one_run(case: CaseFile, variant: &str, scheme: &str, dir: &Path, mode: &StructureMode) -> Row {
    let end_time_s = case.time.end_s;
    let mut row = Row::without_run(variant, scheme, "failed", end_time_s, "");
    let resolved = match resolve(case) {
        Ok(r) => r,
        Err(e) => {
            row.message = format!("case: {e}");
            return row;
        }
    };
    let start = std::time::Instant::now();
    let links = match open_links(
        &resolved.structures,
        resolved.scales,
        mode,
        dir,
        resolved.supervision(),
    ) {
        Ok(l) => l,
        Err(e) => {
            row.message = format!("structure: {e}");
            row.wall_s = Some(start.elapsed().as_secs_f64());
            return row;
        }
    };
    let report = match run_coupled_to_dir(resolved, dir, &mut Interrupt, links) {
        Ok(r) => r,
        Err(e) => {
            row.message = e.to_string();
            row.wall_s = Some(start.elapsed().as_secs_f64());
            return row;
        }
    };
    let s = &report.summary;
    let (status, reason) = classify(&report.outcome, s.status == RunStatus::Completed);
    row.status = status.into();
    row.reason = reason.into();
    let finite = |x: f64| x.is_finite().then_some(x);
    row.windows = s.run.coupling_windows;
    row.mean_iterations = s.run.coupling_iterations.and_then(finite);
    row.max_iterations = s.run.max_coupling_iterations;
    row.wall_s = finite(s.run.wall_s);
    row.time_reached_s = finite(s.run.end_time_s);
    row.message = s.error.clone().unwrap_or_default();
    row
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "))
    } else {
        s.to_string()
    }
}

fn opt<T: std::fmt::Display>(x: Option<T>) -> String {
    x.map(|v| v.to_string()).unwrap_or_default()
}

/// The CSV text of the table.
pub fn csv(rows: &[Row]) -> String {
    let mut out = String::from(
        "variant,scheme,status,reason,windows,mean_iterations,max_iterations,wall_s,time_reached_s,end_time_s,message\n",
    );
    for r in rows {
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{:e},{}",
            r.variant,
            r.scheme,
            r.status,
            r.reason,
            opt(r.windows),
            opt(r.mean_iterations.map(|m| format!("{m:.3}"))),
            opt(r.max_iterations),
            opt(r.wall_s.map(|w| format!("{w:.3}"))),
            opt(r.time_reached_s.map(|t| format!("{t:.6e}"))),
            r.end_time_s,
            csv_field(&r.message)
        );
    }
    out
}

/// The markdown table (with the variants' notes underneath).
pub fn markdown(
    case_name: &str,
    end_fraction: f64,
    rows: &[Row],
    notes: &[(String, String)],
) -> String {
    let mut out = format!(
        "Stability of the coupling schemes: case `{case_name}`, each run shortened to {end_fraction} of the case's end time.\n\n"
    );
    out += "| variant | scheme | status | iterations mean / max | windows | wall (s) | t reached / t end |\n";
    out += "|---|---|---|---|---|---|---|\n";
    for r in rows {
        let status = match r.status.as_str() {
            "unstable" => format!("**unstable** ({})", r.reason),
            "failed" => {
                let m: String = r.message.chars().take(80).collect();
                format!("failed: {}", m.replace('|', "/"))
            }
            s => s.to_string(),
        };
        let iters = match (r.mean_iterations, r.max_iterations) {
            (Some(m), Some(x)) if r.windows.unwrap_or(0) > 0 => format!("{m:.2} / {x}"),
            _ => String::new(),
        };
        let reached = match r.time_reached_s {
            Some(t) if r.end_time_s > 0.0 => {
                format!("{:.4e} s ({:.1} %)", t, 100.0 * t / r.end_time_s)
            }
            _ => String::new(),
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} |",
            r.variant,
            scheme_label(&r.scheme),
            status,
            iters,
            opt(r.windows),
            opt(r.wall_s.map(|w| format!("{w:.1}"))),
            reached
        );
    }
    out += "\nVariants:\n\n";
    for (v, n) in notes {
        let _ = writeln!(out, "- `{v}`: {n}");
    }
    out
}

/// Runs the table; returns the output directory and the markdown text.
pub fn stability(
    case: &Path,
    out: Option<&Path>,
    opts: &StabilityOptions,
) -> Result<(PathBuf, String), CommandError> {
    if !(opts.end_fraction > 0.0 && opts.end_fraction <= 1.0) {
        return Err(CommandError::Input(
            "--end-fraction must lie in (0, 1]".into(),
        ));
    }
    let base = load_case(case)?;
    if base.structures.is_empty() {
        return Err(CommandError::Input(format!(
            "{}: no body with motion = \"structure\": nothing is coupled",
            case.display()
        )));
    }
    let r_max_m = base.scales.length_m;
    let mut case_file = base.case.clone();
    case_file.time.end_s *= opts.end_fraction;
    case_file.output.vtk_interval = 0;
    let dir = out.map(Path::to_path_buf).unwrap_or_else(|| {
        PathBuf::from("results")
            .join("stability")
            .join(&base.case.name)
    });
    std::fs::create_dir_all(&dir)
        .map_err(|e| CommandError::Failed(format!("{}: {e}", dir.display())))?;
    let mut rows = Vec::new();
    let mut notes = Vec::new();
    'variants: for v in &opts.variants {
        let (vcase, note) = variant_case(&case_file, v, r_max_m)
            .map_err(|e| CommandError::Input(format!("variant {v}: {e}")))?;
        tracing::info!("variant {v}: {note}");
        notes.push((v.clone(), note.clone()));
        let Some(vcase) = vcase else {
            for s in &opts.schemes {
                rows.push(Row::without_run(
                    v,
                    s,
                    "skipped",
                    case_file.time.end_s,
                    &note,
                ));
            }
            continue;
        };
        for s in &opts.schemes {
            if super::run::INTERRUPTED.load(std::sync::atomic::Ordering::Relaxed) {
                break 'variants;
            }
            let mut c = vcase.clone();
            apply_scheme(&mut c, s).map_err(CommandError::Input)?;
            let run_dir = dir.join("runs").join(format!("{v}-{s}"));
            tracing::info!(
                "{v} / {}: running into {}",
                scheme_label(s),
                run_dir.display()
            );
            let row = one_run(c, v, s, &run_dir, &opts.mode);
            tracing::info!(
                "{v} / {}: {} {} ({} windows, {:.1} s)",
                scheme_label(s),
                row.status,
                row.reason,
                opt(row.windows),
                row.wall_s.unwrap_or(0.0)
            );
            rows.push(row);
        }
    }
    let csv_path = dir.join("stability.csv");
    crate::io::write_atomically(&csv_path, csv(&rows))
        .map_err(|e| CommandError::Failed(format!("{}: {e}", csv_path.display())))?;
    let md = markdown(&base.case.name, opts.end_fraction, &rows, &notes);
    let md_path = dir.join("stability.md");
    crate::io::write_atomically(&md_path, &md)
        .map_err(|e| CommandError::Failed(format!("{}: {e}", md_path.display())))?;
    Ok((dir, md))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(name: &str) -> (CaseFile, f64) {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../cases")
            .join(name);
        let r = load_case(&p).expect("case");
        (r.case, r.scales.length_m)
    }

    #[test]
    fn stiff_multiplies_the_fe_modulus_and_skips_rigid_bodies() {
        let (c, r) = case("sphere-1.5-flexible.toml");
        let e0 = c.bodies[0]
            .structure
            .as_ref()
            .unwrap()
            .youngs_modulus_pa
            .unwrap();
        let (v, _) = variant_case(&c, "stiff", r).unwrap();
        let v = v.unwrap();
        let e = v.bodies[0]
            .structure
            .as_ref()
            .unwrap()
            .youngs_modulus_pa
            .unwrap();
        assert!((e / e0 - 100.0).abs() < 1e-12);
        resolve(v).expect("stiff variant resolves");
        let (c, r) = case("sphere-1.5-moving.toml");
        let (v, note) = variant_case(&c, "stiff", r).unwrap();
        assert!(v.is_none());
        assert!(note.starts_with("skipped"), "{note}");
    }

    #[test]
    fn light_divides_the_mass_or_density() {
        for name in ["sphere-1.5-flexible.toml", "sphere-1.5-moving.toml"] {
            let (c, r) = case(name);
            let m0 = c.bodies[0].structure.as_ref().unwrap().mass_kg.unwrap();
            let v = variant_case(&c, "light", r).unwrap().0.unwrap();
            let m = v.bodies[0].structure.as_ref().unwrap().mass_kg.unwrap();
            assert!((m0 / m - 100.0).abs() < 1e-9);
            resolve(v).expect("light variant resolves");
        }
        let (mut c, r) = case("sphere-1.5-flexible.toml");
        let s = c.bodies[0].structure.as_mut().unwrap();
        s.mass_kg = None;
        s.density_kg_m3 = Some(7800.0);
        let v = variant_case(&c, "light", r).unwrap().0.unwrap();
        let d = v.bodies[0]
            .structure
            .as_ref()
            .unwrap()
            .density_kg_m3
            .unwrap();
        assert!((d - 78.0).abs() < 1e-9);
    }

    #[test]
    fn strong_bubble_sets_the_gas_pressure_and_keeps_the_radius() {
        let (c, r) = case("sphere-1.5-moving.toml");
        let v = variant_case(&c, "strong-bubble", r).unwrap().0.unwrap();
        assert_eq!(
            v.bubble.initial_gas_pressure_pa,
            Some(1000.0 * c.liquid.ambient_pressure_pa)
        );
        assert_eq!(v.bubble.initial_radius_m, c.bubble.initial_radius_m);
        let rv = resolve(v).expect("strong variant resolves");
        assert!(rv.scales.length_m > r, "a stronger bubble grows larger");
    }

    #[test]
    fn small_standoff_puts_the_bubble_half_a_radius_above_the_sphere() {
        let (c, r) = case("sphere-1.5-flexible.toml");
        // the case's standoff is 1.5 R_max
        let top = c.bodies[0].center_m.as_ref().unwrap()[2] + c.bodies[0].radius_m.unwrap();
        assert!(((c.bubble.center_m[2] - top) / r - 1.5).abs() < 1e-3);
        let (v, note) = variant_case(&c, "small-standoff", r).unwrap();
        let v = v.unwrap();
        assert!(
            ((v.bubble.center_m[2] - top) / r - 0.5).abs() < 1e-12,
            "{note}"
        );
        let rv = resolve(v).expect("small-standoff variant resolves");
        assert!((rv.scales.length_m / r - 1.0).abs() < 1e-9);
    }

    #[test]
    fn schemes_set_the_coupling_keys() {
        let (mut c, _) = case("sphere-1.5-moving.toml");
        apply_scheme(&mut c, "constant").unwrap();
        assert_eq!(
            (c.coupling.scheme, c.coupling.acceleration),
            (CouplingSchemeKind::Implicit, AccelerationKind::Constant)
        );
        assert_eq!(c.coupling.relaxation, 0.5);
        apply_scheme(&mut c, "explicit-am").unwrap();
        assert_eq!(c.coupling.scheme, CouplingSchemeKind::Explicit);
        assert!(c.coupling.added_mass);
        apply_scheme(&mut c, "iqn-ils").unwrap();
        assert_eq!(c.coupling.acceleration, AccelerationKind::IqnIls);
        assert!(!c.coupling.added_mass);
        assert!(apply_scheme(&mut c, "newton").is_err());
        assert!(parse_keys("light, base", &VARIANTS, "variants").is_ok());
        assert!(parse_keys("heavy", &VARIANTS, "variants").is_err());
    }

    #[test]
    fn tables_have_no_nan() {
        let rows = vec![Row {
            variant: "light".into(),
            scheme: "explicit".into(),
            status: "unstable".into(),
            reason: "diverged".into(),
            windows: Some(0),
            mean_iterations: None,
            max_iterations: None,
            wall_s: Some(1.0),
            time_reached_s: Some(1e-3),
            end_time_s: 2e-3,
            message: "explicit coupling diverges, at t".into(),
        }];
        let text = csv(&rows) + &markdown("x", 0.3, &rows, &[]);
        assert!(!text.to_lowercase().contains("nan"));
        assert!(text.contains("\"explicit coupling diverges, at t\""));
    }
}
