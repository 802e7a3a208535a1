//! The case schema's tests: parsing, validation errors naming their keys, resolved values.

use super::*;
use approx::assert_relative_eq;

const MINIMAL: &str = r#"
name = "rayleigh-free-field"
geometry = "axisymmetric"
[liquid]
density_kg_m3 = 1000.0
ambient_pressure_pa = 1.0e5
vapour_pressure_pa = 0.0
gravity_m_s2 = 0.0
surface_tension_n_m = 0.0
[bubble]
center_m = [0.0, 0.0, 0.0]
initial_radius_m = 0.1485
initial_gas_pressure_pa = 1.0e7
polytropic_index = 1.25
[time]
end_s = 0.02
"#;

#[test]
fn minimal_case_resolves_with_the_energy_balance_scale() {
    let r = resolve_str(MINIMAL).unwrap();
    // R0 = 0.1485 m, eps = 100, k = 1.25 gives R_max = 1.000 m (docs/REFERENCES.md s. 1)
    assert!(
        (r.scales.length_m - 1.0).abs() < 2e-4,
        "{}",
        r.scales.length_m
    );
    assert!((r.scales.time_s - 0.1).abs() < 1e-4);
    assert!((r.scene.bubble.strength - 100.0).abs() < 1e-12);
}

#[test]
fn unknown_key_and_syntax_errors_name_line_and_column() {
    let bad = MINIMAL.replace(
        "vapour_pressure_pa = 0.0",
        "vapour_pressure_pa = 0.0\nviscosity = 1.0",
    );
    match parse(&bad) {
        Err(CaseError::Syntax { line, message, .. }) => {
            assert_eq!(line, 8);
            assert!(message.contains("viscosity"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    match parse("name = \n") {
        Err(CaseError::Syntax { line: 1, .. }) => {}
        other => panic!("{other:?}"),
    }
}

/// Every enumerated key (serde enums): an unknown value is an error at its line and column
/// that names the allowed values.
#[test]
fn unknown_enumerated_values_name_the_line_and_the_allowed_values() {
    let sphere_fe = |key: &str, value: &str| {
        FE_SPHERE.replace(
            "mass_kg = 82251.0",
            &format!("mass_kg = 82251.0\n{key} = {value}"),
        )
    };
    let with_wall = format!("{MINIMAL}\n[wall]\nkind = \"rigid-plane\"\n");
    let with_coupling = |key: &str| format!("{FE_SPHERE}\n[coupling]\n{key} = \"newton\"\n");
    let cases: Vec<(String, &str, &[&str])> = vec![
        (
            MINIMAL.replace("\"axisymmetric\"", "\"3d-panels\""),
            "3d-panels",
            &["axisymmetric"],
        ),
        (
            with_wall.replace("\"rigid-plane\"", "\"elastic\""),
            "elastic",
            &["rigid-plane"],
        ),
        (
            FE_SPHERE.replace("shape = \"sphere\"", "shape = \"cube\""),
            "cube",
            &["sphere", "disk", "meridian"],
        ),
        (
            FE_SPHERE.replace("motion = \"structure\"", "motion = \"drifting\""),
            "drifting",
            &["fixed", "prescribed", "structure"],
        ),
        (
            FE_SPHERE.replace("kind = \"fe\"", "kind = \"shell\""),
            "shell",
            &["rigid", "fe"],
        ),
        (
            sphere_fe("formulation", "\"q4\""),
            "q4",
            &["incompatible-modes", "b-bar", "plain"],
        ),
        (
            sphere_fe("scheme", "\"central\""),
            "central",
            &[
                "average-acceleration",
                "hht_alpha",
                "generalized_alpha_rho_inf",
            ],
        ),
        (
            sphere_fe("scheme", "{ newmark_beta = 0.25 }"),
            "newmark_beta",
            &[
                "average-acceleration",
                "hht_alpha",
                "generalized_alpha_rho_inf",
            ],
        ),
        (
            sphere_fe("wetted_faces", "\"left\""),
            "left",
            &["both", "bottom", "top"],
        ),
        (with_coupling("scheme"), "newton", &["implicit", "explicit"]),
        (
            with_coupling("acceleration"),
            "newton",
            &["iqn-ils", "aitken", "constant"],
        ),
    ];
    for (text, value, allowed) in cases {
        match parse(&text) {
            Err(CaseError::Syntax { line, message, .. }) => {
                let key_line = text.lines().nth(line - 1).unwrap_or("");
                assert!(
                    key_line.contains(value),
                    "line {line} is {key_line:?}: {message}"
                );
                assert!(
                    message.contains(&format!("unknown variant `{value}`")),
                    "{message}"
                );
                for a in allowed {
                    assert!(message.contains(&format!("`{a}`")), "{a}: {message}");
                }
            }
            other => panic!("{value}: {other:?}"),
        }
    }
}

#[test]
fn invalid_values_name_the_key() {
    let bad = MINIMAL.replace("initial_radius_m = 0.1485", "initial_radius_m = -0.1");
    let e = resolve_str(&bad).unwrap_err().to_string();
    assert!(e.starts_with("bubble.initial_radius_m"), "{e}");
    let capped = |v: &str| format!("{MINIMAL}\n[numerics]\nmax_node_density = {v}\n");
    let e = resolve_str(&capped("0.5")).unwrap_err().to_string();
    assert!(e.starts_with("numerics.max_node_density"), "{e}");
    let r = resolve_str(&capped("6.0")).unwrap();
    assert_eq!(r.scene.numerics.max_node_density, 6.0);
    assert!(resolve_str(MINIMAL)
        .unwrap()
        .scene
        .numerics
        .max_node_density
        .is_infinite());
    let wall = format!("{MINIMAL}\n[wall]\nkind = \"rigid-plane\"\n");
    let e = resolve_str(&wall).unwrap_err().to_string();
    assert!(e.contains("overlaps the wall"), "{e}");
}

/// The flexible sphere of cases/sphere-1.5-flexible.toml, in a minimal scene.
const FE_SPHERE: &str = r#"
name = "fe"
geometry = "axisymmetric"
[liquid]
density_kg_m3 = 1000.0
ambient_pressure_pa = 923016.0
vapour_pressure_pa = 0.0
gravity_m_s2 = 9.81
surface_tension_n_m = 0.0
[bubble]
center_m = [0.0, 0.0, 2.439647]
initial_radius_m = 0.177
initial_gas_pressure_pa = 6.83e6
polytropic_index = 1.25
[[body]]
name = "sphere"
shape = "sphere"
center_m = [0.0, 0.0, 0.0]
radius_m = 1.774289
segments = 64
motion = "structure"
[body.structure]
kind = "fe"
thickness_m = 0.033268
youngs_modulus_pa = 9.5070648e9
poisson_ratio = 0.3
mass_kg = 82251.0
[time]
end_s = 0.0365
"#;

#[test]
fn a_probe_hydrostatic_pressure_is_that_of_the_liquid_at_rest_where_it_stands() {
    // the sphere's top is 0.665358 m below the bubble centre (where the ambient is P_o),
    // a liquid point 1 m above it: P_o + rho g 0.665358 and P_o - rho g 1
    let text = format!(
        "{FE_SPHERE}\n[[probe]]\nname = \"top\"\nat_m = [0.0, 1.774289]\nbody = \"sphere\"\n\
         [[probe]]\nname = \"above\"\nat_m = [0.0, 3.439647]\n"
    );
    let r = resolve_str(&text).unwrap();
    let pa = |i| r.scene.probe_hydrostatic_pressure(i) * r.scales.pressure_pa;
    assert_relative_eq!(pa(0), 923016.0 + 9810.0 * 0.665358, max_relative = 1e-9);
    assert_relative_eq!(pa(1), 923016.0 - 9810.0, max_relative = 1e-9);
    let no_gravity = text.replace("gravity_m_s2 = 9.81", "gravity_m_s2 = 0.0");
    let r = resolve_str(&no_gravity).unwrap();
    assert_eq!(r.scene.probe_hydrostatic_pressure(0), 1.0);
}

#[test]
fn a_neutrally_buoyant_structure_weighs_what_it_displaces() {
    let neutral = FE_SPHERE.replace(
        "mass_kg = 82251.0",
        "mass_kg = 82251.0\nneutrally_buoyant = true",
    );
    let r = resolve_str(&neutral).unwrap();
    let s = &r.structures[0];
    assert!(s.neutrally_buoyant);
    // the facets' displaced mass: 64 segments give the sphere's 23 397 kg less 0.06 %
    let displaced_kg =
        1000.0 * r.scene.bodies[0].geometry.meridian().polygon_volume() * r.scales.length_m.powi(3);
    let sphere_kg = 1000.0 * 4.0 / 3.0 * std::f64::consts::PI * 1.774289f64.powi(3);
    assert_relative_eq!(displaced_kg, sphere_kg, max_relative = 1e-3);
    assert_relative_eq!(
        82251.0 * s.gravity_m_s2,
        displaced_kg * 9.81,
        max_relative = 1e-12
    );
    // by density: the mesh's volume between the outer facets and the inner ones
    let by_density = neutral.replace("mass_kg = 82251.0", "density_kg_m3 = 7850.0");
    let r = resolve_str(&by_density).unwrap();
    let inner = 1.0 - 0.033268 / 1.774289;
    let shell_kg = 7850.0 * displaced_kg / 1000.0 * (1.0 - inner * inner * inner);
    assert_relative_eq!(
        shell_kg * r.structures[0].gravity_m_s2,
        displaced_kg * 9.81,
        max_relative = 1e-12
    );
    // a rigid body
    let rigid = FE_SPHERE
        .split("[body.structure]")
        .next()
        .unwrap()
        .to_string()
        + "[body.structure]\nkind = \"rigid\"\nmass_kg = 50000.0\nneutrally_buoyant = true\n[time]\nend_s = 0.01\n";
    let r = resolve_str(&rigid).unwrap();
    assert_relative_eq!(
        50000.0 * r.structures[0].gravity_m_s2,
        displaced_kg * 9.81,
        max_relative = 1e-12
    );
    // default: the liquid's gravity
    assert_eq!(
        resolve_str(FE_SPHERE).unwrap().structures[0].gravity_m_s2,
        9.81
    );
    // a plate takes no gravity: the key is an error naming it
    let plate = PLATE.replace(
        "wetted_faces = \"both\"",
        "wetted_faces = \"both\"\nneutrally_buoyant = true",
    );
    assert_ne!(plate, PLATE);
    let e = resolve_str(&plate).unwrap_err().to_string();
    assert!(
        e.contains("structure.neutrally_buoyant") && e.contains("supports"),
        "{e}"
    );
}

const PLATE: &str = include_str!("../../../cases/plate-flexible.toml");

#[test]
fn fe_plate_resolves_its_flexible_centre_onto_the_disk_nodes() {
    let r = resolve_str(PLATE).unwrap();
    let s = &r.structures[0];
    let StructureKind::FePlate(p) = &s.kind else {
        panic!("{:?}", s.kind)
    };
    // 97 lbm/ft^2 over R_max / 32
    assert_relative_eq!(
        p.density_kg_m3 * p.thickness_m,
        473.59548,
        max_relative = 1e-12
    );
    assert_eq!(p.radial_elements, 20);
    assert_eq!(p.wetted_faces, WettedFaces::Both);
    // 40 segments per face and one on the rim: 82 nodes; both faces out to R_f wetted
    assert_eq!(s.body_node_count, 82);
    assert_eq!(s.body_nodes.len(), 42);
    let g = r.scene.bodies[0].geometry.meridian();
    let l = r.scales.length_m;
    for (k, &j) in s.body_nodes.iter().enumerate() {
        assert_relative_eq!(s.nodes_m[k][0], g.r[j] * l, epsilon = 1e-15);
        assert_relative_eq!(s.nodes_m[k][1], g.z[j] * l, epsilon = 1e-15);
        assert!(g.r[j] * l <= p.flexible_radius_m * (1.0 + 1e-12));
    }
    // uniform across the plate, R_f a node, growing out to R_p
    let rf = p.flexible_radius_m / l;
    for i in 0..=20 {
        assert_relative_eq!(g.r[i], rf * i as f64 / 20.0, max_relative = 1e-12);
    }
    let outer: Vec<f64> = g.r[20..=40].windows(2).map(|w| w[1] - w[0]).collect();
    assert_relative_eq!(outer[0], rf / 20.0, max_relative = 1e-9);
    assert!(outer.windows(2).all(|w| w[1] > w[0]));
    assert_relative_eq!(g.r[40] * l, 15.576404, max_relative = 1e-12);
    // the bottom face, rim to axis, ends the meridian
    assert_relative_eq!(s.nodes_m[41][0], 0.0);
    assert_relative_eq!(s.nodes_m[41][1], 0.1416037, max_relative = 1e-6);
}

#[test]
fn fe_plate_errors_name_the_key() {
    let e = |from: &str, to: &str| {
        let text = PLATE.replace(from, to);
        assert_ne!(text, PLATE, "{from} not in the case");
        resolve_str(&text).unwrap_err().to_string()
    };
    let key = "body[0].structure.";
    for (from, to, want) in [
        (
            "flexible_radius_m = 0.47201225",
            "flexible_radius_m = 20.0",
            "flexible_radius_m",
        ),
        (
            "flexible_segments = 20",
            "flexible_segments = 40",
            "flexible_segments",
        ),
        ("flexible_segments = 20", "", "flexible_segments"),
        (
            "wetted_faces = \"both\"",
            "internal_pressure_pa = 1e5",
            "internal_pressure_pa",
        ),
        (
            "wetted_faces = \"both\"",
            "thickness_m = 0.003",
            "thickness_m",
        ),
        (
            "wetted_faces = \"both\"",
            "wetted_faces = \"bottom\"\nthickness_m = 0.01",
            "thickness_m",
        ),
        (
            "mass_per_area_kg_m2 = 473.59548",
            "mass_per_area_kg_m2 = 473.59548\ndensity_kg_m3 = 7850.0",
            "mass_per_area_kg_m2",
        ),
    ] {
        let got = e(from, to);
        assert!(got.starts_with(&format!("{key}{want}:")), "{to}: {got}");
    }
    // axis spacing is the plate's own business
    let got = e(
        "edge_segments = 1",
        "edge_segments = 1\naxis_spacing_m = 0.01",
    );
    assert!(got.starts_with("body[0].axis_spacing_m:"), "{got}");
    // plate keys on a sphere
    let got = fe_error(
        "mass_kg = 82251.0",
        "mass_kg = 82251.0\nflexible_radius_m = 1.0",
    );
    assert!(
        got.starts_with("body[0].structure.flexible_radius_m:"),
        "{got}"
    );
    // one wetted face: the plate may be thinner, against that face, its dry face loaded
    let r = resolve_str(&PLATE.replace(
        "wetted_faces = \"both\"",
        "wetted_faces = \"top\"\nthickness_m = 0.003",
    ))
    .unwrap();
    let StructureKind::FePlate(p) = &r.structures[0].kind else {
        panic!()
    };
    // the disk's top face: its centre plus half its thickness
    assert_relative_eq!(
        p.z_bottom_m + p.thickness_m,
        0.1445537 + 0.5 * 0.0059001531,
        max_relative = 1e-12
    );
    assert_relative_eq!(p.density_kg_m3, 473.59548 / 0.003, max_relative = 1e-12);
    // the ambient pressure at the dry (bottom) face of the plate: P_o - rho g z
    assert_relative_eq!(
        p.dry_face_pressure_pa,
        598425.7 - 1000.0 * 9.81 * p.z_bottom_m,
        max_relative = 1e-12
    );
    assert_eq!(r.structures[0].body_nodes, (0..21).collect::<Vec<_>>());
}

fn fe_error(from: &str, to: &str) -> String {
    let text = FE_SPHERE.replace(from, to);
    assert_ne!(text, FE_SPHERE, "{from} not in the case");
    resolve_str(&text).unwrap_err().to_string()
}

#[test]
fn fe_sphere_resolves_with_its_defaults() {
    let r = resolve_str(FE_SPHERE).unwrap();
    assert_eq!(r.structures.len(), 1);
    let s = &r.structures[0];
    assert_eq!(s.nodes_m.len(), 65);
    let StructureKind::FeSphere(fe) = &s.kind else {
        panic!("{:?}", s.kind)
    };
    assert_eq!(fe.radius_m, 1.774289);
    assert_eq!(fe.thickness_m, 0.033268);
    assert_eq!(fe.shell, ShellMass::TotalKg(82251.0));
    assert_eq!(fe.circumferential_elements, 64);
    assert_eq!(fe.thickness_elements, 1);
    assert_eq!(fe.formulation.as_str(), "incompatible-modes");
    assert_eq!(fe.scheme, FeScheme::AverageAcceleration);
    assert_eq!((fe.rayleigh_alpha_per_s, fe.rayleigh_beta_s), (0.0, 0.0));
    // the ambient pressure at the sphere's centre: P_o is at the bubble centre
    let expected = 923016.0 + 1000.0 * 9.81 * 2.439647;
    assert!(
        (fe.internal_pressure_pa - expected).abs() < 1e-6,
        "{}",
        fe.internal_pressure_pa
    );
    assert_eq!(s.gravity_m_s2, 9.81);
    // every optional key
    let text = FE_SPHERE.replace(
        "mass_kg = 82251.0",
        "density_kg_m3 = 7850.0\ninternal_pressure_pa = 1e5\nthickness_elements = 2\nformulation = \"b-bar\"\nscheme = { generalized_alpha_rho_inf = 0.9 }\nrayleigh_alpha_per_s = 1.0\nrayleigh_beta_s = 1e-6",
    );
    let r = resolve_str(&text).unwrap();
    let StructureKind::FeSphere(fe) = &r.structures[0].kind else {
        panic!()
    };
    assert_eq!(fe.shell, ShellMass::DensityKgM3(7850.0));
    assert_eq!(fe.internal_pressure_pa, 1e5);
    assert_eq!(fe.thickness_elements, 2);
    assert_eq!(fe.formulation.as_str(), "b-bar");
    assert_eq!(fe.scheme, FeScheme::GeneralizedAlpha { rho_inf: 0.9 });
    assert_eq!((fe.rayleigh_alpha_per_s, fe.rayleigh_beta_s), (1.0, 1e-6));
    let hht = FE_SPHERE.replace(
        "mass_kg = 82251.0",
        "mass_kg = 82251.0\nscheme = { hht_alpha = -0.1 }",
    );
    let r = resolve_str(&hht).unwrap();
    let StructureKind::FeSphere(fe) = &r.structures[0].kind else {
        panic!()
    };
    assert_eq!(fe.scheme, FeScheme::Hht { alpha: -0.1 });
}

#[test]
fn fe_sphere_errors_name_the_key() {
    let key = "body[0].structure.";
    for (from, to, want) in [
        (
            "mass_kg = 82251.0",
            "mass_kg = 82251.0\ndensity_kg_m3 = 7850.0",
            "mass_kg",
        ),
        ("mass_kg = 82251.0", "", "density_kg_m3"),
        ("mass_kg = 82251.0", "mass_kg = -1.0", "mass_kg"),
        ("thickness_m = 0.033268", "", "thickness_m"),
        ("thickness_m = 0.033268", "thickness_m = 1.0", "thickness_m"),
        (
            "poisson_ratio = 0.3",
            "poisson_ratio = 0.5",
            "poisson_ratio",
        ),
        (
            "youngs_modulus_pa = 9.5070648e9",
            "youngs_modulus_pa = 0.0",
            "youngs_modulus_pa",
        ),
        (
            "mass_kg = 82251.0",
            "mass_kg = 82251.0\ninternal_pressure_pa = -1.0",
            "internal_pressure_pa",
        ),
        (
            "mass_kg = 82251.0",
            "mass_kg = 82251.0\nthickness_elements = 0",
            "thickness_elements",
        ),
        (
            "mass_kg = 82251.0",
            "mass_kg = 82251.0\nscheme = { hht_alpha = 0.5 }",
            "scheme.hht_alpha",
        ),
        (
            "mass_kg = 82251.0",
            "mass_kg = 82251.0\nscheme = { generalized_alpha_rho_inf = 2 }",
            "scheme.generalized_alpha_rho_inf",
        ),
        (
            "mass_kg = 82251.0",
            "mass_kg = 82251.0\nrayleigh_beta_s = -1.0",
            "rayleigh_beta_s",
        ),
        // keys of the other kind
        ("kind = \"fe\"", "kind = \"rigid\"", "thickness_m"),
    ] {
        let e = fe_error(from, to);
        assert!(
            e.starts_with(&format!("{key}{want}:")),
            "{from} -> {to}: {e}"
        );
    }
    // a disk's FE structure is a plate: the sphere's total mass is refused by name
    let disk = FE_SPHERE.replace("shape = \"sphere\"", "shape = \"disk\"\nthickness_m = 0.1");
    let e = resolve_str(&disk).unwrap_err().to_string();
    assert!(
        e.starts_with("body[0].structure.mass_kg:") && e.contains("mass_per_area_kg_m2"),
        "{e}"
    );
    // a meridian body cannot be an FE structure
    let meridian = FE_SPHERE.replace(
        "shape = \"sphere\"",
        "shape = \"meridian\"\npoints_m = [[0.0, 1.0], [1.0, 0.0], [0.0, -1.0]]",
    );
    let e = resolve_str(&meridian).unwrap_err().to_string();
    assert!(
        e.starts_with("body[0].structure.kind:") && e.contains("\"sphere\" or \"disk\""),
        "{e}"
    );
    // a rigid body still needs its mass
    let rigid = "[body.structure]\nkind = \"rigid\"\n";
    let text = format!(
        "{}{rigid}[time]\nend_s = 0.0365\n",
        &FE_SPHERE[..FE_SPHERE.find("[body.structure]").unwrap()]
    );
    let e = resolve_str(&text).unwrap_err().to_string();
    assert!(e.starts_with("body[0].structure.mass_kg: missing"), "{e}");
    // unknown keys stay errors, with their line
    match parse(&FE_SPHERE.replace(
        "poisson_ratio = 0.3",
        "poisson_ratio = 0.3\ncircumferential_elements = 60",
    )) {
        Err(CaseError::Syntax { message, .. }) => {
            assert!(message.contains("circumferential_elements"), "{message}")
        }
        other => panic!("{other:?}"),
    }
}

/// A value of the wrong type (a float or a negative number where a count belongs) is named by
/// its key, as the schema's own errors name theirs: the table (arrays of tables numbered), the
/// key, nested inline tables.
#[test]
fn a_value_of_the_wrong_type_is_named_by_its_key() {
    let base = "name = \"k\"\ngeometry = \"axisymmetric\"\n\n[numerics]\nbubble_segments = VALUE\n";
    for (value, what) in [("nan", "floating point `NaN`"), ("-1", "integer `-1`")] {
        let text = base.replace("VALUE", value);
        match crate::case::parse(&text) {
            Err(CaseError::Syntax { line, message, .. }) => {
                assert_eq!(line, 5);
                assert!(
                    message.starts_with("numerics.bubble_segments: invalid")
                        && message.contains(what),
                    "{message}"
                );
            }
            other => panic!("{other:?}"),
        }
    }
    assert_eq!(
        super::key_at(
            "[[body]]\n[[body]]\n[body.structure]\nscheme = { hht_alpha = x }",
            58
        ),
        Some("body[1].structure.scheme.hht_alpha".into())
    );
    // an unknown key is named by TOML's own message, not by the key before it
    assert_eq!(
        super::key_at("[liquid]\ndensity_kg_m3 = 1.0\nfoo = 2", 29),
        None
    );
}
