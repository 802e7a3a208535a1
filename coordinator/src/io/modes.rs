//! `bubblefsi modes`: the natural modes of a case's finite-element structures, dry and in the
//! liquid, against the bubble's period. In the liquid means with the BEM's added-mass operator
//! on the structure's wetted nodes, at the case's initial state, in its mass matrix: the
//! operator the coupled runs hand the structure (`[coupling] added_mass = true`). Where a
//! structure's wet modes lie against the bubble's period says how it answers the bubble: much
//! faster, it follows the bubble's pressure (quasi-static); much slower, only its impulse; near
//! it, resonantly, and then its response (and what it does to the bubble) is sensitive to its
//! parameters (cases/README.md, "The spheres against the seed paper").
//!
//! The eigenproblem is dense (struct-fe's `natural_modes`, up to 4000 free DOFs).

use super::load_case;
use super::structure::in_process_structure;
use crate::case::{Resolved, Scales, StructureKind, StructureSpec};
use crate::CommandError;
use fluid_bem::coupling::restrict_operator;
use fluid_bem::dynamics::Simulation;
use fluid_bem::rayleigh_plesset::RayleighPlesset;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use struct_fe::config::Structure;
use struct_fe::{natural_modes, Model};

/// The modes of one structure.
#[derive(Clone, Debug)]
pub struct StructureModes {
    /// The body the structure moves.
    pub body: String,
    /// Free degrees of freedom of its model.
    pub dofs: usize,
    /// Natural frequencies in vacuum, ascending (Hz; rigid modes of a free structure near 0).
    pub dry_hz: Vec<f64>,
    /// Each dry mode's shape in the structure's terms ([`ShapeKind::describe`]).
    pub dry_shapes: Vec<String>,
    /// Natural frequencies in the liquid, ascending (Hz).
    pub wet_hz: Vec<f64>,
    /// Each wet mode's shape in the structure's terms.
    pub wet_shapes: Vec<String>,
    /// The wetted surface: node positions (r, z) in metres, in chain order, and its edges.
    pub wetted_rz_m: Vec<[f64; 2]>,
    /// The wetted surface's edges, as pairs of indices into `wetted_rz_m`.
    pub wetted_edges: Vec<[usize; 2]>,
    /// Per wet mode, the wetted nodes' displacement (r, z), mass-normalised.
    pub wet_displacements: Vec<Vec<[f64; 2]>>,
    /// The added-mass operator's largest asymmetry relative to its largest entry (the
    /// collocation BEM's is symmetric to discretisation error; its symmetric part is used).
    pub asymmetry: f64,
}

/// What `bubblefsi modes` finds.
#[derive(Clone, Debug)]
pub struct ModesReport {
    /// The case's name.
    pub case: String,
    /// The bubble's free-field period (Rayleigh-Plesset, first volume minimum), s; None for a
    /// bubble that does not grow and collapse from its initial state (one in equilibrium).
    pub bubble_period_s: Option<f64>,
    /// The modes of each finite-element structure, in body order.
    pub structures: Vec<StructureModes>,
}

/// The finite-element model of a case's structure `spec`, built from its structure file as
/// the runs build it.
pub fn fe_model(spec: &StructureSpec) -> Result<Model, CommandError> {
    match in_process_structure(spec).map_err(|e| CommandError::Input(e.to_string()))? {
        Structure::Fe(server) => Ok(server.into_solver().into_model()),
        Structure::Rigid(_) => Err(CommandError::Input(format!(
            "body '{}' is a rigid body, not a finite-element structure",
            spec.name
        ))),
    }
}

/// The liquid's added-mass operator on the wetted nodes of the structure `spec`, at the
/// state of `sim`, in SI (Pa per m/s^2; wetted rows by 2 x wetted columns, (r, z) per node).
pub fn wetted_added_mass_operator(
    sim: &Simulation,
    spec: &StructureSpec,
    scales: Scales,
) -> Result<Vec<f64>, CommandError> {
    let full = sim
        .added_mass_operator(spec.body)
        .map_err(|e| CommandError::Failed(format!("added mass of body '{}': {e}", spec.name)))?;
    let mut s = Vec::new();
    restrict_operator(&full, spec.body_node_count, &spec.body_nodes, &mut s);
    let scale = scales.added_mass_pa_s2_m();
    Ok(s.iter().map(|v| v * scale).collect())
}

/// Puts the liquid's added mass of the operator `s` (SI, as [`wetted_added_mass_operator`]
/// gives it) into the model's mass matrix; returns the operator's largest relative
/// asymmetry. Its symmetric part (the same kinetic energy `x' M_a x`) is what goes in.
pub fn add_liquid_mass(model: &mut Model, s: &[f64]) -> Result<f64, CommandError> {
    let fail = |e: struct_fe::StructError| CommandError::Failed(format!("added mass: {e}"));
    let mut added = model.added_mass(s).map_err(fail)?;
    let b = &added.block;
    let scale = b.amax();
    let sym = (b + b.transpose()) * 0.5;
    let asymmetry = (b - &sym).amax() / scale;
    added.block = sym;
    model.augment_mass(&added).map_err(fail)?;
    Ok(asymmetry)
}

/// Legendre polynomials P_0..P_nmax at x.
pub fn legendre(nmax: usize, x: f64) -> Vec<f64> {
    let mut p = vec![1.0, x];
    for n in 1..nmax {
        let nf = n as f64;
        p.push(((2.0 * nf + 1.0) * x * p[n] - nf * p[n - 1]) / (nf + 1.0));
    }
    p.truncate(nmax + 1);
    p
}

/// The wetted nodes' displacements (r, z) of the equation-space vector `shape`, in wetted
/// order (the order of `model.wetted.nodes_rz_m`).
pub fn wetted_displacements(model: &Model, shape: &[f64]) -> Vec<[f64; 2]> {
    model.probe(shape, &model.wetted.structure_nodes)
}

/// Shares of the Legendre orders 0..=nmax in the radial part of a sphere's wetted (outer)
/// surface displacement `d` ([`wetted_displacements`]), about the centre `centre_z_m` on the
/// axis: c_n^2 2 / (2 n + 1) over the integral of w^2, both over sin(theta) d theta
/// (trapezoidal rule over the nodes' polar angles). They sum to 1 for a field the orders
/// resolve; n = 1 is the rigid translation along the axis.
pub fn legendre_shares(model: &Model, d: &[[f64; 2]], centre_z_m: f64, nmax: usize) -> Vec<f64> {
    /// A wetted node: its polar angle, radial displacement and P_0..P_nmax at cos(theta).
    struct Sample {
        theta: f64,
        w: f64,
        p: Vec<f64>,
    }
    let mut samples: Vec<Sample> = model
        .wetted
        .nodes_rz_m
        .iter()
        .zip(d)
        .map(|(x, u)| {
            let (r, z) = (x[0], x[1] - centre_z_m);
            let radius = r.hypot(z);
            let theta = (z / radius).clamp(-1.0, 1.0).acos();
            Sample {
                theta,
                w: (u[0] * r + u[1] * z) / radius,
                p: legendre(nmax, theta.cos()),
            }
        })
        .collect();
    samples.sort_by(|a, b| a.theta.total_cmp(&b.theta));
    let integral = |f: &dyn Fn(&Sample) -> f64| {
        samples
            .windows(2)
            .map(|w| {
                let (t0, t1) = (w[0].theta, w[1].theta);
                0.5 * (t1 - t0) * (f(&w[0]) * t0.sin() + f(&w[1]) * t1.sin())
            })
            .sum::<f64>()
    };
    let total = integral(&|s| s.w * s.w);
    (0..=nmax)
        .map(|n| {
            let c = (2 * n + 1) as f64 / 2.0 * integral(&|s| s.w * s.p[n]);
            c * c * 2.0 / (2 * n + 1) as f64 / total
        })
        .collect()
}

/// The dominant Legendre order of a sphere mode's radial displacement (`d` as for
/// [`legendre_shares`]) and its share.
pub fn dominant_order(model: &Model, d: &[[f64; 2]], centre_z_m: f64) -> (usize, f64) {
    legendre_shares(model, d, centre_z_m, 12)
        .into_iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .expect("orders")
}

/// A plate mode's shape on its lowest wetted face (the bottom one when both are wetted), `d`
/// the wetted nodes' displacements ([`wetted_displacements`]): `None` for a mode that moves
/// mostly in the plate's plane, else its nodal circles, the sign changes of the axial
/// displacement from the axis outwards (values below 1e-3 of the largest, as at the clamp,
/// skipped).
pub fn nodal_circles(model: &Model, d: &[[f64; 2]]) -> Option<usize> {
    let x = &model.wetted.nodes_rz_m;
    let lowest = x.iter().map(|x| x[1]).fold(f64::MAX, f64::min);
    let span = x.iter().map(|x| x[1]).fold(f64::MIN, f64::max) - lowest;
    let mut face: Vec<(f64, [f64; 2])> = x
        .iter()
        .zip(d)
        .filter(|(x, _)| x[1] - lowest <= 1e-6 * span.max(f64::MIN_POSITIVE))
        .map(|(x, &u)| (x[0], u))
        .collect();
    face.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (axial, radial) = face.iter().fold((0.0, 0.0), |(a, r), s| {
        (a + s.1[1] * s.1[1], r + s.1[0] * s.1[0])
    });
    if radial > axial {
        return None;
    }
    let largest = face.iter().fold(0.0_f64, |m, s| m.max(s.1[1].abs()));
    let signs: Vec<bool> = face
        .iter()
        .filter(|s| s.1[1].abs() > 1e-3 * largest)
        .map(|s| s.1[1] > 0.0)
        .collect();
    Some(signs.windows(2).filter(|w| w[0] != w[1]).count())
}

/// How a structure's mode shapes are described.
#[derive(Clone, Copy, Debug)]
pub enum ShapeKind {
    /// A hollow sphere: the Legendre order of the radial motion.
    Sphere {
        /// The sphere's centre on the axis, m.
        centre_z_m: f64,
    },
    /// A plate: its nodal circles.
    Plate,
}

impl ShapeKind {
    /// How the modes of the structure `spec` (its `model`) are described.
    pub fn of(spec: &StructureSpec, model: &Model) -> ShapeKind {
        match spec.kind {
            StructureKind::FeSphere(_) => {
                let z = model.wetted.nodes_rz_m.iter().map(|x| x[1]);
                let (lo, hi) = z.fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(v), h.max(v)));
                ShapeKind::Sphere {
                    centre_z_m: 0.5 * (lo + hi),
                }
            }
            _ => ShapeKind::Plate,
        }
    }

    /// "n = 2" (with the order's share when under 0.9); "1 nodal circle", "in-plane"; `d` the
    /// mode's wetted displacements ([`wetted_displacements`]).
    pub fn describe(&self, model: &Model, d: &[[f64; 2]]) -> String {
        match *self {
            ShapeKind::Sphere { centre_z_m } => {
                let (n, share) = dominant_order(model, d, centre_z_m);
                if share < 0.9 {
                    format!("n = {n} (share {share:.2})")
                } else {
                    format!("n = {n}")
                }
            }
            ShapeKind::Plate => match nodal_circles(model, d) {
                None => "in-plane".into(),
                Some(1) => "1 nodal circle".into(),
                Some(k) => format!("{k} nodal circles"),
            },
        }
    }
}

/// The bubble's free-field period (s): Rayleigh-Plesset from the case's initial state to the
/// first volume minimum after a maximum (None if there is none within ten time units
/// R_max sqrt(rho / P_o), e.g. for a bubble in equilibrium).
pub fn bubble_period_s(resolved: &Resolved) -> Option<f64> {
    RayleighPlesset::from(&resolved.scene.bubble)
        .solve(10.0, 1e-10)
        .min
        .map(|(t, _)| t * resolved.scales.time_s)
}

/// A structure's modes as the report keeps them.
struct Described {
    hz: Vec<f64>,
    shapes: Vec<String>,
    /// The wetted nodes' displacements.
    displacements: Vec<Vec<[f64; 2]>>,
}

/// The lowest `count` modes of every finite-element structure of the case, dry and wet (the
/// liquid's added mass at the case's initial state).
pub fn structure_modes(resolved: Resolved, count: usize) -> Result<ModesReport, CommandError> {
    let case = resolved.case.name.clone();
    let fe: Vec<StructureSpec> = resolved
        .structures
        .iter()
        .filter(|s| !matches!(s.kind, StructureKind::Rigid { .. }))
        .cloned()
        .collect();
    if fe.is_empty() {
        return Err(CommandError::Input(format!(
            "case {case}: no finite-element structure (a rigid or fixed body has no natural modes)"
        )));
    }
    let bubble_period_s = bubble_period_s(&resolved);
    let scales = resolved.scales;
    let sim = Simulation::new(resolved.scene)
        .map_err(|e| CommandError::Failed(format!("the liquid's initial state: {e}")))?;
    let failed = |e: struct_fe::StructError| CommandError::Failed(format!("modes: {e}"));
    let mut structures = Vec::new();
    for spec in fe {
        let mut model = fe_model(&spec)?;
        let dofs = model.equations();
        let kind = ShapeKind::of(&spec, &model);
        let described = |model: &Model| -> Result<Described, CommandError> {
            let modes = natural_modes(model, count).map_err(failed)?;
            let displacements: Vec<Vec<[f64; 2]>> = modes
                .iter()
                .map(|m| wetted_displacements(model, &m.shape))
                .collect();
            Ok(Described {
                hz: modes.iter().map(|m| m.frequency_hz).collect(),
                shapes: displacements
                    .iter()
                    .map(|d| kind.describe(model, d))
                    .collect(),
                displacements,
            })
        };
        let dry = described(&model)?;
        let operator = wetted_added_mass_operator(&sim, &spec, scales)?;
        let asymmetry = add_liquid_mass(&mut model, &operator)?;
        let wet = described(&model)?;
        structures.push(StructureModes {
            body: spec.name.clone(),
            dofs,
            dry_hz: dry.hz,
            dry_shapes: dry.shapes,
            wet_hz: wet.hz,
            wet_shapes: wet.shapes,
            wetted_rz_m: model.wetted.nodes_rz_m.clone(),
            wetted_edges: model.wetted.edges.clone(),
            wet_displacements: wet.displacements,
            asymmetry,
        });
    }
    Ok(ModesReport {
        case,
        bubble_period_s,
        structures,
    })
}

/// A frequency's period (s), None for a zero-frequency mode of a free structure (below 1e-6
/// of the highest listed).
fn period_s(f_hz: f64, highest_hz: f64) -> Option<f64> {
    (f_hz > 1e-6 * highest_hz).then(|| 1.0 / f_hz)
}

/// One line of the tables.
struct Row<'a> {
    dry_hz: f64,
    dry_shape: &'a str,
    wet_hz: f64,
    wet_shape: &'a str,
    /// The wet period (s), None for a rigid mode.
    period_s: Option<f64>,
    /// Over the bubble's period.
    ratio: Option<f64>,
}

fn rows(s: &StructureModes, bubble_period_s: Option<f64>) -> Vec<Row<'_>> {
    let highest = s.wet_hz.iter().copied().fold(0.0, f64::max);
    (0..s.dry_hz.len().min(s.wet_hz.len()))
        .map(|k| {
            let period_s = period_s(s.wet_hz[k], highest);
            Row {
                dry_hz: s.dry_hz[k],
                dry_shape: &s.dry_shapes[k],
                wet_hz: s.wet_hz[k],
                wet_shape: &s.wet_shapes[k],
                period_s,
                ratio: period_s.zip(bubble_period_s).map(|(p, b)| p / b),
            }
        })
        .collect()
}

/// `modes.csv`: `body`, `mode`, `dry_hz`, `dry_shape`, `wet_hz`, `wet_shape`,
/// `wet_period_s`, `wet_period_over_bubble_period` (empty for a rigid mode, or without a bubble
/// period).
pub fn csv(report: &ModesReport) -> String {
    let mut o = String::from(
        "body,mode,dry_hz,dry_shape,wet_hz,wet_shape,wet_period_s,wet_period_over_bubble_period\n",
    );
    let cell = |x: Option<f64>, f: &dyn Fn(f64) -> String| x.map_or(String::new(), f);
    for s in &report.structures {
        for (k, r) in rows(s, report.bubble_period_s).into_iter().enumerate() {
            let _ = writeln!(
                o,
                "{},{},{:.6e},{},{:.6e},{},{},{}",
                s.body,
                k + 1,
                r.dry_hz,
                r.dry_shape,
                r.wet_hz,
                r.wet_shape,
                cell(r.period_s, &|p| format!("{p:.6e}")),
                cell(r.ratio, &|x| format!("{x:.6}"))
            );
        }
    }
    o
}

/// `modes.md` (also printed): a table per structure.
pub fn markdown(report: &ModesReport) -> String {
    let mut o = String::new();
    let bubble = match report.bubble_period_s {
        Some(t) => format!("{:.3} ms", 1e3 * t),
        None => {
            "none (the free-field bubble does not grow and collapse from its initial state)".into()
        }
    };
    let _ = writeln!(
        o,
        "# Natural modes of {}\n\nDry: in vacuum. Wet: with the liquid's added mass at the case's initial state (the BEM operator the coupled runs use). Each column ascending on its own. Bubble period (free field, Rayleigh-Plesset): {bubble}.\n",
        report.case
    );
    for s in &report.structures {
        let _ = writeln!(
            o,
            "## {} ({} free DOFs; operator asymmetry {:.1e})\n\n| mode | dry (Hz) | dry shape | wet (Hz) | wet shape | wet period (ms) | wet period / bubble period |\n|---|---|---|---|---|---|---|",
            s.body, s.dofs, s.asymmetry
        );
        for (k, r) in rows(s, report.bubble_period_s).into_iter().enumerate() {
            let _ = writeln!(
                o,
                "| {} | {:.4} | {} | {:.4} | {} | {} | {} |",
                k + 1,
                r.dry_hz,
                r.dry_shape,
                r.wet_hz,
                r.wet_shape,
                r.period_s
                    .map_or("rigid".into(), |p| format!("{:.3}", 1e3 * p)),
                r.ratio.map_or("-".into(), |x| format!("{x:.3}"))
            );
        }
        o.push('\n');
    }
    o
}

/// How many wet modes the figure draws (the lowest that are not rigid).
const DRAWN_MODES: usize = 4;

/// The wetted surface's edges joined into polylines (a new one wherever an edge does not
/// start where the last ended), each as a list of wetted-node indices.
fn chains(edges: &[[usize; 2]]) -> Vec<Vec<usize>> {
    let mut out: Vec<Vec<usize>> = Vec::new();
    for &[a, b] in edges {
        match out.last_mut() {
            Some(c) if c.last() == Some(&a) => c.push(b),
            _ => out.push(vec![a, b]),
        }
    }
    out
}

/// `modes_<body>.svg` / `.png`: the wetted surface at rest and deformed in each of the lowest
/// [`DRAWN_MODES`] wet modes that are not rigid, side by side (a plate's stacked), each mode's
/// largest displacement drawn as a tenth of the surface's size.
pub fn write_mode_figures(report: &ModesReport, dir: &Path) -> Result<Vec<PathBuf>, CommandError> {
    use crate::plot::{write_shapes, Shade, Shape, ShapeFigure};
    let mut written = Vec::new();
    for s in &report.structures {
        let (r, z): (Vec<f64>, Vec<f64>) = s.wetted_rz_m.iter().map(|x| (x[0], x[1])).unzip();
        let span = |v: &[f64]| {
            v.iter()
                .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)))
        };
        let ((r0, r1), (z0, z1)) = (span(&r), span(&z));
        let size = (r1 - r0).max(z1 - z0);
        // a flat structure is stacked, a round one laid side by side
        let offset = if r1 - r0 > 2.0 * (z1 - z0) {
            [0.0, -0.45 * size]
        } else {
            [1.4 * (r1 - r0).max(0.5 * size), 0.0]
        };
        let highest = s.wet_hz.iter().copied().fold(0.0, f64::max);
        let drawn: Vec<usize> = (0..s.wet_hz.len())
            .filter(|&k| period_s(s.wet_hz[k], highest).is_some())
            .take(DRAWN_MODES)
            .collect();
        let polylines = chains(&s.wetted_edges);
        let mut shapes = Vec::new();
        let mut legend = Vec::new();
        for (slot, &k) in drawn.iter().enumerate() {
            let d = &s.wet_displacements[k];
            let largest = d.iter().fold(0.0_f64, |m, v| m.max(v[0].hypot(v[1])));
            let scale = if largest > 0.0 {
                0.1 * size / largest
            } else {
                0.0
            };
            let shift = [offset[0] * slot as f64, offset[1] * slot as f64];
            let shade = Shade::Sequence(slot as f64 / (drawn.len().max(2) - 1) as f64);
            for c in &polylines {
                let at = |j: usize, a: f64| {
                    let (x, u) = (s.wetted_rz_m[j], d[j]);
                    (x[0] + shift[0] + a * u[0], x[1] + shift[1] + a * u[1])
                };
                shapes.push(Shape {
                    points: c.iter().map(|&j| at(j, 0.0)).collect(),
                    shade: Shade::Neutral,
                    width: 1,
                });
                shapes.push(Shape {
                    points: c.iter().map(|&j| at(j, scale)).collect(),
                    shade,
                    width: 2,
                });
            }
            // short enough for the legend column
            let shape = s.wet_shapes[k].replace(" nodal circle", " circle");
            legend.push((format!("{}: {:.2} Hz, {shape}", k + 1, s.wet_hz[k]), shade));
        }
        legend.push(("at rest".to_string(), Shade::Neutral));
        // the last mode drawn is the farthest out (offsets go right and down)
        let n = drawn.len().max(1) as f64 - 1.0;
        let pad = 0.2 * size;
        let view = (
            r0 - pad..r1 + offset[0] * n + pad,
            z0 + offset[1] * n - pad..z1 + pad,
        );
        let title = format!(
            "{}: wet modes of {} (largest displacement drawn as a tenth of its size)",
            report.case, s.body
        );
        let fig = ShapeFigure::meridians(&title, &shapes, &legend, view);
        for ext in ["svg", "png"] {
            let path = dir.join(format!("modes_{}.{ext}", s.body));
            write_shapes(&path, &fig)
                .map_err(|e| CommandError::Failed(format!("{}: {e:#}", path.display())))?;
            written.push(path);
        }
    }
    Ok(written)
}

/// The command: writes `modes.csv`, `modes.md` and the figures `modes_<body>.svg` / `.png`
/// into `out` [default: `results/<name>-modes/`]; returns the directory and the markdown.
pub fn modes(
    case: &Path,
    out: Option<&Path>,
    count: usize,
) -> Result<(PathBuf, String), CommandError> {
    if count == 0 {
        return Err(CommandError::Input("--count must be at least 1".into()));
    }
    let resolved = load_case(case)?;
    let report = structure_modes(resolved, count)?;
    let dir = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{}-modes", report.case)));
    std::fs::create_dir_all(&dir)
        .map_err(|e| CommandError::Failed(format!("{}: {e}", dir.display())))?;
    let md = markdown(&report);
    for (name, text) in [("modes.csv", csv(&report)), ("modes.md", md.clone())] {
        let path = dir.join(name);
        crate::io::write_atomically(&path, text)
            .map_err(|e| CommandError::Failed(format!("{}: {e}", path.display())))?;
    }
    write_mode_figures(&report, &dir)?;
    Ok((dir, md))
}
