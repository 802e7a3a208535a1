//! The contour figure: bubble meridians at evenly spaced instants with the bodies (`contours.csv`).

use super::{FigureError, PlotOptions, CONTOUR_FRAMES, MS};
use crate::plot::{write_shapes, Shade, Shape, ShapeFigure};
use std::path::Path;

/// The meridians of one output step of `contours.csv`.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Frame {
    step: usize,
    t_s: f64,
    /// (surface name, (r, z) per node in node order), in file order; "bubble" first.
    surfaces: Vec<(String, Vec<(f64, f64)>)>,
}

/// Parses `contours.csv` (`step,t_s,surface,node,r_m,z_m`); malformed lines are skipped.
pub(super) fn parse_contours(text: &str) -> Vec<Frame> {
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
pub(super) fn sig(v: f64, digits: usize) -> String {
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
pub(super) fn write_contour_figure(
    path: &Path,
    frames: &[Frame],
    opts: &PlotOptions,
) -> Result<(), FigureError> {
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
    write_shapes(path, &fig).map_err(|source| FigureError::Plot {
        path: path.to_path_buf(),
        source,
    })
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

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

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
}
