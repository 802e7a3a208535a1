//! Figures and comparison tables of runs (`bubblefsi plot`, and the end of `bubblefsi run`),
//! made from what a run directory holds: `history.csv`, `contours.csv`, `summary.json` and
//! `case.resolved.toml`. Every figure is written as SVG and as PNG with the same stem.

use crate::plot::{write_plot, write_shapes, Figure, Series, Shade, Shape, ShapeFigure};
use crate::CommandError;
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
fn read_history(dir: &Path) -> Result<History, String> {
    let csv = dir.join("history.csv");
    let text =
        std::fs::read_to_string(&csv).map_err(|e| format!("cannot read {}: {e}", csv.display()))?;
    let h = History::parse(&text).ok_or_else(|| format!("{} is empty", csv.display()))?;
    if h.rows.is_empty() {
        return Err(format!("{} has no data rows", csv.display()));
    }
    if h.column("t_s").is_none() {
        return Err(format!("{} has no column t_s", csv.display()));
    }
    Ok(h)
}

const MS: f64 = 1e3;
const T_LABEL: &str = "t (ms)";

/// Writes `dir/<stem>.svg` and `dir/<stem>.png`.
fn write_line_figure(
    dir: &Path,
    stem: &str,
    fig: &Figure,
    written: &mut Vec<PathBuf>,
) -> Result<(), String> {
    for ext in ["svg", "png"] {
        let path = dir.join(format!("{stem}.{ext}"));
        write_plot(&path, fig).map_err(|e| format!("{}: {e:#}", path.display()))?;
        written.push(path);
    }
    Ok(())
}

/// Reads `history.csv` (and `contours.csv` when there is one) in a run directory and writes
/// the run's figures next to them with the default options; returns their paths. See
/// [`write_run_figures_with`].
pub fn write_run_figures(dir: &Path) -> Result<Vec<PathBuf>, String> {
    write_run_figures_with(dir, &PlotOptions::default())
}

/// The figures of one run, each as `.svg` and `.png`: `radius` (equivalent_radius_m against
/// t_s), `poles` (z_top_m and z_bottom_m), `energy` (energy_drift), `pressure` (one series per
/// probe column `p_<name>_pa`, if any), `displacement` (the `uz_<body>_m` and
/// `ur_max_<body>_m` columns of structure-driven bodies, if any) and `contours` (bubble and
/// body meridians at [`CONTOUR_FRAMES`] instants from `contours.csv`, if it has any). A figure
/// whose columns are missing is left out. Time axes in ms.
pub fn write_run_figures_with(dir: &Path, opts: &PlotOptions) -> Result<Vec<PathBuf>, String> {
    let h = read_history(dir)?;
    run_figures(dir, &h, opts)
}

fn run_figures(dir: &Path, h: &History, opts: &PlotOptions) -> Result<Vec<PathBuf>, String> {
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
            std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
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

/// One event of a displacement history.
#[derive(Clone, Debug, PartialEq)]
pub struct DisplacementEvent {
    /// "start", "turn", "largest" or "end".
    pub event: &'static str,
    pub t_s: f64,
    pub uz_m: f64,
    /// Direction of the motion from here on (+1 up, -1 down; 0 at the end).
    pub then: i8,
    /// The bubble's volume over its largest volume of the run.
    pub volume_fraction: f64,
    /// Before (true) or after the bubble's largest volume.
    pub growing: bool,
}

/// The turning points of a displacement history `u(t)`, with the bubble's volume `v`: the
/// start, every reversal of the motion that moves back by more than 5 % of the history's range
/// (smaller wiggles are ringing, not a reversal), the largest displacement and the end.
pub fn displacement_events(t: &[f64], u: &[f64], v: &[f64]) -> Vec<DisplacementEvent> {
    let n = t.len().min(u.len()).min(v.len());
    if n < 2 {
        return Vec::new();
    }
    let (lo, hi) = u[..n]
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
    let threshold = 0.05 * (hi - lo);
    let v_max = v[..n].iter().cloned().fold(f64::MIN, f64::max);
    let i_vmax = v[..n].iter().position(|&x| x == v_max).unwrap_or(0);
    let at = |i: usize, event: &'static str, then: i8| DisplacementEvent {
        event,
        t_s: t[i],
        uz_m: u[i],
        then,
        volume_fraction: if v_max > 0.0 { v[i] / v_max } else { 0.0 },
        growing: i < i_vmax,
    };
    // turning points by a zigzag filter: the running extreme becomes a turn once the
    // history has come back from it by more than the threshold
    let mut turns: Vec<(usize, i8)> = Vec::new();
    let mut direction: i8 = 0;
    let mut extreme = 0;
    for i in 1..n {
        match direction {
            0 => {
                if (u[i] - u[0]).abs() > threshold {
                    direction = if u[i] > u[0] { 1 } else { -1 };
                    extreme = i;
                }
            }
            d => {
                let d = f64::from(d);
                if (u[i] - u[extreme]) * d > 0.0 {
                    extreme = i;
                } else if (u[extreme] - u[i]) * d > threshold {
                    direction = -direction;
                    turns.push((extreme, direction));
                    extreme = i;
                }
            }
        }
    }
    let first = turns.first().map_or(direction, |&(_, d)| -d);
    let mut events = vec![at(0, "start", first)];
    events.extend(turns.iter().map(|&(i, d)| at(i, "turn", d)));
    let largest = (0..n)
        .max_by(|&a, &b| u[a].abs().total_cmp(&u[b].abs()))
        .unwrap_or(0);
    let then = turns
        .iter()
        .rev()
        .find(|(i, _)| *i <= largest)
        .map_or(first, |&(_, d)| d);
    events.push(at(largest, "largest", then));
    events.push(at(n - 1, "end", 0));
    events.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    events
}

/// `displacements.csv` and `displacements.md`: the [`displacement_events`] of every `uz_`
/// column. For a probe's column (`case.resolved.toml` gives its place) the motion is also
/// named away from or toward the bubble (from the bubble's initial centre).
fn displacement_phases(dir: &Path, h: &History) -> Option<(String, String)> {
    let t = h.named("t_s")?;
    let v = h.named("volume_m3")?;
    let case: Option<toml::Table> = std::fs::read_to_string(dir.join("case.resolved.toml"))
        .ok()
        .and_then(|t| toml::from_str(&t).ok());
    // +1 when up is away from the bubble, -1 when toward it
    let away_sign = |probe: &str| -> Option<f64> {
        let c = case.as_ref()?;
        let zb = point_rz(c.get("bubble")?.get("center_m")?)?.1;
        let p = c
            .get("probe")?
            .as_array()?
            .iter()
            .find(|p| p.get("name").and_then(|n| n.as_str()) == Some(probe))?;
        let zp = point_rz(p.get("at_m")?)?.1;
        Some(if zp > zb { 1.0 } else { -1.0 })
    };
    let mut csv =
        String::from("column,event,t_s,uz_m,then_moves,bubble_volume_fraction,bubble_phase\n");
    let mut md = String::from(
        "| displacement | event | t (ms) | u_z (mm) | then moves | bubble V / V_max | bubble |\n|---|---|---|---|---|---|---|\n",
    );
    let mut any = false;
    for (c, name) in h.names.iter().enumerate() {
        let Some(label) = name.strip_prefix("uz_").and_then(|n| n.strip_suffix("_m")) else {
            continue;
        };
        any = true;
        let sign = away_sign(label);
        for e in displacement_events(&t, &h.values(c), &v) {
            let moves = match (e.then, sign) {
                (0, _) => "-".to_string(),
                (d, Some(s)) => {
                    let up = if d > 0 { "up" } else { "down" };
                    let away = if f64::from(d) * s > 0.0 {
                        "away from the bubble"
                    } else {
                        "toward the bubble"
                    };
                    format!("{up} ({away})")
                }
                (d, None) => (if d > 0 { "up" } else { "down" }).to_string(),
            };
            let phase = if e.growing { "growing" } else { "collapsing" };
            csv += &format!(
                "{label},{},{},{},{moves},{},{phase}\n",
                e.event, e.t_s, e.uz_m, e.volume_fraction
            );
            md += &format!(
                "| {label} | {} | {:.3} | {:+.4} | {moves} | {:.3} | {phase} |\n",
                e.event,
                e.t_s * 1e3,
                e.uz_m * 1e3,
                e.volume_fraction
            );
        }
    }
    any.then_some((csv, md))
}

/// The meridians of one output step of `contours.csv`.
#[derive(Clone, Debug, PartialEq)]
struct Frame {
    step: usize,
    t_s: f64,
    /// (surface name, (r, z) per node in node order), in file order; "bubble" first.
    surfaces: Vec<(String, Vec<(f64, f64)>)>,
}

/// Parses `contours.csv` (`step,t_s,surface,node,r_m,z_m`); malformed lines are skipped.
fn parse_contours(text: &str) -> Vec<Frame> {
    let mut frames: Vec<Frame> = Vec::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if f.len() != 6 {
            continue;
        }
        let (Ok(step), Ok(t), Ok(r), Ok(z)) = (
            f[0].parse::<usize>(),
            f[1].parse::<f64>(),
            f[4].parse::<f64>(),
            f[5].parse::<f64>(),
        ) else {
            continue;
        };
        if f[3].parse::<usize>().is_err() {
            continue;
        }
        if frames.last().is_none_or(|fr| fr.step != step) {
            frames.push(Frame {
                step,
                t_s: t,
                surfaces: Vec::new(),
            });
        }
        let frame = frames.last_mut().expect("pushed");
        match frame.surfaces.iter_mut().find(|(n, _)| n == f[2]) {
            Some((_, pts)) => pts.push((r, z)),
            None => frame.surfaces.push((f[2].to_string(), vec![(r, z)])),
        }
    }
    frames
}

/// Indices of up to `n` frames evenly spaced in time (nearest frame to each target time),
/// always the first and the last, in time order without repeats.
fn pick_frames(times: &[f64], n: usize) -> Vec<usize> {
    if times.is_empty() || n == 0 {
        return Vec::new();
    }
    let (t0, t1) = (times[0], times[times.len() - 1]);
    let mut picked: Vec<usize> = Vec::new();
    for k in 0..n {
        let target = if n == 1 {
            t1
        } else {
            t0 + (t1 - t0) * k as f64 / (n - 1) as f64
        };
        let best = (0..times.len())
            .min_by(|&a, &b| {
                (times[a] - target)
                    .abs()
                    .total_cmp(&(times[b] - target).abs())
            })
            .expect("not empty");
        if !picked.contains(&best) {
            picked.push(best);
        }
    }
    picked.sort_unstable();
    picked
}

/// A meridian (top axis point to bottom one, r >= 0) and its mirror image: the section.
fn section(meridian: &[(f64, f64)]) -> Vec<(f64, f64)> {
    meridian
        .iter()
        .copied()
        .chain(meridian.iter().rev().map(|&(r, z)| (-r, z)))
        .collect()
}

/// Number formatted with `digits` significant digits, without an exponent for moderate
/// magnitudes (`31.25`, `0.001234`, `1.234e6`).
fn sig(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return String::new();
    }
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor() as i32;
    if (-3..5).contains(&e) {
        let decimals = (digits as i32 - 1 - e).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.prec$e}", prec = digits.saturating_sub(1))
    }
}

/// The bubble contours at a sequence of instants with the bodies at the same instants (their
/// displacement from the first frame multiplied by the exaggeration); a body that does not
/// move is drawn once in grey.
fn write_contour_figure(path: &Path, frames: &[Frame], opts: &PlotOptions) -> Result<(), String> {
    let times: Vec<f64> = frames.iter().map(|f| f.t_s).collect();
    let picked = pick_frames(&times, CONTOUR_FRAMES);
    let reference = &frames[0];
    let shade = |k: usize| {
        Shade::Sequence(if picked.len() > 1 {
            k as f64 / (picked.len() - 1) as f64
        } else {
            0.0
        })
    };
    let x = opts.exaggeration;
    let mut shapes = Vec::new();
    let mut legend = Vec::new();
    let mut bubble_points: Vec<(f64, f64)> = Vec::new();
    let mut body_points: Vec<(f64, f64)> = Vec::new();
    // bodies: names in the reference frame (all but the bubble); moving if any node moves
    let body_names: Vec<&str> = reference
        .surfaces
        .iter()
        .map(|(n, _)| n.as_str())
        .filter(|n| *n != "bubble")
        .collect();
    let displaced = |name: &str, frame: &Frame| -> Option<Vec<(f64, f64)>> {
        let cur = &frame.surfaces.iter().find(|(n, _)| n == name)?.1;
        let r0 = &reference.surfaces.iter().find(|(n, _)| n == name)?.1;
        Some(if cur.len() == r0.len() {
            cur.iter()
                .zip(r0)
                .map(|(c, o)| (o.0 + x * (c.0 - o.0), o.1 + x * (c.1 - o.1)))
                .collect()
        } else {
            cur.clone()
        })
    };
    let mut moving_bodies = Vec::new();
    for name in &body_names {
        let r0 = &reference
            .surfaces
            .iter()
            .find(|(n, _)| n == name)
            .expect("a name of the reference")
            .1;
        let moves = picked.iter().any(|&i| {
            frames[i]
                .surfaces
                .iter()
                .find(|(n, _)| n == name)
                .is_some_and(|(_, p)| p != r0)
        });
        if moves {
            moving_bodies.push(*name);
        } else {
            let s = section(r0);
            body_points.extend(&s);
            shapes.push(Shape {
                points: s,
                shade: Shade::Neutral,
                width: 2,
            });
            legend.push((format!("{name} (fixed)"), Shade::Neutral));
        }
    }
    for (k, &i) in picked.iter().enumerate() {
        let frame = &frames[i];
        for name in &moving_bodies {
            if let Some(m) = displaced(name, frame) {
                let s = section(&m);
                body_points.extend(&s);
                shapes.push(Shape {
                    points: s,
                    shade: shade(k),
                    width: 1,
                });
            }
        }
        if let Some((_, m)) = frame.surfaces.iter().find(|(n, _)| n == "bubble") {
            let s = section(m);
            bubble_points.extend(&s);
            shapes.push(Shape {
                points: s,
                shade: shade(k),
                width: 2,
            });
        }
        legend.push((format!("t = {} ms", sig(frame.t_s * MS, 4)), shade(k)));
    }
    let view = contour_view(&bubble_points, &body_points);
    let title = if moving_bodies.is_empty() {
        "Bubble contours".to_string()
    } else if x == 1.0 {
        "Bubble contours and body surfaces".to_string()
    } else {
        format!("Bubble contours and body surfaces (body displacements x {x})")
    };
    let fig = ShapeFigure::meridians(&title, &shapes, &legend, view);
    write_shapes(path, &fig).map_err(|e| format!("{}: {e:#}", path.display()))
}

/// The region of the contour figure: the bubble's bounding box, grown to take in the body
/// points near it (within half the bubble's size), plus a margin of 8 % of the bubble's size.
fn contour_view(
    bubble: &[(f64, f64)],
    body: &[(f64, f64)],
) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let bbox = |pts: &mut dyn Iterator<Item = (f64, f64)>| {
        pts.filter(|p| p.0.is_finite() && p.1.is_finite()).fold(
            (
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ),
            |b, p| (b.0.min(p.0), b.1.max(p.0), b.2.min(p.1), b.3.max(p.1)),
        )
    };
    let mut b = bbox(&mut bubble.iter().copied());
    if b.0 > b.1 {
        // no bubble: show the bodies
        b = bbox(&mut body.iter().copied());
        if b.0 > b.1 {
            return (-1.0..1.0, -1.0..1.0);
        }
        let size = (b.1 - b.0).max(b.3 - b.2).max(f64::MIN_POSITIVE);
        let m = 0.08 * size;
        return (b.0 - m..b.1 + m, b.2 - m..b.3 + m);
    }
    let size = (b.1 - b.0).max(b.3 - b.2).max(f64::MIN_POSITIVE);
    let near = 0.5 * size;
    let mut v = b;
    for &(px, pz) in body {
        if px >= b.0 - near && px <= b.1 + near && pz >= b.2 - near && pz <= b.3 + near {
            v = (v.0.min(px), v.1.max(px), v.2.min(pz), v.3.max(pz));
        }
    }
    let m = 0.08 * size;
    (v.0 - m..v.1 + m, v.2 - m..v.3 + m)
}

/// Vertex (time, value) of the parabola through three samples, if it lies between the outer
/// two.
fn parabola_vertex(t: [f64; 3], v: [f64; 3]) -> Option<(f64, f64)> {
    let d = (t[0] - t[1]) * (t[0] - t[2]) * (t[1] - t[2]);
    if d == 0.0 || !d.is_finite() {
        return None;
    }
    let a = (t[2] * (v[1] - v[0]) + t[1] * (v[0] - v[2]) + t[0] * (v[2] - v[1])) / d;
    let b =
        (t[2] * t[2] * (v[0] - v[1]) + t[1] * t[1] * (v[2] - v[0]) + t[0] * t[0] * (v[1] - v[2]))
            / d;
    if a == 0.0 {
        return None;
    }
    let tv = -b / (2.0 * a);
    if !(tv >= t[0] && tv <= t[2]) {
        return None;
    }
    let c = v[0] - a * t[0] * t[0] - b * t[0];
    Some((tv, a * tv * tv + b * tv + c))
}

/// (time, value) at sample `i`, refined by the parabola through its neighbours when it is an
/// interior sample and the vertex is at least as extreme (`sign` +1 for a maximum, -1 for a
/// minimum).
fn refined(t: &[f64], v: &[f64], i: usize, sign: f64) -> (f64, f64) {
    if i > 0 && i + 1 < v.len() {
        if let Some((tv, vv)) =
            parabola_vertex([t[i - 1], t[i], t[i + 1]], [v[i - 1], v[i], v[i + 1]])
        {
            if sign * vv >= sign * v[i] {
                return (tv, vv);
            }
        }
    }
    (t[i], v[i])
}

/// Index of the first maximum of `r`: the first sample after which it decreases (0 for a
/// cavity that starts at its largest); None while it is still growing at the end.
pub fn first_max_index(r: &[f64]) -> Option<usize> {
    (0..r.len().saturating_sub(1)).find(|&i| r[i + 1] < r[i])
}

/// (time, value) of the first minimum of `r` after its first maximum (the bubble period for
/// the equivalent radius), refined by a parabola; None if the history ends before it.
pub fn first_min_after_max(t: &[f64], r: &[f64]) -> Option<(f64, f64)> {
    let i0 = first_max_index(r)?;
    let i = (i0 + 1..r.len().saturating_sub(1)).find(|&i| r[i + 1] > r[i])?;
    Some(refined(t, r, i, -1.0))
}

/// (time, value) of the largest maximum of `r` (R_max), refined by a parabola.
pub fn max_of(t: &[f64], r: &[f64]) -> Option<(f64, f64)> {
    let i = (0..r.len())
        .filter(|&i| r[i].is_finite())
        .max_by(|&a, &b| r[a].total_cmp(&r[b]))?;
    Some(refined(t, r, i, 1.0))
}

/// (time, value) of the peak of `p` after the first maximum of the equivalent radius `r`
/// (collapse and jet loading, as `summary.json` defines it), refined by a parabola; None if the
/// history ends before the first maximum.
pub fn collapse_peak(t: &[f64], r: &[f64], p: &[f64]) -> Option<(f64, f64)> {
    let i0 = first_max_index(r)?;
    let i = (i0..p.len())
        .filter(|&i| p[i].is_finite())
        .max_by(|&a, &b| p[a].total_cmp(&p[b]))?;
    Some(refined(t, p, i, 1.0))
}

/// One run of a comparison.
/// A probe's collapse-phase peak in one run.
struct ProbePeak {
    name: String,
    /// (peak pressure Pa, time s): from `summary.json`, else from the history.
    pressure: Option<(f64, f64)>,
    /// Peak overpressure, Pa, from `summary.json` (absent without one).
    overpressure: Option<f64>,
}

struct Run {
    dir: PathBuf,
    /// Legend label: the case name (the directory when two runs share a case name).
    label: String,
    case: String,
    history: History,
    /// The probe nearest the initial bubble centre (from `case.resolved.toml`), else the
    /// first probe column.
    nearest_probe: Option<String>,
    /// Per probe, in the history's column order.
    peaks: Vec<ProbePeak>,
    period_s: Option<f64>,
    r_max_m: Option<f64>,
}

/// A number at a JSON path of `summary.json`.
fn json_f64(v: &serde_json::Value, path: &[&str]) -> Option<f64> {
    path.iter()
        .try_fold(v, |v, k| v.get(k))
        .and_then(|v| v.as_f64())
        .filter(|x| x.is_finite())
}

/// (r, z) of a point written as `[x, y, z]` or `[r, z]`.
fn point_rz(v: &toml::Value) -> Option<(f64, f64)> {
    let a: Vec<f64> = v
        .as_array()?
        .iter()
        .map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
        .collect::<Option<_>>()?;
    match a[..] {
        [r, z] => Some((r, z)),
        [x, y, z] => Some((x.hypot(y), z)),
        _ => None,
    }
}

/// Name of the probe nearest the initial bubble centre, from `case.resolved.toml`.
fn nearest_probe_of(case: &toml::Table, probes: &[String]) -> Option<String> {
    let centre = point_rz(case.get("bubble")?.get("center_m")?)?;
    case.get("probe")?
        .as_array()?
        .iter()
        .filter_map(|p| {
            let name = p.get("name")?.as_str()?;
            let (r, z) = point_rz(p.get("at_m")?)?;
            probes
                .iter()
                .any(|n| n == name)
                .then(|| (name.to_string(), (r - centre.0).hypot(z - centre.1)))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(n, _)| n)
}

impl Run {
    fn load(dir: &Path, history: History) -> Run {
        let summary: Option<serde_json::Value> = std::fs::read_to_string(dir.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        let case_toml: Option<toml::Table> =
            std::fs::read_to_string(dir.join("case.resolved.toml"))
                .ok()
                .and_then(|t| toml::from_str(&t).ok());
        let case = summary
            .as_ref()
            .and_then(|s| s.get("case")?.as_str().map(str::to_string))
            .or_else(|| {
                case_toml
                    .as_ref()
                    .and_then(|c| c.get("name")?.as_str().map(str::to_string))
            })
            .unwrap_or_else(|| {
                dir.file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_else(|| dir.display().to_string())
            });
        let probes = history.probes();
        let nearest_probe = case_toml
            .as_ref()
            .and_then(|c| nearest_probe_of(c, &probes))
            .or_else(|| probes.first().cloned());
        let t = history.named("t_s").unwrap_or_default();
        let r = history.named("equivalent_radius_m").unwrap_or_default();
        let peaks = probes
            .iter()
            .map(|name| {
                let from_summary = |key: &str| {
                    summary
                        .as_ref()
                        .and_then(|s| json_f64(s, &["probes", name, key]))
                };
                let pressure = from_summary("peak_pressure_pa")
                    .zip(from_summary("time_of_peak_pressure_s"))
                    .or_else(|| {
                        let p = history.named(&format!("p_{name}_pa"))?;
                        collapse_peak(&t, &r, &p).map(|(tp, v)| (v, tp))
                    });
                ProbePeak {
                    name: name.clone(),
                    pressure,
                    overpressure: from_summary("peak_overpressure_pa"),
                }
            })
            .collect();
        let period_s = summary
            .as_ref()
            .and_then(|s| json_f64(s, &["bubble", "time_of_min_volume_s"]))
            .or_else(|| first_min_after_max(&t, &r).map(|m| m.0));
        let r_max_m = summary
            .as_ref()
            .and_then(|s| json_f64(s, &["bubble", "max_equivalent_radius_m"]))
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
fn relative(v: Option<f64>, reference: Option<f64>) -> Option<f64> {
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
fn write_comparison(runs: &[Run], out: &Path) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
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
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
        written.push(path);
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
        histories.push(read_history(dir).map_err(CommandError::Input)?);
    }
    let mut written = Vec::new();
    let mut runs = Vec::new();
    for (dir, h) in dirs.iter().zip(histories) {
        written.extend(run_figures(dir, &h, opts).map_err(CommandError::Failed)?);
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
        written.extend(write_comparison(&runs, &out).map_err(CommandError::Failed)?);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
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

    /// The `.svg` paths among `paths` are `names` (in order), each with its `.png` twin.
    fn assert_svgs(paths: &[PathBuf], names: &[&str]) {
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

    /// contours.csv text: a bubble growing and a two-node body moving up by 1 mm per frame.
    fn contours(frames: usize) -> String {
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
    fn contours_parse_and_frames() {
        let frames = parse_contours(&contours(3));
        assert_eq!(frames.len(), 3, "the partial last line is skipped");
        assert_eq!(frames[1].step, 10);
        assert_eq!(frames[1].surfaces[0].0, "bubble");
        assert_eq!(frames[1].surfaces[0].1.len(), 9);
        assert_eq!(frames[2].surfaces[1].1[2], (0.0, 0.1 + 2e-3));
        let times: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let p = pick_frames(&times, 10);
        assert_eq!(p.len(), 10);
        assert_eq!((p[0], p[9]), (0, 99));
        assert_eq!(pick_frames(&times[..3], 10), vec![0, 1, 2]);
        assert!(pick_frames(&[], 10).is_empty());
        assert_eq!(section(&[(0.0, 1.0), (1.0, 0.0), (0.0, -1.0)]).len(), 6);
    }

    #[test]
    fn table_computations() {
        // R = |sin(pi t)| on [0, 1.4]: maximum at 0.5, first minimum at 1.0
        let t: Vec<f64> = (0..=140).map(|i| i as f64 / 100.0).collect();
        let r: Vec<f64> = t
            .iter()
            .map(|t| (std::f64::consts::PI * t).sin().abs())
            .collect();
        assert_eq!(first_max_index(&r), Some(50));
        let (tm, rm) = first_min_after_max(&t, &r).unwrap();
        assert!((tm - 1.0).abs() < 1e-9 && rm.abs() < 1e-9, "{tm} {rm}");
        let (tx, rx) = max_of(&t, &r).unwrap();
        assert!((tx - 0.5).abs() < 1e-9 && (rx - 1.0).abs() < 1e-9);
        // a pressure with a big growth-phase peak at t = 0 and a collapse peak at t = 0.905
        let p: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t == 0.0 {
                    1e9
                } else {
                    1e5 - 1e7 * (t - 0.905) * (t - 0.905)
                }
            })
            .collect();
        let (tp, pp) = collapse_peak(&t, &r, &p).unwrap();
        assert!(
            (tp - 0.905).abs() < 1e-9 && (pp - 1e5).abs() < 1e-3,
            "{tp} {pp}"
        );
        // histories that stop before the events
        assert_eq!(first_max_index(&r[..40]), None);
        assert_eq!(first_min_after_max(&t[..90], &r[..90]), None);
        assert_eq!(collapse_peak(&t[..40], &r[..40], &p[..40]), None);
        // a cavity at rest at its largest size
        let fall = [1.0, 0.9, 0.7, 0.5, 0.6];
        assert_eq!(first_max_index(&fall), Some(0));
        assert!(
            first_min_after_max(&[0.0, 1.0, 2.0, 3.0, 4.0], &fall)
                .unwrap()
                .0
                > 2.5
        );
        assert_eq!(relative(Some(75.0), Some(100.0)), Some(-0.25));
        assert_eq!(relative(Some(1.0), None), None);
        assert_eq!(sig(31.249, 4), "31.25");
        assert_eq!(sig(1.2345e6, 4), "1.234e6");
        assert_eq!(sig(0.0, 4), "0");
    }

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
