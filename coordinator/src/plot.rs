//! Figures (line plots of error against run time, pressure histories, ...) written as SVG with
//! `plotters`.
//!
//! Fonts: the SVG backend writes text as `<text font-family="sans-serif">` elements, so the
//! viewer picks the font. Plotters still measures every label to lay the chart out, and with
//! the `ab_glyph` feature it measures with a font registered by `plotters::style::register_font`
//! (without one, drawing fails with `FontUnavailable`). If no `sans-serif` font is registered,
//! [`write_svg`] registers a tiny built-in *metrics-only* font (every character 0.6 em wide,
//! no outlines; see `metrics_font` below). That is enough for SVG layout. It cannot draw glyphs,
//! so bitmap (PNG) output must register a real font first. A real font registered under
//! `sans-serif` (before or after) replaces it.

use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

use anyhow::{anyhow, Context};
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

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
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    /// Logarithmic (base 10) x axis.
    pub log_x: bool,
    /// Logarithmic (base 10) y axis.
    pub log_y: bool,
    pub series: &'a [Series],
}

/// Figure size in pixels.
const SIZE: (u32, u32) = (800, 600);

/// Writes an SVG line plot (800x600) of all series with a legend. Non-finite points and (on log
/// axes) non-positive values are skipped; empty input still gives a valid SVG with the axes.
/// Axis ranges: data min/max with 5 % padding (on log axes, padding in log space).
pub fn write_svg(path: &Path, fig: &Figure) -> anyhow::Result<()> {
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

    ensure_layout_font()?;
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    match (fig.log_x, fig.log_y) {
        (false, false) => draw(&root, fig, &kept, x_range, y_range),
        (true, false) => draw(&root, fig, &kept, x_range.log_scale(), y_range),
        (false, true) => draw(&root, fig, &kept, x_range, y_range.log_scale()),
        (true, true) => draw(&root, fig, &kept, x_range.log_scale(), y_range.log_scale()),
    }
    .with_context(|| format!("drawing figure {:?}", fig.title))?;
    root.present()
        .map_err(|e| anyhow!("writing {}: {e}", path.display()))?;
    Ok(())
}

/// Draws axes, series and legend; generic over linear (`Range<f64>`) and log
/// (`LogRangeExt<f64>`) axis specifications.
fn draw<X, Y>(
    root: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    fig: &Figure,
    kept: &[Vec<(f64, f64)>],
    x_spec: X,
    y_spec: Y,
) -> anyhow::Result<()>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let err = |e: DrawingAreaErrorKind<std::io::Error>| anyhow!("{e}");
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(root)
        .caption(fig.title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(x_spec, y_spec)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(fig.x_label)
        .y_desc(fig.y_label)
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(err)?;

    for (i, (series, points)) in fig.series.iter().zip(kept).enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let line_style = color.stroke_width(2);
        chart
            .draw_series(LineSeries::new(points.iter().copied(), line_style))
            .map_err(err)?
            .label(series.name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], line_style));
        if series.markers {
            chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(err)?;
        }
    }
    if !fig.series.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

/// Registers [`metrics_font`] as `sans-serif` unless a `sans-serif` font is already registered.
fn ensure_layout_font() -> anyhow::Result<()> {
    static FONT: OnceLock<&'static [u8]> = OnceLock::new();
    let registered = FontDesc::new(FontFamily::SansSerif, 12.0, FontStyle::Normal)
        .box_size("M")
        .is_ok();
    if !registered {
        let bytes = FONT.get_or_init(|| Box::leak(metrics_font().into_boxed_slice()));
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| anyhow!("the built-in layout font was rejected"))?;
    }
    Ok(())
}

/// A minimal TrueType font with only the tables a parser requires (`head`, `hhea`, `maxp`,
/// `hmtx`; see the OpenType spec) and one glyph, `.notdef`, 600 units wide in a 1000-unit em
/// (ascender 800, descender -200). With no `cmap` every character maps to that glyph, so text
/// of n characters measures 0.6 n em: a fair average width for sans-serif labels.
fn metrics_font() -> Vec<u8> {
    let be16 = |v: &mut Vec<u8>, x: u16| v.extend_from_slice(&x.to_be_bytes());
    let be32 = |v: &mut Vec<u8>, x: u32| v.extend_from_slice(&x.to_be_bytes());

    let mut head = Vec::new();
    be32(&mut head, 0x0001_0000); // version 1.0
    be32(&mut head, 0x0001_0000); // fontRevision
    be32(&mut head, 0); // checksumAdjustment (not checked by parsers)
    be32(&mut head, 0x5F0F_3CF5); // magicNumber
    be16(&mut head, 0); // flags
    be16(&mut head, 1000); // unitsPerEm
    head.extend_from_slice(&[0; 16]); // created, modified
    for b in [0u16, (-200i16) as u16, 600, 800] {
        be16(&mut head, b); // xMin, yMin, xMax, yMax
    }
    be16(&mut head, 0); // macStyle
    be16(&mut head, 8); // lowestRecPPEM
    be16(&mut head, 2); // fontDirectionHint
    be16(&mut head, 0); // indexToLocFormat: short
    be16(&mut head, 0); // glyphDataFormat

    let mut hhea = Vec::new();
    be32(&mut hhea, 0x0001_0000); // version 1.0
    be16(&mut hhea, 800); // ascender
    be16(&mut hhea, (-200i16) as u16); // descender
    be16(&mut hhea, 0); // lineGap
    be16(&mut hhea, 600); // advanceWidthMax
    hhea.extend_from_slice(&[0; 6]); // minLeftSideBearing, minRightSideBearing, xMaxExtent
    be16(&mut hhea, 1); // caretSlopeRise
    hhea.extend_from_slice(&[0; 4 + 8 + 2]); // caretSlopeRun, caretOffset, reserved, format
    be16(&mut hhea, 1); // numberOfHMetrics

    let mut maxp = Vec::new();
    be32(&mut maxp, 0x0000_5000); // version 0.5
    be16(&mut maxp, 1); // numGlyphs

    let mut hmtx = Vec::new();
    be16(&mut hmtx, 600); // advanceWidth of glyph 0
    be16(&mut hmtx, 0); // leftSideBearing

    // Offset table and table records (sorted by tag), then the 4-byte aligned tables.
    let tables: [(&[u8; 4], Vec<u8>); 4] = [
        (b"head", head),
        (b"hhea", hhea),
        (b"hmtx", hmtx),
        (b"maxp", maxp),
    ];
    let mut font = Vec::new();
    be32(&mut font, 0x0001_0000); // sfntVersion: TrueType
    be16(&mut font, tables.len() as u16); // numTables
    be16(&mut font, 64); // searchRange = 16 * 2^floor(log2 4)
    be16(&mut font, 2); // entrySelector = log2 4
    be16(&mut font, 0); // rangeShift = 16 * 4 - searchRange
    let mut offset = 12 + 16 * tables.len();
    let mut body = Vec::new();
    for (tag, data) in &tables {
        let mut padded = data.clone();
        padded.resize(data.len().div_ceil(4) * 4, 0);
        let checksum = padded
            .chunks(4)
            .map(|w| u32::from_be_bytes([w[0], w[1], w[2], w[3]]))
            .fold(0u32, u32::wrapping_add);
        font.extend_from_slice(*tag);
        be32(&mut font, checksum);
        be32(&mut font, offset as u32);
        be32(&mut font, data.len() as u32);
        offset += padded.len();
        body.extend_from_slice(&padded);
    }
    font.extend_from_slice(&body);
    font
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
    fn layout_font_measures_text() {
        ensure_layout_font().unwrap();
        let (w, h) = FontDesc::new(FontFamily::SansSerif, 20.0, FontStyle::Normal)
            .box_size("MMMMMMMMMM")
            .unwrap();
        // 10 characters of 0.6 em at 20 px.
        assert!((100..=140).contains(&w), "width {w}");
        assert!(h > 0);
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
    }
}
