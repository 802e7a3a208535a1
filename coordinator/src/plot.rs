//! Figures written with `plotters`: line plots (error against run time, histories) and shape
//! plots (meridians at equal scale), as SVG or PNG (chosen by the file's extension).
//!
//! Fonts: plotters measures every label to lay a chart out and, in PNG, draws the glyphs; with
//! the `ab_glyph` feature it takes the font from `plotters::style::register_font`. The binary
//! carries DejaVu Sans (`coordinator/assets/DejaVuSans.ttf`, Bitstream Vera license, see
//! `assets/DejaVuSans-LICENSE.txt`) and registers it as `sans-serif` before drawing, so no
//! installed font is needed. The SVG backend writes text as `<text font-family="sans-serif">`
//! elements, so an SVG viewer picks its own font (with DejaVu's metrics for the layout).

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Why a figure could not be written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// The file's extension is neither `.svg` nor `.png`.
    #[error("{}: figures are .svg or .png files", path.display())]
    Format {
        /// The figure's file.
        path: PathBuf,
    },
    /// plotters refused the bundled font.
    #[error("the bundled font DejaVu Sans was rejected")]
    Font,
    /// plotters could not lay out or draw the figure.
    #[error("drawing figure {title:?}: {message}")]
    Draw {
        /// The figure's title.
        title: String,
        /// plotters' error.
        message: String,
    },
    /// The backend could not write the file.
    #[error("writing {}: {message}", path.display())]
    Write {
        /// The figure's file.
        path: PathBuf,
        /// The backend's error.
        message: String,
    },
}

/// One named curve of a [`Figure`].
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// (x, y) points in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Draw a small filled circle at every point, in addition to the line.
    pub markers: bool,
}

/// A 2-D line plot.
pub struct Figure<'a> {
    /// Above the chart.
    pub title: &'a str,
    /// The x axis's label (with its unit).
    pub x_label: &'a str,
    /// The y axis's label (with its unit).
    pub y_label: &'a str,
    /// Logarithmic (base 10) x axis.
    pub log_x: bool,
    /// Logarithmic (base 10) y axis.
    pub log_y: bool,
    /// The curves, each with a legend entry.
    pub series: &'a [Series],
}

/// Line plot size in pixels.
const SIZE: (u32, u32) = (800, 600);

/// The bundled font (see the module documentation).
static DEJAVU_SANS: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Output format of a figure, from its file extension.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Format {
    Svg,
    Png,
}

fn format_of(path: &Path) -> Result<Format, PlotError> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("svg") => Ok(Format::Svg),
        Some(e) if e.eq_ignore_ascii_case("png") => Ok(Format::Png),
        _ => Err(PlotError::Format {
            path: path.to_path_buf(),
        }),
    }
}

/// The error of a backend that could not write `path`.
fn write_err(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Registers the bundled DejaVu Sans as `sans-serif` (once per process).
fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, DEJAVU_SANS).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

/// Writes an SVG line plot (800x600); see [`write_plot`].
pub fn write_svg(path: &Path, fig: &Figure) -> Result<(), PlotError> {
    write_plot(path, fig)
}

/// Writes a line plot (800x600) of all series with a legend, as SVG or PNG by the extension of
/// `path`. Non-finite points and (on log axes) non-positive values are skipped; empty input
/// still gives a valid figure with the axes. Axis ranges: data min/max with 5 % padding (on
/// log axes, padding in log space).
pub fn write_plot(path: &Path, fig: &Figure) -> Result<(), PlotError> {
    let format = format_of(path)?;
    ensure_font()?;
    match format {
        Format::Svg => {
            let root = SVGBackend::new(path, SIZE).into_drawing_area();
            line_plot(&root, fig).map_err(|e| draw_err(fig.title, e))?;
            root.present().map_err(|e| write_err(path, e))
        }
        Format::Png => {
            let root = BitMapBackend::new(path, SIZE).into_drawing_area();
            line_plot(&root, fig).map_err(|e| draw_err(fig.title, e))?;
            root.present().map_err(|e| write_err(path, e))
        }
    }
}

fn line_plot<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> DrawResult<DB> {
    // Points that can be drawn on these axes, per series.
    let kept: Vec<Vec<(f64, f64)>> = fig
        .series
        .iter()
        .map(|s| {
            s.points
                .iter()
                .copied()
                .filter(|&(x, y)| drawable(x, fig.log_x) && drawable(y, fig.log_y))
                .collect()
        })
        .collect();
    let x_range = axis_range(kept.iter().flatten().map(|p| p.0), fig.log_x);
    let y_range = axis_range(kept.iter().flatten().map(|p| p.1), fig.log_y);
    // ticks this close to zero are zero (rounding leaves 1e-17 and the like)
    let snap = |r: &Range<f64>, log: bool| if log { 0.0 } else { 1e-9 * (r.end - r.start) };
    let zero = (snap(&x_range, fig.log_x), snap(&y_range, fig.log_y));
    match (fig.log_x, fig.log_y) {
        (false, false) => draw(root, fig, &kept, x_range, y_range, zero),
        (true, false) => draw(root, fig, &kept, x_range.log_scale(), y_range, zero),
        (false, true) => draw(root, fig, &kept, x_range, y_range.log_scale(), zero),
        (true, true) => draw(
            root,
            fig,
            &kept,
            x_range.log_scale(),
            y_range.log_scale(),
            zero,
        ),
    }
}

/// What plotters reports when it cannot lay out or draw on a backend `DB`.
type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// plotters' error `e` in drawing the figure titled `title`.
fn draw_err<E: std::error::Error + Send + Sync>(
    title: &str,
    e: DrawingAreaErrorKind<E>,
) -> PlotError {
    PlotError::Draw {
        title: title.to_string(),
        message: e.to_string(),
    }
}

/// Draws axes, series and legend; generic over the backend and over linear (`Range<f64>`) and
/// log (`LogRangeExt<f64>`) axis specifications.
fn draw<DB: DrawingBackend, X, Y>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    kept: &[Vec<(f64, f64)>],
    x_spec: X,
    y_spec: Y,
    zero: (f64, f64),
) -> DrawResult<DB>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(root)
        .caption(fig.title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(x_spec, y_spec)?;
    chart
        .configure_mesh()
        .x_desc(fig.x_label)
        .y_desc(fig.y_label)
        .x_label_formatter(&|v| tick_label(snap_zero(*v, zero.0)))
        .y_label_formatter(&|v| tick_label(snap_zero(*v, zero.1)))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;

    for (i, (series, points)) in fig.series.iter().zip(kept).enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let line_style = color.stroke_width(2);
        chart
            .draw_series(LineSeries::new(points.iter().copied(), line_style))?
            .label(series.name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], line_style));
        if series.markers {
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
        }
    }
    if !fig.series.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
    }
    Ok(())
}

/// The colour of a [`Shape`] or legend entry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shade {
    /// A position in a sequence (0 = first, 1 = last), drawn from blue through green to red.
    Sequence(f64),
    /// Dark grey, for what does not change along the sequence.
    Neutral,
}

impl Shade {
    fn color(self) -> RGBAColor {
        match self {
            Shade::Sequence(f) => {
                let f = if f.is_finite() {
                    f.clamp(0.0, 1.0)
                } else {
                    0.0
                };
                HSLColor(2.0 / 3.0 * (1.0 - f), 0.85, 0.42).to_rgba()
            }
            Shade::Neutral => RGBColor(60, 60, 60).to_rgba(),
        }
    }
}

/// A polyline of a [`ShapeFigure`] in data coordinates.
pub struct Shape {
    /// The vertices, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Its colour.
    pub shade: Shade,
    /// Line width in pixels.
    pub width: u32,
}

/// Shapes drawn at equal scale on both axes (meridians), with a legend beside the chart.
pub struct ShapeFigure<'a> {
    /// Above the chart.
    pub title: &'a str,
    /// The x axis's label (with its unit).
    pub x_label: &'a str,
    /// The y axis's label (with its unit).
    pub y_label: &'a str,
    /// The polylines, drawn in order.
    pub shapes: &'a [Shape],
    /// Legend entries (text and colour), in a column to the right of the chart.
    pub legend: &'a [(String, Shade)],
    /// The region that must be visible, (x range, y range); it is widened in one direction
    /// to give both axes the same scale, and everything outside it is clipped.
    pub view: (Range<f64>, Range<f64>),
}

impl<'a> ShapeFigure<'a> {
    /// Meridians in the (r, z) plane, in metres.
    pub fn meridians(
        title: &'a str,
        shapes: &'a [Shape],
        legend: &'a [(String, Shade)],
        view: (Range<f64>, Range<f64>),
    ) -> Self {
        ShapeFigure {
            title,
            x_label: "r (m)",
            y_label: "z (m)",
            shapes,
            legend,
            view,
        }
    }
}

/// Shape plot size in pixels: the chart, then the legend column.
const SHAPE_SIZE: (u32, u32) = (1000, 800);
const LEGEND_WIDTH: u32 = 190;
const MARGIN: u32 = 15;
const X_LABEL_AREA: u32 = 50;
const Y_LABEL_AREA: u32 = 80;

/// Writes a [`ShapeFigure`] as SVG or PNG by the extension of `path`.
pub fn write_shapes(path: &Path, fig: &ShapeFigure) -> Result<(), PlotError> {
    let format = format_of(path)?;
    ensure_font()?;
    match format {
        Format::Svg => {
            let root = SVGBackend::new(path, SHAPE_SIZE).into_drawing_area();
            shape_plot(&root, fig).map_err(|e| draw_err(fig.title, e))?;
            root.present().map_err(|e| write_err(path, e))
        }
        Format::Png => {
            let root = BitMapBackend::new(path, SHAPE_SIZE).into_drawing_area();
            shape_plot(&root, fig).map_err(|e| draw_err(fig.title, e))?;
            root.present().map_err(|e| write_err(path, e))
        }
    }
}

fn shape_plot<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &ShapeFigure,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let body = root.titled(fig.title, ("sans-serif", 24))?;
    let (w, _) = body.dim_in_pixel();
    let (chart_area, legend_area) = body.split_horizontally(w.saturating_sub(LEGEND_WIDTH));
    let (cw, ch) = chart_area.dim_in_pixel();
    let plot_px = (
        cw.saturating_sub(2 * MARGIN + Y_LABEL_AREA).max(1) as f64,
        ch.saturating_sub(2 * MARGIN + X_LABEL_AREA).max(1) as f64,
    );
    let (xr, yr) = equal_aspect(fig.view.clone(), plot_px);
    let mut chart = ChartBuilder::on(&chart_area)
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(xr.clone(), yr.clone())?;
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .x_desc(fig.x_label)
        .y_desc(fig.y_label)
        .x_label_formatter(&|v| tick_label(snap_zero(*v, 1e-9 * (xr.end - xr.start))))
        .y_label_formatter(&|v| tick_label(snap_zero(*v, 1e-9 * (yr.end - yr.start))))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;
    for shape in fig.shapes {
        let style = shape.shade.color().stroke_width(shape.width.max(1));
        for piece in clip_polyline(&shape.points, &xr, &yr) {
            chart.draw_series(LineSeries::new(piece, style))?;
        }
    }
    // legend: a short line and the text per entry, from the top of the legend column
    let row = 22;
    for (k, (text, shade)) in fig.legend.iter().enumerate() {
        let y = MARGIN as i32 + 10 + row * k as i32;
        let style = shade.color().stroke_width(3);
        legend_area.draw(&PathElement::new(vec![(5, y), (30, y)], style))?;
        legend_area.draw(&Text::new(
            text.as_str(),
            (38, y - 8),
            ("sans-serif", 15).into_font().color(&BLACK),
        ))?;
    }
    Ok(())
}

/// Widens one of the ranges about its centre so that both have the same data units per pixel
/// on a plot of `px` = (width, height) pixels. Empty or non-finite ranges become 0..1.
pub fn equal_aspect(view: (Range<f64>, Range<f64>), px: (f64, f64)) -> (Range<f64>, Range<f64>) {
    let fix = |r: Range<f64>| {
        if r.start.is_finite() && r.end.is_finite() && r.end > r.start {
            r
        } else if r.start.is_finite() && r.start == r.end {
            let half = if r.start == 0.0 {
                0.5
            } else {
                0.05 * r.start.abs()
            };
            r.start - half..r.end + half
        } else {
            0.0..1.0
        }
    };
    let (x, y) = (fix(view.0), fix(view.1));
    let scale = ((x.end - x.start) / px.0).max((y.end - y.start) / px.1);
    let widen = |r: Range<f64>, n: f64| {
        let (c, half) = (0.5 * (r.start + r.end), 0.5 * scale * n);
        c - half..c + half
    };
    (widen(x, px.0), widen(y, px.1))
}

/// The parts of a polyline inside the rectangle `x` by `y` (Liang-Barsky clipping of every
/// segment); segments that leave and re-enter start a new part. Non-finite points break the
/// line.
pub fn clip_polyline(
    points: &[(f64, f64)],
    x: &Range<f64>,
    y: &Range<f64>,
) -> Vec<Vec<(f64, f64)>> {
    let mut parts: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let inside = |p: (f64, f64)| p.0 >= x.start && p.0 <= x.end && p.1 >= y.start && p.1 <= y.end;
    if points.len() == 1 && finite(&points[0]) && inside(points[0]) {
        return vec![points.to_vec()];
    }
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        if !finite(&a) || !finite(&b) {
            if current.len() > 1 {
                parts.push(std::mem::take(&mut current));
            }
            current.clear();
            continue;
        }
        match clip_segment(a, b, x, y) {
            Some((p, q)) => {
                if current.last() != Some(&p) {
                    if current.len() > 1 {
                        parts.push(std::mem::take(&mut current));
                    }
                    current.clear();
                    current.push(p);
                }
                current.push(q);
                if q != b {
                    parts.push(std::mem::take(&mut current));
                }
            }
            None => {
                if current.len() > 1 {
                    parts.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() > 1 {
        parts.push(current);
    }
    parts
}

/// Liang-Barsky: the part of segment a-b inside the closed rectangle, if any.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    x: &Range<f64>,
    y: &Range<f64>,
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x.start),
        (dx, x.end - a.0),
        (-dy, a.1 - y.start),
        (dy, y.end - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// Whether a coordinate can be drawn: finite, and positive on a log axis.
fn drawable(v: f64, log: bool) -> bool {
    v.is_finite() && (!log || v > 0.0)
}

/// Data min/max padded by 5 % of the span on each side (in log10 space for log axes).
/// Without data the range is 0..1 (linear) or 1..10 (log); a single value gets a span of
/// 10 % of its magnitude (1 if it is zero) on linear axes and one decade on log axes.
fn axis_range(values: impl Iterator<Item = f64>, log: bool) -> Range<f64> {
    let to_axis = |v: f64| if log { v.log10() } else { v };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.map(to_axis) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    let (lo, hi) = if lo > hi {
        (0.0, 1.0) // no data: 0..1, i.e. 1..10 on log axes
    } else if lo == hi {
        let half = if log || lo == 0.0 {
            0.5
        } else {
            0.05 * lo.abs()
        };
        (lo - half, hi + half)
    } else {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    };
    if log {
        10f64.powf(lo)..10f64.powf(hi)
    } else {
        lo..hi
    }
}

/// `v`, or 0 if it is within `eps` of 0.
fn snap_zero(v: f64, eps: f64) -> f64 {
    if v.abs() <= eps {
        0.0
    } else {
        v
    }
}

/// Tick label: plain decimal for moderate magnitudes, scientific otherwise, without trailing
/// zeros (`0.25`, `1500`, `1e-6`, `2.5e7`).
fn tick_label(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".to_string()
    } else if (1e-3..1e5).contains(&a) {
        // 6 significant digits, trailing zeros removed.
        let decimals = (5 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.3e}");
        let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        format!("{mantissa}e{exp}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A unique temporary directory removed on drop.
    struct TempDir(std::path::PathBuf);

    impl TempDir {
        fn new() -> Self {
            static COUNTER: AtomicUsize = AtomicUsize::new(0);
            let n = COUNTER.fetch_add(1, Ordering::SeqCst);
            let dir = std::env::temp_dir()
                .join(format!("bubblefsi-plot-test-{}-{n}", std::process::id()));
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

    fn two_series() -> Vec<Series> {
        vec![
            Series {
                name: "BEM error".to_string(),
                points: vec![
                    (0.1, 1e-2),
                    (1.0, 1e-4),
                    (10.0, 1e-6),
                    (f64::NAN, 1.0),
                    (5.0, 0.0),
                ],
                markers: true,
            },
            Series {
                name: "reference slope".to_string(),
                points: (1..=20)
                    .map(|i| (i as f64, 1e-2 / (i * i) as f64))
                    .collect(),
                markers: false,
            },
        ]
    }

    fn check_svg(path: &Path, texts: &[&str]) -> String {
        assert!(path.exists());
        let svg = std::fs::read_to_string(path).unwrap();
        assert!(
            svg.trim_start().starts_with("<svg"),
            "{}",
            &svg[..svg.len().min(200)]
        );
        assert!(svg.trim_end().ends_with("</svg>"));
        for t in texts {
            assert!(svg.contains(t), "missing {t:?}");
        }
        svg
    }

    #[test]
    fn writes_log_log_and_linear_svgs() {
        let dir = TempDir::new();
        let series = two_series();

        let path = dir.0.join("loglog.svg");
        let fig = Figure {
            title: "Convergence study",
            x_label: "run time [s]",
            y_label: "error",
            log_x: true,
            log_y: true,
            series: &series,
        };
        write_svg(&path, &fig).unwrap();
        check_svg(
            &path,
            &["Convergence study", "BEM error", "reference slope"],
        );

        let path = dir.0.join("linear.svg");
        let fig = Figure {
            title: "Pressure history",
            log_x: false,
            log_y: false,
            ..fig
        };
        write_svg(&path, &fig).unwrap();
        check_svg(&path, &["Pressure history", "BEM error", "reference slope"]);
    }

    #[test]
    fn empty_figure_is_valid() {
        let dir = TempDir::new();
        for (k, (log_x, log_y)) in [(false, false), (true, true), (true, false)]
            .into_iter()
            .enumerate()
        {
            let path = dir.0.join(format!("empty{k}.svg"));
            let nothing = [Series {
                name: "no data".to_string(),
                points: vec![(f64::NAN, 1.0), (-1.0, -1.0)],
                markers: true,
            }];
            let series: &[Series] = if k == 2 { &nothing } else { &[] };
            let fig = Figure {
                title: "Empty",
                x_label: "x",
                y_label: "y",
                log_x,
                log_y,
                series,
            };
            write_svg(&path, &fig).unwrap();
            check_svg(&path, &["Empty"]);
        }
    }

    #[test]
    fn bundled_font_measures_text() {
        ensure_font().unwrap();
        let (w, h) = FontDesc::new(FontFamily::SansSerif, 20.0, FontStyle::Normal)
            .box_size("MMMMMMMMMM")
            .unwrap();
        assert!((100..=200).contains(&w), "width {w}");
        assert!(h > 0);
        // a proportional font with real outlines' metrics: i is much narrower than M
        let (wi, _) = FontDesc::new(FontFamily::SansSerif, 20.0, FontStyle::Normal)
            .box_size("iiiiiiiiii")
            .unwrap();
        assert!(2 * wi < w, "{wi} vs {w}");
    }

    #[test]
    fn writes_png_with_the_bundled_font() {
        let dir = TempDir::new();
        let series = two_series();
        let path = dir.0.join("linear.png");
        let fig = Figure {
            title: "Pressure history",
            x_label: "t (ms)",
            y_label: "pressure (Pa)",
            log_x: false,
            log_y: true,
            series: &series,
        };
        write_plot(&path, &fig).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"));
        assert!(write_plot(&dir.0.join("x.pdf"), &fig).is_err());
    }

    #[test]
    fn shape_figure_in_both_formats() {
        let dir = TempDir::new();
        let circle: Vec<(f64, f64)> = (0..=40)
            .map(|k| {
                let a = std::f64::consts::PI * k as f64 / 40.0;
                (a.sin(), 2.0 + a.cos())
            })
            .collect();
        let shapes = [
            Shape {
                points: circle.clone(),
                shade: Shade::Sequence(0.0),
                width: 2,
            },
            Shape {
                points: circle.iter().map(|p| (p.0, p.1 - 5.0)).collect(),
                shade: Shade::Neutral,
                width: 1,
            },
        ];
        let legend = [("t = 0 ms".to_string(), Shade::Sequence(0.0))];
        let fig =
            ShapeFigure::meridians("Bubble contours", &shapes, &legend, (-1.0..1.0, -0.5..3.0));
        write_shapes(&dir.0.join("s.svg"), &fig).unwrap();
        check_svg(&dir.0.join("s.svg"), &["Bubble contours", "t = 0 ms"]);
        write_shapes(&dir.0.join("s.png"), &fig).unwrap();
        assert!(std::fs::read(dir.0.join("s.png"))
            .unwrap()
            .starts_with(b"\x89PNG"));
    }

    #[test]
    fn equal_aspect_widens_one_range() {
        let (x, y) = equal_aspect((0.0..1.0, 0.0..4.0), (400.0, 400.0));
        assert!((x.start + 1.5).abs() < 1e-12 && (x.end - 2.5).abs() < 1e-12);
        assert_eq!(y, 0.0..4.0);
        let (x, y) = equal_aspect((0.0..2.0, 0.0..1.0), (100.0, 100.0));
        assert_eq!(x, 0.0..2.0);
        assert!((y.start + 0.5).abs() < 1e-12 && (y.end - 1.5).abs() < 1e-12);
        let (x, _) = equal_aspect((f64::NAN..1.0, 0.0..1.0), (1.0, 1.0));
        assert_eq!(x, 0.0..1.0);
    }

    #[test]
    fn clipping_splits_polylines() {
        let (x, y) = (0.0..1.0, 0.0..1.0);
        // inside, out through the right edge, back in
        let pts = [(0.5, 0.5), (1.5, 0.5), (1.5, 0.8), (0.5, 0.8), (0.5, 0.9)];
        let parts = clip_polyline(&pts, &x, &y);
        assert_eq!(parts.len(), 2, "{parts:?}");
        assert_eq!(parts[0], vec![(0.5, 0.5), (1.0, 0.5)]);
        assert_eq!(parts[1], vec![(1.0, 0.8), (0.5, 0.8), (0.5, 0.9)]);
        // entirely outside, and a NaN that breaks the line
        assert!(clip_polyline(&[(2.0, 2.0), (3.0, 3.0)], &x, &y).is_empty());
        let parts = clip_polyline(
            &[
                (0.1, 0.1),
                (0.2, 0.2),
                (f64::NAN, 0.0),
                (0.3, 0.3),
                (0.4, 0.4),
            ],
            &x,
            &y,
        );
        assert_eq!(parts.len(), 2, "{parts:?}");
        // a segment crossing the whole box
        let parts = clip_polyline(&[(-1.0, 0.5), (2.0, 0.5)], &x, &y);
        assert_eq!(parts, vec![vec![(0.0, 0.5), (1.0, 0.5)]]);
    }

    #[test]
    fn ranges_and_labels() {
        let r = axis_range([0.0, 10.0].into_iter(), false);
        assert!((r.start + 0.5).abs() < 1e-12 && (r.end - 10.5).abs() < 1e-12);
        let r = axis_range([1e-6, 1e-2].into_iter(), true);
        assert!((r.start.log10() + 6.2).abs() < 1e-9 && (r.end.log10() + 1.8).abs() < 1e-9);
        assert_eq!(axis_range(std::iter::empty(), true), 1.0..10.0);
        let r = axis_range([3.0].into_iter(), false);
        assert!(r.start < 3.0 && r.end > 3.0);
        assert_eq!(tick_label(0.25), "0.25");
        assert_eq!(tick_label(1500.0), "1500");
        assert_eq!(tick_label(1e-6), "1e-6");
        assert_eq!(tick_label(-2.5e7), "-2.5e7");
        assert_eq!(tick_label(snap_zero(-1.11e-16, 1e-9)), "0");
        assert_eq!(snap_zero(0.5, 1e-9), 0.5);
    }
}
