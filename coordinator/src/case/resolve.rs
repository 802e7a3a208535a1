//! `resolve`: a parsed case validated and turned into a [`Resolved`] one.

use super::*;
use fluid_bem::bem::{QuadratureOptions, Wall};
use fluid_bem::coupling::{Acceleration, CouplingOptions, InterfaceState, Scheme, WindowMotion};
use fluid_bem::mesh::point_segment_distance;
use fluid_bem::rayleigh_plesset::max_radius_from_energy;
use fluid_bem::scene::{
    plate_face_radii, Body, BodyGeometry, BodyMotion, BubbleSpec, Fixed, Numerics,
    PrescribedTranslation, Probe, ProbeLocation,
};
use fluid_bem::similitude;

/// Parses and resolves.
pub fn resolve_str(text: &str) -> Result<Resolved, CaseError> {
    resolve(parse(text)?)
}

/// Validates a parsed case and builds the nondimensional scene.
pub fn resolve(case: CaseFile) -> Result<Resolved, CaseError> {
    // `geometry` has one value so far (GeometryKind): serde refuses any other
    if case.name.trim().is_empty() || case.name.contains(['/', '\\']) {
        return Err(invalid(
            "name",
            "must be a non-empty name without path separators",
        ));
    }
    let l = &case.liquid;
    let rho = positive("liquid.density_kg_m3", l.density_kg_m3)?;
    let p0 = positive("liquid.ambient_pressure_pa", l.ambient_pressure_pa)?;
    let pv = non_negative("liquid.vapour_pressure_pa", l.vapour_pressure_pa)?;
    if pv >= p0 {
        return Err(invalid(
            "liquid.vapour_pressure_pa",
            "must be below the ambient pressure",
        ));
    }
    let g = non_negative("liquid.gravity_m_s2", l.gravity_m_s2)?;
    let sigma = non_negative("liquid.surface_tension_n_m", l.surface_tension_n_m)?;
    let b = &case.bubble;
    let zc_m = on_axis("bubble.center_m", &b.center_m)?;
    let k = b.polytropic_index;
    if !(k.is_finite() && (1.0..=5.0 / 3.0).contains(&k)) {
        return Err(invalid(
            "bubble.polytropic_index",
            format!("must lie between 1 and 5/3 (got {k})"),
        ));
    }
    let (r0_m, pg_pa, charge) = match &b.charge {
        Some(c) => {
            if b.initial_radius_m.is_some() || b.initial_gas_pressure_pa.is_some() {
                return Err(invalid("bubble.charge", "give either [bubble.charge] or initial_radius_m and initial_gas_pressure_pa, not both"));
            }
            let ex = similitude::explosive_by_name(&c.explosive).ok_or_else(|| {
                invalid(
                    "bubble.charge.explosive",
                    format!("unknown explosive \"{}\" (known: TNT, CH-6)", c.explosive),
                )
            })?;
            let w = positive("bubble.charge.mass_kg", c.mass_kg)?;
            let depth = positive("bubble.charge.depth_m", c.depth_m)?;
            let head_pressure =
                rho * if g > 0.0 { g } else { 9.81 } * (depth + similitude::ATMOSPHERIC_HEAD_M);
            if ((head_pressure - p0) / p0).abs() > 0.02 {
                return Err(invalid(
                    "liquid.ambient_pressure_pa",
                    format!("{p0} Pa disagrees with the charge depth: rho g (depth + {} m) = {head_pressure:.0} Pa", similitude::ATMOSPHERIC_HEAD_M),
                ));
            }
            let (rmax, period) = similitude::free_field(&ex, w, depth);
            let t_ref = rmax * (rho / (p0 - pv)).sqrt();
            let (r0, eps) = similitude::calibrate(period / t_ref, k)
                .ok_or_else(|| invalid("bubble.charge", format!("no initial state with polytropic index {k} reproduces the similitude period")))?;
            let res = ChargeResolution {
                explosive: ex.name.into(),
                similitude_max_radius_m: rmax,
                similitude_period_s: period,
                initial_radius_m: r0 * rmax,
                initial_gas_pressure_pa: eps * (p0 - pv),
                source: ex.source.into(),
            };
            (r0 * rmax, eps * (p0 - pv), Some(res))
        }
        None => {
            let r0 = b.initial_radius_m.ok_or_else(|| {
                invalid(
                    "bubble.initial_radius_m",
                    "missing (or give a [bubble.charge])",
                )
            })?;
            let pg = b.initial_gas_pressure_pa.ok_or_else(|| {
                invalid(
                    "bubble.initial_gas_pressure_pa",
                    "missing (or give a [bubble.charge])",
                )
            })?;
            (
                positive("bubble.initial_radius_m", r0)?,
                non_negative("bubble.initial_gas_pressure_pa", pg)?,
                None,
            )
        }
    };
    // R_max in an infinite liquid from the energy balance; a cavity that cannot grow starts at
    // its maximum.
    let length = max_radius_from_energy(r0_m, pg_pa, p0 - pv, sigma, k).unwrap_or(r0_m);
    let scales = Scales {
        length_m: length,
        pressure_pa: p0,
        time_s: length * (rho / p0).sqrt(),
        density_kg_m3: rho,
    };
    let end = positive("time.end_s", case.time.end_s)? / scales.time_s;

    let wall = match &case.wall {
        None => Wall::None,
        Some(WallInput {
            kind: WallKind::RigidPlane,
        }) => Wall::PlaneZ0,
    };
    if wall == Wall::PlaneZ0 && zc_m - r0_m < -1e-12 * length {
        return Err(invalid("bubble.center_m", format!("the bubble (radius {r0_m} m) overlaps the wall z = 0: its centre is at z = {zc_m} m")));
    }
    let n_in = &case.numerics;
    if n_in.bubble_segments < 8 || n_in.bubble_segments > 400 {
        return Err(invalid(
            "numerics.bubble_segments",
            "must lie between 8 and 400",
        ));
    }
    positive("numerics.tolerance", n_in.tolerance)?;
    positive("numerics.dphi_max", n_in.dphi_max)?;
    positive("numerics.dt_max", n_in.dt_max)?;
    positive("numerics.near_ratio", n_in.near_ratio)?;
    positive("numerics.jet_gap", n_in.jet_gap)?;
    if !(2..=32).contains(&n_in.quadrature_points) {
        return Err(invalid(
            "numerics.quadrature_points",
            "must lie between 2 and 32",
        ));
    }
    if !(2..=24).contains(&n_in.singular_quadrature_points) {
        return Err(invalid(
            "numerics.singular_quadrature_points",
            "must lie between 2 and 24",
        ));
    }
    if n_in.redistribute_ratio.is_nan() || n_in.redistribute_ratio <= 1.0 {
        return Err(invalid(
            "numerics.redistribute_ratio",
            "must be greater than 1",
        ));
    }
    let numerics = Numerics {
        quadrature: QuadratureOptions {
            regular_points: n_in.quadrature_points,
            singular_points: n_in.singular_quadrature_points,
            near_ratio: n_in.near_ratio,
            ..Default::default()
        },
        tolerance: n_in.tolerance,
        dphi_max: n_in.dphi_max,
        dt_max: n_in.dt_max,
        dt_initial: 1e-6,
        redistribute_ratio: n_in.redistribute_ratio,
        curvature_refinement: non_negative(
            "numerics.curvature_refinement",
            n_in.curvature_refinement,
        )?,
        max_node_density: match n_in.max_node_density {
            None => f64::INFINITY,
            Some(v) if v >= 1.0 => v,
            Some(_) => {
                return Err(invalid(
                    "numerics.max_node_density",
                    "must be at least 1 (the density of equal arc length)",
                ))
            }
        },
        smoothing_interval: n_in.smoothing_interval,
        jet_gap: n_in.jet_gap,
        max_steps: n_in.max_steps,
    };

    let mut bodies = Vec::new();
    let mut names: Vec<String> = Vec::new();
    let mut structures = Vec::new();
    for (i, bi) in case.bodies.iter().enumerate() {
        let key = |k: &str| format!("body[{i}].{k}");
        if names.contains(&bi.name) || bi.name.trim().is_empty() || bi.name == "bubble" {
            return Err(invalid(
                &key("name"),
                format!("\"{}\" is empty, reserved or used twice", bi.name),
            ));
        }
        // a disk's plate: its flexible radius (m) and segments, validated once
        let mut plate_layout_m: Option<(f64, usize)> = None;
        let geometry = match bi.shape {
            BodyShape::Sphere => {
                let (zc, a) = centre_and_radius(bi, &key)?;
                let n = bi.segments_or_default().unwrap_or(SPHERE_SEGMENTS);
                if n < 8 {
                    return Err(invalid(&key("segments"), "must be at least 8"));
                }
                BodyGeometry::sphere(zc / length, a / length, n)
            }
            BodyShape::Disk => {
                let (zc, a) = centre_and_radius(bi, &key)?;
                let h = positive(
                    &key("thickness_m"),
                    bi.thickness_m
                        .ok_or_else(|| invalid(&key("thickness_m"), "missing"))?,
                )?;
                let n = bi.segments_or_default().unwrap_or(DISK_SEGMENTS);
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
                plate_layout_m = match (bi.motion, &bi.structure) {
                    (MotionKind::Structure, Some(st)) if st.kind == StructureModel::Fe => {
                        Some(plate_layout(st, &|k| key(&format!("structure.{k}")), a, n)?)
                    }
                    _ => None,
                };
                match plate_layout_m {
                    Some((flexible_m, n_flexible)) => {
                        if axis_spacing.is_some() {
                            return Err(invalid(
                                &key("axis_spacing_m"),
                                "not used by a disk with a plate: its flexible centre has uniform segments (structure.flexible_segments)",
                            ));
                        }
                        let radii = plate_face_radii(
                            flexible_m / length,
                            n_flexible,
                            a / length,
                            n - n_flexible,
                        );
                        BodyGeometry::disk_with_radii(
                            (zc - 0.5 * h) / length,
                            h / length,
                            &radii,
                            ne,
                        )
                    }
                    None => BodyGeometry::disk(
                        (zc - 0.5 * h) / length,
                        a / length,
                        h / length,
                        n,
                        ne,
                        axis_spacing,
                    ),
                }
            }
            BodyShape::Meridian => {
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
                BodyGeometry {
                    r: pts.iter().map(|p| p[0] / length).collect(),
                    z: pts.iter().map(|p| p[1] / length).collect(),
                    corners,
                }
            }
        };
        if geometry.polygon_volume() <= 0.0 {
            return Err(invalid(&key("points_m"), "the meridian must run from the top axis point down to the bottom one (it encloses a negative volume)"));
        }
        if wall == Wall::PlaneZ0 && geometry.z.iter().any(|&z| z < 0.0) {
            return Err(invalid(
                &key("center_m"),
                "the body reaches below the wall z = 0",
            ));
        }
        // the bubble must start clear of the body
        let (zb, rb) = (zc_m / length, r0_m / length);
        let dmin = (0..geometry.len() - 1)
            .map(|j| {
                point_segment_distance(
                    (0.0, zb),
                    (geometry.r[j], geometry.z[j]),
                    (geometry.r[j + 1], geometry.z[j + 1]),
                )
            })
            .fold(f64::MAX, f64::min);
        if dmin <= rb || point_in_meridian((0.0, zb), &geometry) {
            return Err(invalid(&key("name"), format!("the bubble overlaps body \"{}\" (clearance {:.4} m from the bubble centre, radius {r0_m} m)", bi.name, dmin * length)));
        }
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
            MotionKind::Prescribed => {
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
                if p.times_s.windows(2).any(|w| w[1].is_nan() || w[1] <= w[0]) || p.times_s[0] < 0.0
                {
                    return Err(invalid(
                        &key("prescribed.times_s"),
                        "must be non-negative and strictly increasing",
                    ));
                }
                if p.velocities_m_s.iter().any(|v| !v.is_finite()) {
                    return Err(invalid(&key("prescribed.velocities_m_s"), "must be finite"));
                }
                Box::new(PrescribedTranslation {
                    times: p.times_s.iter().map(|t| t / scales.time_s).collect(),
                    velocities: p
                        .velocities_m_s
                        .iter()
                        .map(|v| v / scales.velocity_m_s())
                        .collect(),
                })
            }
            MotionKind::Structure => {
                let st = bi.structure.as_ref().ok_or_else(|| {
                    invalid(
                        &key("structure"),
                        "motion = \"structure\" needs a [body.structure] table",
                    )
                })?;
                let centre_z_m = match bi.center_m.as_deref() {
                    Some(c) => on_axis(&key("center_m"), c)?,
                    None => 0.5 * (geometry.z[0] + geometry.z[geometry.len() - 1]) * length,
                };
                let kind = match st.kind {
                    StructureModel::Rigid => {
                        if let Some(k) = fe_only_keys(st).first() {
                            return Err(invalid(
                                &key(&format!("structure.{k}")),
                                "only used with kind = \"fe\"",
                            ));
                        }
                        let m = st
                            .mass_kg
                            .ok_or_else(|| invalid(&key("structure.mass_kg"), "missing"))?;
                        StructureKind::Rigid {
                            mass_kg: positive(&key("structure.mass_kg"), m)?,
                        }
                    }
                    StructureModel::Fe if bi.shape == BodyShape::Disk => {
                        let (zc_disk, _) = centre_and_radius(bi, &key)?;
                        let h = bi.thickness_m.unwrap_or(0.0);
                        StructureKind::FePlate(fe_plate(
                            st,
                            &|k| key(&format!("structure.{k}")),
                            plate_layout_m.expect("a disk with kind = \"fe\" has its plate layout"),
                            h,
                            zc_disk - 0.5 * h,
                            &|z| p0 + rho * g * (zc_m - z),
                        )?)
                    }
                    StructureModel::Fe => {
                        if bi.shape != BodyShape::Sphere {
                            return Err(invalid(
                                &key("structure.kind"),
                                format!(
                                    "kind = \"fe\" is available for shape = \"sphere\" or \"disk\" bodies only (got shape = \"{}\")",
                                    bi.shape.as_str()
                                ),
                            ));
                        }
                        let (_, radius_m) = centre_and_radius(bi, &key)?;
                        // the liquid's ambient pressure at the centre, as the fluid defines
                        // hydrostatics (P_o at the initial bubble centre)
                        let ambient_at_centre = p0 + rho * g * (zc_m - centre_z_m);
                        StructureKind::FeSphere(fe_sphere(
                            st,
                            &|k| key(&format!("structure.{k}")),
                            radius_m,
                            bi.segments_or_default().unwrap_or(SPHERE_SEGMENTS),
                            ambient_at_centre,
                        )?)
                    }
                };
                let body_nodes: Vec<usize> = match &kind {
                    StructureKind::FePlate(plate) => plate_body_nodes(&geometry, plate),
                    _ => (0..geometry.len()).collect(),
                };
                let neutrally_buoyant = st.neutrally_buoyant.unwrap_or(false);
                let structure_gravity_m_s2 = if neutrally_buoyant {
                    // the buoyancy of the facets the structure is loaded on: the displaced
                    // volume of the body's meridian as its nodes have it
                    let displaced_m3 = geometry.polygon_volume() * length.powi(3);
                    let mass_kg = match &kind {
                        StructureKind::Rigid { mass_kg } => *mass_kg,
                        StructureKind::FeSphere(fe) => match fe.shell {
                            ShellMass::TotalKg(m) => m,
                            // the mesh's outer facets are the body's, its inner ones the same
                            // polar angles at the inner radius
                            ShellMass::DensityKgM3(d) => {
                                let inner = 1.0 - fe.thickness_m / fe.radius_m;
                                d * displaced_m3 * (1.0 - inner.powi(3))
                            }
                        },
                        StructureKind::FePlate(_) => {
                            let why =
                                "a plate's weight is carried by its supports (it takes no gravity)";
                            return Err(invalid(&key("structure.neutrally_buoyant"), why));
                        }
                    };
                    g * rho * displaced_m3 / mass_kg
                } else {
                    g
                };
                structures.push(StructureSpec {
                    body: i,
                    name: bi.name.clone(),
                    kind,
                    nodes_m: body_nodes
                        .iter()
                        .map(|&j| [geometry.r[j] * length, geometry.z[j] * length])
                        .collect(),
                    body_nodes,
                    body_node_count: geometry.len(),
                    centre_z_m,
                    gravity_m_s2: structure_gravity_m_s2,
                    neutrally_buoyant,
                });
                let n = geometry.len();
                let rest = InterfaceState {
                    displacement: vec![0.0; 2 * n],
                    velocity: vec![0.0; 2 * n],
                    acceleration: None,
                };
                Box::new(WindowMotion {
                    t0: 0.0,
                    t1: 1.0,
                    start: rest.clone(),
                    end: rest,
                })
            }
        };
        if bi.structure.is_some() && bi.motion != MotionKind::Structure {
            return Err(invalid(
                &key("structure"),
                "only allowed with motion = \"structure\"",
            ));
        }
        names.push(bi.name.clone());
        bodies.push(Body {
            name: bi.name.clone(),
            geometry,
            motion,
        });
    }
    let mut probes = Vec::new();
    for (i, p) in case.probes.iter().enumerate() {
        let key = format!("probe[{i}]");
        let (r, z) = meridian_point(&format!("{key}.at_m"), &p.at_m)?;
        let (r, z) = (r / length, z / length);
        let location = match &p.body {
            Some(name) => {
                let bi = names.iter().position(|n| n == name).ok_or_else(|| {
                    invalid(&format!("{key}.body"), format!("no body named \"{name}\""))
                })?;
                let g = &bodies[bi].geometry;
                let node = (0..g.len())
                    .min_by(|&a, &b| {
                        let da = (g.r[a] - r).hypot(g.z[a] - z);
                        let db = (g.r[b] - r).hypot(g.z[b] - z);
                        da.total_cmp(&db)
                    })
                    .expect("bodies have nodes");
                ProbeLocation::BodyNode { body: bi, node }
            }
            None => {
                if wall == Wall::PlaneZ0 && z < 0.0 {
                    return Err(invalid(&format!("{key}.at_m"), "lies below the wall"));
                }
                ProbeLocation::Liquid { r, z }
            }
        };
        if p.name.is_empty()
            || !p
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(invalid(
                &format!("{key}.name"),
                "use letters, digits, '-' and '_' only (it names a CSV column)",
            ));
        }
        probes.push(Probe {
            name: p.name.clone(),
            location,
        });
    }
    let scene = Scene {
        bubble: BubbleSpec {
            initial_radius: r0_m / length,
            center_z: zc_m / length,
            strength: pg_pa / p0,
            polytropic_index: k,
            vapour_pressure: pv / p0,
            surface_tension: sigma / (p0 * length),
            segments: n_in.bubble_segments,
            initial_potential: 0.0,
        },
        gravity: rho * g * length / p0,
        wall,
        bodies,
        probes,
        numerics,
        end_time: end,
    };
    let coupling = coupling_options(&case.coupling, length)?;
    let step_timeout_s = positive("coupling.step_timeout_s", case.coupling.step_timeout_s)?;
    Ok(Resolved {
        case,
        scene,
        scales,
        charge,
        body_names: names,
        structures,
        coupling,
        step_timeout_s,
    })
}

/// The keys of `[body.structure]` that only a finite-element structure uses (those present).
fn fe_only_keys(st: &StructureInput) -> Vec<&'static str> {
    [
        ("thickness_m", st.thickness_m.is_some()),
        ("youngs_modulus_pa", st.youngs_modulus_pa.is_some()),
        ("poisson_ratio", st.poisson_ratio.is_some()),
        ("density_kg_m3", st.density_kg_m3.is_some()),
        ("internal_pressure_pa", st.internal_pressure_pa.is_some()),
        ("thickness_elements", st.thickness_elements.is_some()),
        ("formulation", st.formulation.is_some()),
        ("scheme", st.scheme.is_some()),
        ("rayleigh_alpha_per_s", st.rayleigh_alpha_per_s.is_some()),
        ("rayleigh_beta_s", st.rayleigh_beta_s.is_some()),
        ("flexible_radius_m", st.flexible_radius_m.is_some()),
        ("flexible_segments", st.flexible_segments.is_some()),
        ("mass_per_area_kg_m2", st.mass_per_area_kg_m2.is_some()),
        ("wetted_faces", st.wetted_faces.is_some()),
    ]
    .into_iter()
    .filter_map(|(k, present)| present.then_some(k))
    .collect()
}

/// The material, element and integrator keys of `[body.structure] kind = "fe"` (sphere or
/// plate).
struct FeCommon {
    youngs_modulus_pa: f64,
    poisson_ratio: f64,
    thickness_elements: usize,
    formulation: String,
    scheme: FeScheme,
    rayleigh_alpha_per_s: f64,
    rayleigh_beta_s: f64,
}

fn fe_common(st: &StructureInput, key: &dyn Fn(&str) -> String) -> Result<FeCommon, CaseError> {
    let required = |k: &str, v: Option<f64>| v.ok_or_else(|| invalid(&key(k), "missing"));
    let youngs_modulus_pa = positive(
        &key("youngs_modulus_pa"),
        required("youngs_modulus_pa", st.youngs_modulus_pa)?,
    )?;
    let nu = required("poisson_ratio", st.poisson_ratio)?;
    if !(nu > -1.0 && nu < 0.5) {
        return Err(invalid(
            &key("poisson_ratio"),
            format!("must lie in (-1, 0.5) (got {nu})"),
        ));
    }
    let thickness_elements = st.thickness_elements.unwrap_or(1);
    if !(1..=64).contains(&thickness_elements) {
        return Err(invalid(
            &key("thickness_elements"),
            format!("must lie between 1 and 64 (got {thickness_elements})"),
        ));
    }
    let formulation = st.formulation.unwrap_or_default().as_str().to_string();
    let scheme = match &st.scheme {
        None => FeScheme::AverageAcceleration,
        Some(toml::Value::String(s)) if s == "average-acceleration" => {
            FeScheme::AverageAcceleration
        }
        Some(toml::Value::Table(t)) if t.len() == 1 => {
            let (name, v) = t.iter().next().expect("one entry");
            let x = match v {
                toml::Value::Float(x) => *x,
                toml::Value::Integer(i) => *i as f64,
                _ => f64::NAN,
            };
            match name.as_str() {
                "hht_alpha" if (-1.0 / 3.0..=0.0).contains(&x) => FeScheme::Hht { alpha: x },
                "hht_alpha" => {
                    return Err(invalid(
                        &key("scheme.hht_alpha"),
                        format!("must lie in [-1/3, 0] (got {v})"),
                    ))
                }
                "generalized_alpha_rho_inf" if (0.0..=1.0).contains(&x) => {
                    FeScheme::GeneralizedAlpha { rho_inf: x }
                }
                "generalized_alpha_rho_inf" => {
                    return Err(invalid(
                        &key("scheme.generalized_alpha_rho_inf"),
                        format!("must lie in [0, 1] (got {v})"),
                    ))
                }
                other => {
                    return Err(invalid(
                        &key("scheme"),
                        format!("unknown key \"{other}\" (hht_alpha, generalized_alpha_rho_inf)"),
                    ))
                }
            }
        }
        Some(other) => {
            return Err(invalid(
                &key("scheme"),
                format!("expected \"average-acceleration\", {{ hht_alpha = A }} or {{ generalized_alpha_rho_inf = R }} (got {other})"),
            ))
        }
    };
    Ok(FeCommon {
        youngs_modulus_pa,
        poisson_ratio: nu,
        thickness_elements,
        formulation,
        scheme,
        rayleigh_alpha_per_s: non_negative(
            &key("rayleigh_alpha_per_s"),
            st.rayleigh_alpha_per_s.unwrap_or(0.0),
        )?,
        rayleigh_beta_s: non_negative(&key("rayleigh_beta_s"), st.rayleigh_beta_s.unwrap_or(0.0))?,
    })
}

/// Which of two alternative keys was given, with its value.
enum OneOf {
    First(f64),
    Second(f64),
}

/// Exactly one of two alternative positive keys (`b.2` says what the second one is).
fn one_positive_of(
    key: &dyn Fn(&str) -> String,
    a: (&str, Option<f64>),
    b: (&str, Option<f64>, &str),
) -> Result<OneOf, CaseError> {
    match (a.1, b.1) {
        (Some(x), None) => Ok(OneOf::First(positive(&key(a.0), x)?)),
        (None, Some(y)) => Ok(OneOf::Second(positive(&key(b.0), y)?)),
        (Some(_), Some(_)) => Err(invalid(
            &key(b.0),
            format!("give either {} or {} ({}), not both", a.0, b.0, b.2),
        )),
        (None, None) => Err(invalid(
            &key(a.0),
            format!("missing (or give {}, {})", b.0, b.2),
        )),
    }
}

/// The plate keys of `[body.structure]` (those present).
fn plate_only_keys(st: &StructureInput) -> Vec<&'static str> {
    [
        ("flexible_radius_m", st.flexible_radius_m.is_some()),
        ("flexible_segments", st.flexible_segments.is_some()),
        ("mass_per_area_kg_m2", st.mass_per_area_kg_m2.is_some()),
        ("wetted_faces", st.wetted_faces.is_some()),
    ]
    .into_iter()
    .filter_map(|(k, present)| present.then_some(k))
    .collect()
}

/// Validates `[body.structure] kind = "fe"` of a sphere of radius `radius_m` with `segments`
/// meridian segments (`key` names a key of the table).
fn fe_sphere(
    st: &StructureInput,
    key: &dyn Fn(&str) -> String,
    radius_m: f64,
    segments: usize,
    ambient_at_centre_pa: f64,
) -> Result<FeSphere, CaseError> {
    if let Some(k) = plate_only_keys(st).first() {
        return Err(invalid(
            &key(k),
            "only used by a disk's plate (shape = \"disk\")",
        ));
    }
    let thickness_m = positive(
        &key("thickness_m"),
        st.thickness_m
            .ok_or_else(|| invalid(&key("thickness_m"), "missing"))?,
    )?;
    if thickness_m >= 0.5 * radius_m {
        return Err(invalid(
            &key("thickness_m"),
            format!("must be below half the sphere's radius {radius_m} m (got {thickness_m} m)"),
        ));
    }
    let common = fe_common(st, key)?;
    let shell = match one_positive_of(
        key,
        ("density_kg_m3", st.density_kg_m3),
        ("mass_kg", st.mass_kg, "the shell's total mass"),
    )? {
        OneOf::First(d) => ShellMass::DensityKgM3(d),
        OneOf::Second(m) => ShellMass::TotalKg(m),
    };
    let internal_pressure_pa = match st.internal_pressure_pa {
        Some(p) => non_negative(&key("internal_pressure_pa"), p)?,
        None => ambient_at_centre_pa,
    };
    Ok(FeSphere {
        radius_m,
        thickness_m,
        youngs_modulus_pa: common.youngs_modulus_pa,
        poisson_ratio: common.poisson_ratio,
        shell,
        internal_pressure_pa,
        circumferential_elements: segments,
        thickness_elements: common.thickness_elements,
        formulation: common.formulation,
        scheme: common.scheme,
        rayleigh_alpha_per_s: common.rayleigh_alpha_per_s,
        rayleigh_beta_s: common.rayleigh_beta_s,
    })
}

/// The flexible centre of an FE disk: its radius and uniform face segments (m, count), from
/// the disk's radius `radius_m` and `segments` face segments.
fn plate_layout(
    st: &StructureInput,
    key: &dyn Fn(&str) -> String,
    radius_m: f64,
    segments: usize,
) -> Result<(f64, usize), CaseError> {
    let flexible = match st.flexible_radius_m {
        Some(r) => positive(&key("flexible_radius_m"), r)?,
        None => radius_m,
    };
    if flexible > radius_m * (1.0 + 1e-12) {
        return Err(invalid(
            &key("flexible_radius_m"),
            format!("{flexible} m exceeds the disk's radius {radius_m} m"),
        ));
    }
    let whole = flexible >= radius_m * (1.0 - 1e-12);
    let n_flexible = match st.flexible_segments {
        Some(n) => n,
        None if whole => segments,
        None => {
            return Err(invalid(
                &key("flexible_segments"),
                "missing: give the face segments across the flexible centre (the rest of the disk's segments go to the rigid part)",
            ))
        }
    };
    if n_flexible < 2 {
        return Err(invalid(
            &key("flexible_segments"),
            format!("must be at least 2 (got {n_flexible})"),
        ));
    }
    if whole && n_flexible != segments {
        return Err(invalid(
            &key("flexible_segments"),
            format!("the whole disk is flexible, so it must equal the disk's segments ({segments}; got {n_flexible})"),
        ));
    }
    if !whole && n_flexible >= segments {
        return Err(invalid(
            &key("flexible_segments"),
            format!("must be below the disk's segments ({segments}; got {n_flexible}), which also cover the rigid part out to {radius_m} m"),
        ));
    }
    Ok((if whole { radius_m } else { flexible }, n_flexible))
}

/// Validates `[body.structure] kind = "fe"` of a disk (its plate's [`plate_layout`], the
/// disk's thickness `thickness_m` and bottom face at `z_bottom_m`).
fn fe_plate(
    st: &StructureInput,
    key: &dyn Fn(&str) -> String,
    (flexible_radius_m, radial_elements): (f64, usize),
    thickness_m: f64,
    z_bottom_m: f64,
    ambient_at: &dyn Fn(f64) -> f64,
) -> Result<FePlate, CaseError> {
    if st.mass_kg.is_some() {
        return Err(invalid(
            &key("mass_kg"),
            "give a plate's density_kg_m3 or mass_per_area_kg_m2",
        ));
    }
    let common = fe_common(st, key)?;
    let wetted_faces = st.wetted_faces.unwrap_or_default();
    // a plate wetted on one face may be thinner than the disk: it lies against that face, the
    // rest of the disk a rigid backing with a dry cavity behind the plate
    let disk_thickness_m = thickness_m;
    let thickness_m = match st.thickness_m {
        None => disk_thickness_m,
        Some(t) => {
            let t = positive(&key("thickness_m"), t)?;
            let same = (t - disk_thickness_m).abs() <= 1e-9 * disk_thickness_m;
            if wetted_faces == WettedFaces::Both && !same {
                return Err(invalid(
                    &key("thickness_m"),
                    format!("with both faces wetted the plate is the disk's whole thickness ({disk_thickness_m} m; got {t} m)"),
                ));
            }
            if t > disk_thickness_m * (1.0 + 1e-9) {
                return Err(invalid(
                    &key("thickness_m"),
                    format!("exceeds the disk's thickness {disk_thickness_m} m (got {t} m)"),
                ));
            }
            if same {
                disk_thickness_m
            } else {
                t
            }
        }
    };
    let z_bottom_m = match wetted_faces {
        WettedFaces::Top => z_bottom_m + disk_thickness_m - thickness_m,
        _ => z_bottom_m,
    };
    let density_kg_m3 = match one_positive_of(
        key,
        ("density_kg_m3", st.density_kg_m3),
        (
            "mass_per_area_kg_m2",
            st.mass_per_area_kg_m2,
            "the plate's mass per unit area",
        ),
    )? {
        OneOf::First(d) => d,
        OneOf::Second(m) => m / thickness_m,
    };
    let dry_z = match wetted_faces {
        WettedFaces::Both => {
            if st.internal_pressure_pa.is_some() {
                return Err(invalid(
                    &key("internal_pressure_pa"),
                    "both faces are wetted (wetted_faces = \"both\"): there is no dry face to load",
                ));
            }
            z_bottom_m
        }
        WettedFaces::Bottom => z_bottom_m + thickness_m,
        WettedFaces::Top => z_bottom_m,
    };
    let dry_face_pressure_pa = match st.internal_pressure_pa {
        Some(p) => non_negative(&key("internal_pressure_pa"), p)?,
        None => ambient_at(dry_z),
    };
    Ok(FePlate {
        flexible_radius_m,
        radial_elements,
        thickness_m,
        z_bottom_m,
        youngs_modulus_pa: common.youngs_modulus_pa,
        poisson_ratio: common.poisson_ratio,
        density_kg_m3,
        wetted_faces,
        dry_face_pressure_pa,
        thickness_elements: common.thickness_elements,
        formulation: common.formulation,
        scheme: common.scheme,
        rayleigh_alpha_per_s: common.rayleigh_alpha_per_s,
        rayleigh_beta_s: common.rayleigh_beta_s,
    })
}

/// The body nodes a plate's structure moves, in the body's order: the face nodes out to the
/// flexible radius (`n_face` nodes per face: `radial_elements + 1`) of the wetted faces.
fn plate_body_nodes(geometry: &BodyGeometry, plate: &FePlate) -> Vec<usize> {
    let n = plate.radial_elements + 1;
    let len = geometry.len();
    let top = 0..n;
    let bottom = len - n..len;
    match plate.wetted_faces {
        WettedFaces::Both => top.chain(bottom).collect(),
        WettedFaces::Top => top.collect(),
        WettedFaces::Bottom => bottom.collect(),
    }
}

/// The axial centre and the radius of a sphere or disk body (both required).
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

fn coupling_options(c: &CouplingInput, length_m: f64) -> Result<CouplingOptions, CaseError> {
    let omega = positive("coupling.relaxation", c.relaxation)?;
    if omega > 1.0 {
        return Err(invalid("coupling.relaxation", "must lie in (0, 1]"));
    }
    let scheme = match c.scheme {
        CouplingSchemeKind::Explicit => Scheme::Explicit,
        CouplingSchemeKind::Implicit => Scheme::Implicit(match c.acceleration {
            AccelerationKind::IqnIls => Acceleration::IqnIls {
                initial_omega: omega,
                reuse: c.reuse,
            },
            AccelerationKind::Aitken => Acceleration::Aitken {
                initial_omega: omega,
            },
            AccelerationKind::Constant => Acceleration::Constant { omega },
        }),
    };
    if c.max_iterations == 0 {
        return Err(invalid("coupling.max_iterations", "must be at least 1"));
    }
    Ok(CouplingOptions {
        scheme,
        relative_tolerance: positive("coupling.relative_tolerance", c.relative_tolerance)?,
        absolute_tolerance: non_negative("coupling.absolute_tolerance", c.absolute_tolerance)?,
        max_iterations: c.max_iterations,
        non_convergence_retries: c.non_convergence_retries,
        added_mass: c.added_mass,
        structure_tolerance: match c.structure_tolerance_m {
            Some(v) => positive("coupling.structure_tolerance_m", v)? / length_m,
            None => CouplingOptions::default().structure_tolerance,
        },
    })
}

/// Whether an axis point lies inside the body (between its top and bottom axis points).
fn point_in_meridian(p: (f64, f64), g: &BodyGeometry) -> bool {
    let (top, bottom) = (g.z[0], g.z[g.len() - 1]);
    p.1 < top && p.1 > bottom
}
