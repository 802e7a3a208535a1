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
        resolved.names.push(bi.name.clone());
        resolved.bodies.push(Body {
            name: bi.name.clone(),
            geometry,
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
    if n < 4 || ne < 1 {
        return Err(invalid(
            &key("segments"),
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
    if dmin <= rb || point_in_meridian((0.0, zb), geometry) {
        return Err(invalid(&key("name"), format!("the bubble overlaps body \"{}\" (clearance {:.4} m from the bubble centre, radius {r0_m} m)", bi.name, dmin * length)));
    }
    Ok(())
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

/// Whether an axis point lies inside the body (between its top and bottom axis points).
fn point_in_meridian(p: (f64, f64), g: &BodyGeometry) -> bool {
    let (top, bottom) = (g.z[0], g.z[g.len() - 1]);
    p.1 < top && p.1 > bottom
}
