//! `[body.structure]`: the structure that moves a body (`motion = "structure"`), a rigid body
//! or finite elements (a hollow elastic sphere, or the plate in a disk), as the
//! [`StructureSpec`] its structure file is written from, SI.

use super::bodies::ShapeLayout;
use super::Frame;
use crate::case::{
    invalid, non_negative, on_axis, positive, BodyInput, CaseError, FeFormulation, FePlate,
    FeScheme, FeSchemeInput, FeSphere, ShellMass, StructureInput, StructureKind, StructureModel,
    StructureSpec, WettedFaces,
};
use fluid_bem::coupling::{InterfaceState, WindowMotion};
use fluid_bem::scene::BodyGeometry;

/// The structure of body `body` (`bi`, its meridian `geometry`, nondimensional, and what
/// its structure needs of its `shape`); `key` names a key of the body's table.
pub(super) fn structure(
    body: usize,
    bi: &BodyInput,
    key: &dyn Fn(&str) -> String,
    geometry: &BodyGeometry,
    shape: &ShapeLayout,
    frame: &Frame,
) -> Result<StructureSpec, CaseError> {
    let length = frame.scales.length_m;
    let st = bi.structure.as_ref().ok_or_else(|| {
        invalid(
            &key("structure"),
            "motion = \"structure\" needs a [body.structure] table",
        )
    })?;
    let st_key = |k: &str| key(&format!("structure.{k}"));
    let centre_z_m = match bi.center_m.as_deref() {
        Some(c) => on_axis(&key("center_m"), c)?,
        None => 0.5 * (geometry.z[0] + geometry.z[geometry.len() - 1]) * length,
    };
    let kind = match (st.kind, shape) {
        (StructureModel::Rigid, _) => {
            if let Some(k) = fe_only_keys(st).first() {
                return Err(invalid(&st_key(k), "only used with kind = \"fe\""));
            }
            let m = st
                .mass_kg
                .ok_or_else(|| invalid(&st_key("mass_kg"), "missing"))?;
            StructureKind::Rigid {
                mass_kg: positive(&st_key("mass_kg"), m)?,
            }
        }
        (
            StructureModel::Fe,
            ShapeLayout::Disk {
                thickness_m,
                z_bottom_m,
                plate,
            },
        ) => StructureKind::FePlate(fe_plate(
            st,
            &st_key,
            plate.expect("a disk with kind = \"fe\" has its plate layout"),
            *thickness_m,
            *z_bottom_m,
            &|z| frame.ambient_pressure_at(z),
        )?),
        (StructureModel::Fe, ShapeLayout::Sphere { radius_m, segments }) => {
            StructureKind::FeSphere(fe_sphere(
                st,
                &st_key,
                *radius_m,
                *segments,
                frame.ambient_pressure_at(centre_z_m),
            )?)
        }
        (StructureModel::Fe, ShapeLayout::Meridian) => {
            return Err(invalid(
                &st_key("kind"),
                format!(
                    "kind = \"fe\" is available for shape = \"sphere\" or \"disk\" bodies only (got shape = \"{}\")",
                    bi.shape.as_str()
                ),
            ));
        }
    };
    let body_nodes: Vec<usize> = match &kind {
        StructureKind::FePlate(plate) => plate_body_nodes(geometry, plate),
        _ => (0..geometry.len()).collect(),
    };
    let neutrally_buoyant = st.neutrally_buoyant.unwrap_or(false);
    let gravity_m_s2 = if neutrally_buoyant {
        neutral_gravity(&kind, geometry, &st_key, frame)?
    } else {
        frame.liquid.gravity_m_s2
    };
    Ok(StructureSpec {
        body,
        name: bi.name.clone(),
        kind,
        nodes_m: body_nodes
            .iter()
            .map(|&j| [geometry.r[j] * length, geometry.z[j] * length])
            .collect(),
        body_nodes,
        body_node_count: geometry.len(),
        centre_z_m,
        gravity_m_s2,
        neutrally_buoyant,
    })
}

/// Gravity on a neutrally buoyant structure's mass, m/s^2: the liquid's, times the mass of
/// the liquid it displaces over its own, so that its weight equals its buoyancy.
fn neutral_gravity(
    kind: &StructureKind,
    geometry: &BodyGeometry,
    st_key: &dyn Fn(&str) -> String,
    frame: &Frame,
) -> Result<f64, CaseError> {
    // the buoyancy of the facets the structure is loaded on: the displaced volume of the
    // body's meridian as its nodes have it
    let displaced_m3 = geometry.polygon_volume() * frame.scales.length_m.powi(3);
    let mass_kg = match kind {
        StructureKind::Rigid { mass_kg } => *mass_kg,
        StructureKind::FeSphere(fe) => match fe.shell {
            ShellMass::TotalKg(m) => m,
            // the mesh's outer facets are the body's, its inner ones the same polar angles at
            // the inner radius
            ShellMass::DensityKgM3(d) => {
                let inner = 1.0 - fe.thickness_m / fe.radius_m;
                d * displaced_m3 * (1.0 - inner.powi(3))
            }
        },
        StructureKind::FePlate(_) => {
            let why = "a plate's weight is carried by its supports (it takes no gravity)";
            return Err(invalid(&st_key("neutrally_buoyant"), why));
        }
    };
    let l = frame.liquid;
    Ok(l.gravity_m_s2 * l.density_kg_m3 * displaced_m3 / mass_kg)
}

/// A structure-driven body's motion before the first coupling window: at rest over its
/// `node_count` nodes.
pub(super) fn at_rest(node_count: usize) -> WindowMotion {
    let rest = InterfaceState {
        displacement: vec![0.0; 2 * node_count],
        velocity: vec![0.0; 2 * node_count],
        acceleration: None,
    };
    WindowMotion {
        t0: 0.0,
        t1: 1.0,
        start: rest.clone(),
        end: rest,
    }
}

/// The flexible centre of an FE disk's plate.
#[derive(Clone, Copy)]
pub(super) struct PlateLayout {
    /// Its radius, m (the disk's when the whole disk is flexible).
    pub flexible_radius_m: f64,
    /// Its uniform face segments (the plate's radial elements).
    pub flexible_segments: usize,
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
    ]
    .into_iter()
    .filter_map(|(k, present)| present.then_some(k))
    .chain(plate_only_keys(st))
    .collect()
}

/// The material, element and integrator keys of `[body.structure] kind = "fe"` (sphere or
/// plate).
struct FeCommon {
    youngs_modulus_pa: f64,
    poisson_ratio: f64,
    thickness_elements: usize,
    formulation: FeFormulation,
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
    let formulation = st.formulation.unwrap_or_default();
    let scheme = match st.scheme.unwrap_or_default() {
        FeSchemeInput::AverageAcceleration => FeScheme::AverageAcceleration,
        FeSchemeInput::HhtAlpha(alpha) if (-1.0 / 3.0..=0.0).contains(&alpha) => {
            FeScheme::Hht { alpha }
        }
        FeSchemeInput::HhtAlpha(alpha) => {
            return Err(invalid(
                &key("scheme.hht_alpha"),
                format!("must lie in [-1/3, 0] (got {alpha})"),
            ))
        }
        FeSchemeInput::GeneralizedAlphaRhoInf(rho_inf) if (0.0..=1.0).contains(&rho_inf) => {
            FeScheme::GeneralizedAlpha { rho_inf }
        }
        FeSchemeInput::GeneralizedAlphaRhoInf(rho_inf) => {
            return Err(invalid(
                &key("scheme.generalized_alpha_rho_inf"),
                format!("must lie in [0, 1] (got {rho_inf})"),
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

/// The flexible centre of an FE disk's plate, from the disk's radius `radius_m`, m, and its
/// `segments` face segments.
pub(super) fn plate_layout(
    st: &StructureInput,
    key: &dyn Fn(&str) -> String,
    radius_m: f64,
    segments: usize,
) -> Result<PlateLayout, CaseError> {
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
    Ok(PlateLayout {
        flexible_radius_m: if whole { radius_m } else { flexible },
        flexible_segments: n_flexible,
    })
}

/// Validates `[body.structure] kind = "fe"` of a disk (its plate's [`plate_layout`], the
/// disk's thickness `thickness_m` and bottom face at `z_bottom_m`).
fn fe_plate(
    st: &StructureInput,
    key: &dyn Fn(&str) -> String,
    layout: PlateLayout,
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
        flexible_radius_m: layout.flexible_radius_m,
        radial_elements: layout.flexible_segments,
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
