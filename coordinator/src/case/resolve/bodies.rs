//! `[[body]]`: each body's shape (sphere, disk, or a meridian given point by point), where it
//! stands, and its motion (fixed, prescribed, or moved by a structure: `structures`).

use super::structures::{self, PlateLayout};
use super::Frame;
use crate::case::{
    invalid, on_axis, positive, BodyInput, BodyShape, CaseError, MotionKind, Scales,
    StructureModel, StructureSpec,
};
use fluid_bem::bem::Wall;
use fluid_bem::mesh::point_segment_distance;
use fluid_bem::scene::{
    plate_face_radii, Body, BodyGeometry, BodyMotion, Fixed, PrescribedTranslation,
};

/// The scene's bodies, their names (same order) and the structures that move some of them
/// (in body order).
pub(super) struct ResolvedBodies {
    pub bodies: Vec<Body>,
    pub names: Vec<String>,
    pub structures: Vec<StructureSpec>,
}

/// What a body's structure needs of its shape, SI.
pub(super) enum ShapeLayout {
    /// A sphere of radius `radius_m`, m, on `segments` meridian segments.
    Sphere { radius_m: f64, segments: usize },
    /// A disk `thickness_m` thick, m, its bottom face at `z_bottom_m`, m; with the plate of an
    /// FE structure, that plate's flexible centre.
    Disk {
        thickness_m: f64,
        z_bottom_m: f64,
        plate: Option<PlateLayout>,
    },
    /// A meridian given point by point.
    Meridian,
}

/// Validates the bodies, in order, in `frame`.
pub(super) fn bodies(inputs: &[BodyInput], frame: &Frame) -> Result<ResolvedBodies, CaseError> {
    let mut resolved = ResolvedBodies {
        bodies: Vec::new(),
        names: Vec::new(),
        structures: Vec::new(),
    };
    for (i, bi) in inputs.iter().enumerate() {
        let key = |k: &str| format!("body[{i}].{k}");
        if resolved.names.contains(&bi.name) || bi.name.trim().is_empty() || bi.name == "bubble" {
            return Err(invalid(
                &key("name"),
                format!("\"{}\" is empty, reserved or used twice", bi.name),
            ));
        }
        let (geometry, shape) = geometry(bi, &key, frame.scales.length_m)?;
        placement(bi, &geometry, &key, frame)?;
        let motion: Box<dyn BodyMotion> = match bi.motion {
            MotionKind::Fixed => {
                if bi.prescribed.is_some() {
                    return Err(invalid(
                        &key("prescribed"),
                        "only allowed with motion = \"prescribed\"",
                    ));
                }
                Box::new(Fixed)
            }
            MotionKind::Prescribed => Box::new(prescribed(bi, &key, frame.scales)?),
            MotionKind::Structure => {
                let spec = structures::structure(i, bi, &key, &geometry, &shape, frame)?;
                resolved.structures.push(spec);
                Box::new(structures::at_rest(geometry.len()))
            }
        };
        if bi.structure.is_some() && bi.motion != MotionKind::Structure {
            return Err(invalid(
                &key("structure"),
                "only allowed with motion = \"structure\"",
            ));
        }
        disjoint(i, bi, &geometry, &resolved)?;
        resolved.names.push(bi.name.clone());
        resolved.bodies.push(Body {
            name: bi.name.clone(),
            geometry: geometry.into(),
            motion,
        });
    }
    Ok(resolved)
}

/// The body's meridian, nondimensional (`length_m` the length scale, m), and what its
/// structure needs of its shape.
fn geometry(
    bi: &BodyInput,
    key: &dyn Fn(&str) -> String,
    length_m: f64,
) -> Result<(BodyGeometry, ShapeLayout), CaseError> {
    // `segments_or_default` has the segments of a sphere or a disk, a meridian has its points
    match (bi.shape, bi.segments_or_default()) {
        (BodyShape::Sphere, Some(segments)) => sphere(bi, key, segments, length_m),
        (BodyShape::Disk, Some(segments)) => disk(bi, key, segments, length_m),
        _ => Ok((meridian(bi, key, length_m)?, ShapeLayout::Meridian)),
    }
}

/// A sphere body on `n` meridian segments.
fn sphere(
    bi: &BodyInput,
    key: &dyn Fn(&str) -> String,
    n: usize,
    length: f64,
) -> Result<(BodyGeometry, ShapeLayout), CaseError> {
    let (zc, a) = centre_and_radius(bi, key)?;
    if n < 8 {
        return Err(invalid(&key("segments"), "must be at least 8"));
    }
    Ok((
        BodyGeometry::sphere(zc / length, a / length, n),
        ShapeLayout::Sphere {
            radius_m: a,
            segments: n,
        },
    ))
}

/// A disk body with `n` segments on each face; with an FE structure, its plate's flexible
/// centre has uniform segments and the rest of the face grows from them to the rim.
fn disk(
    bi: &BodyInput,
    key: &dyn Fn(&str) -> String,
    n: usize,
    length: f64,
) -> Result<(BodyGeometry, ShapeLayout), CaseError> {
    let (zc, a) = centre_and_radius(bi, key)?;
    let h = positive(
        &key("thickness_m"),
        bi.thickness_m
            .ok_or_else(|| invalid(&key("thickness_m"), "missing"))?,
    )?;
    let ne = bi.edge_segments.unwrap_or(2);
    let axis_spacing = match bi.axis_spacing_m {
        Some(v) => Some(positive(&key("axis_spacing_m"), v)? / length),
        None => None,
    };
    if n < 4 {
        return Err(invalid(
            &key("segments"),
            "a disk needs at least 4 face segments and 1 edge segment",
        ));
    }
    if ne < 1 {
        return Err(invalid(
            &key("edge_segments"),
            "a disk needs at least 4 face segments and 1 edge segment",
        ));
    }
    let plate = match (bi.motion, &bi.structure) {
        (MotionKind::Structure, Some(st)) if st.kind == StructureModel::Fe => Some(
            structures::plate_layout(st, &|k| key(&format!("structure.{k}")), a, n)?,
        ),
        _ => None,
    };
    let geometry = match plate {
        Some(layout) => {
            if axis_spacing.is_some() {
                return Err(invalid(
                    &key("axis_spacing_m"),
                    "not used by a disk with a plate: its flexible centre has uniform segments (structure.flexible_segments)",
                ));
            }
            let radii = plate_face_radii(
                layout.flexible_radius_m / length,
                layout.flexible_segments,
                a / length,
                n - layout.flexible_segments,
            );
            BodyGeometry::disk_with_radii((zc - 0.5 * h) / length, h / length, &radii, ne)
        }
        None => BodyGeometry::disk(
            (zc - 0.5 * h) / length,
            a / length,
            h / length,
            n,
            ne,
            axis_spacing,
        ),
    };
    Ok((
        geometry,
        ShapeLayout::Disk {
            thickness_m: h,
            z_bottom_m: zc - 0.5 * h,
            plate,
        },
    ))
}

/// A meridian body: its points, m, from the top axis point to the bottom one, and its corners.
fn meridian(
    bi: &BodyInput,
    key: &dyn Fn(&str) -> String,
    length: f64,
) -> Result<BodyGeometry, CaseError> {
    let pts = bi
        .points_m
        .as_ref()
        .ok_or_else(|| invalid(&key("points_m"), "missing"))?;
    if pts.len() < 3 {
        return Err(invalid(&key("points_m"), "needs at least 3 points"));
    }
    if pts[0][0] != 0.0 || pts[pts.len() - 1][0] != 0.0 {
        return Err(invalid(
            &key("points_m"),
            "the first and last points must lie on the axis (r = 0)",
        ));
    }
    if pts
        .iter()
        .any(|p| !(p[0] >= 0.0 && p[0].is_finite() && p[1].is_finite()))
    {
        return Err(invalid(
            &key("points_m"),
            "points must be finite with r >= 0",
        ));
    }
    if pts.windows(2).any(|w| w[0] == w[1]) {
        return Err(invalid(&key("points_m"), "two consecutive points coincide"));
    }
    let corners = bi.corners.clone().unwrap_or_default();
    if corners.iter().any(|&c| c == 0 || c >= pts.len() - 1) {
        return Err(invalid(
            &key("corners"),
            "corner indices must be interior points",
        ));
    }
    Ok(BodyGeometry {
        r: pts.iter().map(|p| p[0] / length).collect(),
        z: pts.iter().map(|p| p[1] / length).collect(),
        corners,
    })
}

/// The body's meridian runs the right way, stays above the wall and clear of the bubble.
fn placement(
    bi: &BodyInput,
    geometry: &BodyGeometry,
    key: &dyn Fn(&str) -> String,
    frame: &Frame,
) -> Result<(), CaseError> {
    if geometry.polygon_volume() <= 0.0 {
        return Err(invalid(&key("points_m"), "the meridian must run from the top axis point down to the bottom one (it encloses a negative volume)"));
    }
    if frame.wall == Wall::PlaneZ0 && geometry.z.iter().any(|&z| z < 0.0) {
        return Err(invalid(
            &key("center_m"),
            "the body reaches below the wall z = 0",
        ));
    }
    // the bubble must start clear of the body
    let length = frame.scales.length_m;
    let r0_m = frame.bubble.radius_m;
    let (zb, rb) = (frame.bubble.centre_z_m / length, r0_m / length);
    let dmin = (0..geometry.len() - 1)
        .map(|j| {
            point_segment_distance(
                (0.0, zb),
                (geometry.r[j], geometry.z[j]),
                (geometry.r[j + 1], geometry.z[j + 1]),
            )
        })
        .fold(f64::MAX, f64::min);
    if point_in_outline((0.0, zb), geometry) {
        return Err(invalid(&key("name"), format!("the bubble lies inside body \"{}\" (its centre z = {} m, bubble.center_m, is enclosed by the body's outline)", bi.name, frame.bubble.centre_z_m)));
    }
    if dmin <= rb {
        return Err(invalid(&key("name"), format!("the bubble overlaps body \"{}\" (clearance {:.4} m from the bubble centre, radius {r0_m} m)", bi.name, dmin * length)));
    }
    Ok(())
}

/// Body `i` (`geometry`) neither crosses, touches nor contains nor lies inside any body
/// before it: their closed r-z outlines (each meridian closed along the axis) are disjoint.
fn disjoint(
    i: usize,
    bi: &BodyInput,
    geometry: &BodyGeometry,
    before: &ResolvedBodies,
) -> Result<(), CaseError> {
    for (other, name) in before.bodies.iter().zip(&before.names) {
        let g = other.geometry.meridian();
        let how = if outlines_cross(geometry, g) {
            "crosses or touches"
        } else if point_in_outline((geometry.r[0], geometry.z[0]), g) {
            "lies inside"
        } else if point_in_outline((g.r[0], g.z[0]), geometry) {
            "contains"
        } else {
            continue;
        };
        return Err(invalid(
            &format!("body[{i}].name"),
            format!(
                "body \"{}\" {how} body \"{name}\": bodies must be disjoint (their meridians, closed along the axis, may neither intersect nor nest)",
                bi.name
            ),
        ));
    }
    Ok(())
}

/// The closed outline's edges: the meridian's segments and the axis from the last point back
/// to the first.
fn outline_edges(g: &BodyGeometry) -> impl Iterator<Item = ((f64, f64), (f64, f64))> + '_ {
    let n = g.len();
    (0..n).map(move |k| {
        let l = (k + 1) % n;
        ((g.r[k], g.z[k]), (g.r[l], g.z[l]))
    })
}

/// Whether `a`'s meridian meets `b`'s (touching included); the axis, where both outlines
/// close, is no boundary: outlines that share only an axis stretch are nested, not crossed.
fn outlines_cross(a: &BodyGeometry, b: &BodyGeometry) -> bool {
    let bbox = |g: &BodyGeometry| {
        let fold = |v: &[f64]| {
            v.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                    (lo.min(x), hi.max(x))
                })
        };
        (fold(&g.r), fold(&g.z))
    };
    let ((ar, az), (br, bz)) = (bbox(a), bbox(b));
    if ar.1 < br.0 || br.1 < ar.0 || az.1 < bz.0 || bz.1 < az.0 {
        return false;
    }
    meridian_edges(a)
        .any(|(p1, p2)| meridian_edges(b).any(|(q1, q2)| segments_meet(p1, p2, q1, q2)))
}

/// Whether the segments p1-p2 and q1-q2 share a point (crossing, touching or overlapping).
fn segments_meet(p1: (f64, f64), p2: (f64, f64), q1: (f64, f64), q2: (f64, f64)) -> bool {
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let on = |a: (f64, f64), b: (f64, f64), p: (f64, f64)| {
        p.0 >= a.0.min(b.0) && p.0 <= a.0.max(b.0) && p.1 >= a.1.min(b.1) && p.1 <= a.1.max(b.1)
    };
    let (d1, d2) = (cross(q1, q2, p1), cross(q1, q2, p2));
    let (d3, d4) = (cross(p1, p2, q1), cross(p1, p2, q2));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on(q1, q2, p1))
        || (d2 == 0.0 && on(q1, q2, p2))
        || (d3 == 0.0 && on(p1, p2, q1))
        || (d4 == 0.0 && on(p1, p2, q2))
}

/// The meridian's segments (the outline without its closing axis stretch).
fn meridian_edges(g: &BodyGeometry) -> impl Iterator<Item = ((f64, f64), (f64, f64))> + '_ {
    outline_edges(g).take(g.len() - 1)
}

/// Whether `p` lies inside the body's closed outline (even-odd rule, a ray towards +r).
fn point_in_outline(p: (f64, f64), g: &BodyGeometry) -> bool {
    let mut inside = false;
    for (a, b) in outline_edges(g) {
        if (a.1 > p.1) != (b.1 > p.1) {
            let r = a.0 + (p.1 - a.1) * (b.0 - a.0) / (b.1 - a.1);
            if p.0 < r {
                inside = !inside;
            }
        }
    }
    inside
}

/// `[body.prescribed]`: a translation along the axis at velocities given at times, piecewise
/// linear in between, nondimensional in `scales`.
fn prescribed(
    bi: &BodyInput,
    key: &dyn Fn(&str) -> String,
    scales: Scales,
) -> Result<PrescribedTranslation, CaseError> {
    let p = bi.prescribed.as_ref().ok_or_else(|| {
        invalid(
            &key("prescribed"),
            "motion = \"prescribed\" needs a [body.prescribed] table",
        )
    })?;
    if p.times_s.is_empty() || p.times_s.len() != p.velocities_m_s.len() {
        return Err(invalid(
            &key("prescribed"),
            "times_s and velocities_m_s must be non-empty and of equal length",
        ));
    }
    if p.times_s.windows(2).any(|w| w[1].is_nan() || w[1] <= w[0]) || p.times_s[0] < 0.0 {
        return Err(invalid(
            &key("prescribed.times_s"),
            "must be non-negative and strictly increasing",
        ));
    }
    if p.velocities_m_s.iter().any(|v| !v.is_finite()) {
        return Err(invalid(&key("prescribed.velocities_m_s"), "must be finite"));
    }
    Ok(PrescribedTranslation {
        times: p.times_s.iter().map(|t| t / scales.time_s).collect(),
        velocities: p
            .velocities_m_s
            .iter()
            .map(|v| v / scales.velocity_m_s())
            .collect(),
    })
}

/// The axial centre and the radius of a sphere or disk body (both required), m.
fn centre_and_radius(
    bi: &BodyInput,
    key: &dyn Fn(&str) -> String,
) -> Result<(f64, f64), CaseError> {
    let centre = bi
        .center_m
        .as_deref()
        .ok_or_else(|| invalid(&key("center_m"), "missing"))?;
    let zc = on_axis(&key("center_m"), centre)?;
    let radius = bi
        .radius_m
        .ok_or_else(|| invalid(&key("radius_m"), "missing"))?;
    Ok((zc, positive(&key("radius_m"), radius)?))
}
