//! Bad input gives a clear error (naming the element, group or value), never a panic. (No reference
//! values: these are error-path checks.)

use struct_fe::io::gmsh;
use struct_fe::*;

const QUADS: &str = r#"$MeshFormat
2.2 0 8
$EndMeshFormat
$PhysicalNames
2
1 1 "wetted"
2 3 "plate"
$EndPhysicalNames
$Nodes
6
1 0 0 0
2 1 0 0
3 2 0 0
4 0 1 0
5 1 1 0
6 2 1 0
$EndNodes
$Elements
4
1 1 2 1 1 1 2
2 1 2 1 1 2 3
10 3 2 3 1 1 2 5 4
11 3 2 3 1 2 3 6 5
$EndElements
"#;

fn steel() -> Material {
    Material::isotropic("steel", 200e9, 0.3, 7850.0)
}

#[test]
fn inverted_element_is_named_by_its_gmsh_tag() {
    // element 11 as a bow tie (nodes 6 and 5 swapped)
    let bad = QUADS.replace("11 3 2 3 1 2 3 6 5", "11 3 2 3 1 2 3 5 6");
    let err = gmsh::parse("bowtie.msh", &bad).unwrap_err();
    let msg = err.to_string();
    println!("{msg}");
    assert!(matches!(err, StructError::InvertedElement { tag: 11, .. }));
    assert!(msg.contains("mesh tag 11") && msg.contains("inverted"));
    // a whole mesh written clockwise (Gmsh surface normal along -z) is accepted
    let cw = QUADS
        .replace("10 3 2 3 1 1 2 5 4", "10 3 2 3 1 1 4 5 2")
        .replace("11 3 2 3 1 2 3 6 5", "11 3 2 3 1 2 5 6 3");
    assert_eq!(
        gmsh::parse("cw.msh", &cw).unwrap(),
        gmsh::parse("ccw.msh", QUADS).unwrap()
    );
}

#[test]
fn missing_physical_group_lists_the_groups_present() {
    let mesh = gmsh::parse("ok.msh", QUADS).unwrap();
    let mut spec = ModelSpec::new(mesh, vec![steel()]);
    spec.wetted_group = Some("wet_surface".into());
    let msg = Model::new(spec.clone()).err().unwrap().to_string();
    println!("{msg}");
    assert!(msg.contains("\"wet_surface\"") && msg.contains("plate, wetted"));
    spec.wetted_group = None;
    spec.supports = vec![Support::clamp("clamped")];
    let msg = Model::new(spec).err().unwrap().to_string();
    assert!(msg.contains("\"clamped\""), "{msg}");
}

#[test]
fn zero_or_negative_stiffness_or_density_is_named() {
    let mesh = gmsh::parse("ok.msh", QUADS).unwrap();
    for (m, property, value) in [
        (
            Material::isotropic("skin", 0.0, 0.3, 7850.0),
            "youngs_modulus_pa",
            "0e0",
        ),
        (
            Material::isotropic("skin", -1e9, 0.3, 7850.0),
            "youngs_modulus_pa",
            "-1e9",
        ),
        (
            Material::isotropic("skin", 1e9, 0.3, 0.0),
            "density_kg_m3",
            "0e0",
        ),
        (
            Material::isotropic("skin", 1e9, 0.3, -5.0),
            "density_kg_m3",
            "-5e0",
        ),
        (
            Material::isotropic("skin", 1e9, 0.3, 1.0).with_rayleigh(-1.0, 0.0),
            "rayleigh_alpha_per_s",
            "-1e0",
        ),
    ] {
        let msg = Model::new(ModelSpec::new(mesh.clone(), vec![m]))
            .err()
            .unwrap()
            .to_string();
        println!("{msg}");
        assert!(
            msg.contains("\"skin\"") && msg.contains(property) && msg.contains(value),
            "{msg}"
        );
    }
    // an element pointing to a material that does not exist
    let msg = Model::new(ModelSpec::new(mesh, vec![]))
        .err()
        .unwrap()
        .to_string();
    assert!(msg.contains("element 0 uses material 0"), "{msg}");
}

#[test]
fn unconstrained_model_under_static_load_is_refused() {
    // plate with no support, pressure on its bottom: free to translate along z
    let mesh = PlateMesh::simple(1.0, 0.1, 4, 1).generate().unwrap();
    let mut spec = ModelSpec::new(mesh, vec![steel()]);
    spec.wetted_group = Some("bottom".into());
    let model = Model::new(spec).unwrap();
    let f = model
        .load(&vec![1e3; model.wetted.nodes_rz_m.len()])
        .unwrap();
    let err = model.static_solve(&f).unwrap_err();
    let msg = err.to_string();
    println!("{msg}");
    assert!(matches!(err, StructError::UnconstrainedStatic { .. }));
    // the net force is the pressure times the area, pi a^2 p (consistent loads are exact)
    if let StructError::UnconstrainedStatic { net_force_n, .. } = err {
        assert!(
            (net_force_n - std::f64::consts::PI * 1e3).abs() < 1e-9 * std::f64::consts::PI * 1e3
        );
    }
    // the same model may start a transient from rest (inertia holds it)
    assert!(TransientSolver::new(
        model,
        TimeScheme::AverageAcceleration,
        &[0.0; 5],
        InitialState::Rest
    )
    .is_ok());
}

#[test]
fn other_bad_inputs() {
    let mut spec = ModelSpec::new(gmsh::parse("ok.msh", QUADS).unwrap(), vec![steel()]);
    spec.mesh.nodes_rz_m[2][0] = -0.5;
    let msg = Model::new(spec.clone()).err().unwrap().to_string();
    assert!(msg.contains("node 2 (mesh tag 3) has r = -5"), "{msg}");
    let bad = QUADS.replace("11 3 2 3 1 2 3 6 5", "11 3 2 3 1 2 3 6 9");
    let msg = gmsh::parse("x.msh", &bad).unwrap_err().to_string();
    assert!(msg.contains("node 9, which is not in $Nodes"), "{msg}");
    let truncated = &QUADS[..QUADS.find("$EndNodes").unwrap()];
    let msg = gmsh::parse("cut.msh", truncated).unwrap_err().to_string();
    assert!(
        msg.contains("cut.msh:") && msg.contains("end of file"),
        "{msg}"
    );
    assert!(PlateMesh::simple(1.0, 0.0, 4, 1).generate().is_err());
    assert!(matches!(
        gmsh::read(std::path::Path::new("/nonexistent/mesh.msh")),
        Err(StructError::Io { .. })
    ));
}
